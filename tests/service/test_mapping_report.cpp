#include "service/mapping_report.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "service/frame_conversion.hpp"
#include "storage/gaussian_ply.hpp"
#include "storage/tum_trajectory.hpp"

namespace rmgs::service {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

mapping::SegmentReport segment(std::uint64_t id, const Eigen::Vector3d& p, std::size_t candidates,
                               std::size_t inserted) {
  mapping::SegmentReport r;
  r.segment_id = id;
  r.opened_at = core::TimeNs(id) * 1'000'000'000;
  r.position = p;
  r.candidates = candidates;
  r.inserted = inserted;
  r.keyframes = 3;
  r.points = candidates;
  r.heuristic = candidates;
  return r;
}

// 12 segments around a circle of radius 10 m (neighbours 5.2 m apart), then three that come
// back near segments 0, 1, 2 (0.5 m off) and one far away.
std::vector<mapping::SegmentReport> loop_segments() {
  std::vector<mapping::SegmentReport> s;
  const auto on_circle = [](int i) {
    const double a = 2 * kPi * i / 12;
    return Eigen::Vector3d(10 * std::cos(a), 10 * std::sin(a), 0);
  };
  for (int i = 0; i < 12; ++i)
    s.push_back(segment(std::uint64_t(i), on_circle(i), 100, 100));
  s.push_back(segment(12, on_circle(0) + Eigen::Vector3d(0.5, 0, 0), 100, 5));
  s.push_back(segment(13, on_circle(1) + Eigen::Vector3d(0, 0.5, 0), 90, 3));
  s.push_back(segment(14, on_circle(2) + Eigen::Vector3d(0, 0, 0.5), 80, 0));
  s.push_back(segment(15, Eigen::Vector3d(0, 0, 50), 100, 100));
  return s;
}

TEST(SummarizeRevisits, CountsTheSegmentsThatComeBack) {
  const RevisitSummary r = summarize_revisits(loop_segments());
  EXPECT_EQ(r.revisit_segments, 3u);
  EXPECT_EQ(r.candidates, 270u);
  EXPECT_EQ(r.inserted, 8u);
  EXPECT_EQ(r.map_before, 1200u);
  EXPECT_DOUBLE_EQ(r.added_ratio, 8.0 / 1200.0);
}

TEST(SummarizeRevisits, RadiusAndGapDecide) {
  // Within 6 m and one segment apart, every circle neighbour is a revisit from segment 1 on.
  const RevisitSummary near = summarize_revisits(loop_segments(), 6.0, 1);
  EXPECT_EQ(near.revisit_segments, 14u);
  EXPECT_EQ(near.map_before, 100u);
  EXPECT_EQ(near.inserted, 11u * 100u + 8u);
  EXPECT_DOUBLE_EQ(near.added_ratio, 1108.0 / 100.0);
  // 0.4 m is closer than the returns came: none.
  const RevisitSummary none = summarize_revisits(loop_segments(), 0.4, 10);
  EXPECT_EQ(none.revisit_segments, 0u);
  EXPECT_EQ(none.map_before, 0u);
  EXPECT_EQ(none.added_ratio, 0.0);
  // Within 6 m but 13 segments apart: only 13 (5.7 m from 0) and 14 (5.2 m from 1) qualify.
  const RevisitSummary gap = summarize_revisits(loop_segments(), 6.0, 13);
  EXPECT_EQ(gap.revisit_segments, 2u);
  EXPECT_EQ(gap.candidates, 170u);
  EXPECT_EQ(gap.inserted, 3u);
  EXPECT_EQ(gap.map_before, 1205u);
  EXPECT_TRUE(summarize_revisits({}).revisit_segments == 0u);
}

map::Keyframe keyframe(std::uint64_t id, int w, int h, std::uint8_t value) {
  map::Keyframe k;
  k.id = k.frame_id = id;
  k.stamp = core::TimeNs(id) * 100'000'000;
  k.width = w;
  k.height = h;
  k.held_out = true;
  k.rgb.assign(std::size_t(w) * h * 3, value);
  for (std::size_t i = 0; i < k.rgb.size(); i += 3)
    k.rgb[i] = std::uint8_t(value / 2);  // red differs, so BGR order shows in the PNG
  return k;
}

OfflineMappingResult result() {
  OfflineMappingResult r;
  r.source = "given poses";
  r.ffm_note = "no model";
  r.backend_name = "cpu";
  r.stream_s = 20;
  r.live_wall_s = 8;
  r.refine_wall_s = 3;
  r.eval_wall_s = 1;
  r.total_wall_s = 12;
  r.packets = 1234;
  r.mapper.frames = 200;
  r.mapper.keyframes = 40;
  r.mapper.held_out_keyframes = 3;
  r.mapper.loopframes = 16;
  r.mapper.segments = 16;
  r.mapper.points = 5000;
  r.mapper.uncolored_dropped = 70;
  r.mapper.candidates = 1570;
  r.mapper.inserted = 1308;
  r.mapper.duplicates = 262;
  r.mapper.sky = 44;
  r.mapper.pca = 1000;
  r.mapper.heuristic = 570;
  r.segments = loop_segments();
  r.actor.iterations = 500;
  r.actor.first_loss = 0.4;
  r.actor.last_loss = 0.1;
  r.actor.keyframes = 37;
  r.actor.pruned = 9;
  r.refine.iterations = 50;
  r.refine.first_loss = 0.1;
  r.refine.last_loss = 0.05;
  r.refine.seconds = 3;
  r.growth = {{1.0, 2.5, 600, 4, 100.0}, {2.0, 5.0, 1308, 16, 120.0}};
  for (int i = 0; i < 3; ++i)
    r.trajectory.push_back(
        {core::TimeNs(i + 1) * 100'000'000,
         core::SE3(core::SO3::exp(Eigen::Vector3d(0, 0, 0.1 * i)), Eigen::Vector3d(i, 0, 0))});
  r.gaussians = map::Gaussians(0);
  for (int i = 0; i < 5; ++i)
    r.gaussians.push_back({float(i), 0.5f, 2.f}, Eigen::Vector3f::Constant(-3.f), {1, 0, 0, 0},
                          0.25f * float(i), {0.1f, 0.2f, float(i)});
  const int w = 8, h = 6;
  for (int i = 0; i < 3; ++i) {
    mapping::MapActor::HeldOutRender v;
    v.keyframe = keyframe(std::uint64_t(10 + i), w, h, 100);
    v.images.width = w;
    v.images.height = h;
    // The recorded image + 0.01 everywhere: MSE 1e-4, PSNR 40 dB.
    v.images.rgb.resize(v.keyframe.rgb.size());
    for (std::size_t j = 0; j < v.images.rgb.size(); ++j)
      v.images.rgb[j] = float(v.keyframe.rgb[j]) / 255.f + 0.01f;
    v.images.alpha.assign(std::size_t(w) * h, 1.f);
    v.images.depth.assign(std::size_t(w) * h, 2.f);
    r.held_out.push_back(std::move(v));
  }
  r.tracking.frames = 195;
  r.tracking.p50_ms = 14.1;
  r.tracking.p90_ms = 21.3;
  r.tracking.p99_ms = 38.7;
  r.tracking.max_ms = 61.25;
  r.tracking.mean_ms = 15.5;
  r.tracking.late = 2;
  r.tracking.dropped = 5;
  r.tracking.resets = 1;
  r.tracking.waited_ms = 250.5;
  r.tracking.waits = 3;
  r.shedding.max_level_reached = 2;
  r.shedding.frames_shedding = 30;
  r.shedding.raises = 4;
  r.actor.iterations_shed = 77;
  r.mapper.keyframes_shed = 6;
  r.trajectory_frontend = {{100'000'000, core::SE3(core::SO3(), Eigen::Vector3d(0, 1, 0))}};
  r.peak_rss_mib = 321;
  return r;
}

RunDescription description() {
  RunDescription d;
  d.bag = "walk.bag";
  d.dataset = "config/datasets/walk.yaml";
  d.sensors = "config/sensors/avia.yaml";
  d.init_variant = "no_ffm";
  d.train_scale = 0.5;
  d.rate = 1.0;
  d.refine_s = 3;
  d.refine_iterations = 50;
  return d;
}

TEST(ScoreHeldOut, ScoresEveryViewAndNeedsOne) {
  const eval::HeldoutReport h = score_held_out(result(), {});
  ASSERT_EQ(h.views.size(), 3u);
  EXPECT_EQ(h.views[0].name, "kf_10");
  EXPECT_EQ(h.views[2].name, "kf_12");
  EXPECT_EQ(h.views[1].stamp_ns, 11 * 100'000'000);
  for (const auto& v : h.views)
    EXPECT_NEAR(v.psnr, 40.0, 0.01);
  EXPECT_NEAR(h.psnr_mean, 40.0, 0.01);
  OfflineMappingResult empty = result();
  empty.held_out.clear();
  EXPECT_THROW(score_held_out(empty, {}), std::invalid_argument);
}

TEST(MappingReportJson, HoldsTheRunAndItsNumbers) {
  const OfflineMappingResult r = result();
  const nlohmann::json j = mapping_report_json(description(), r, nullptr);
  for (const char* k : {"inputs", "timing", "mapper", "optimizer", "revisits", "growth", "heldout"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["inputs"]["bag"], "walk.bag");
  EXPECT_TRUE(j["inputs"]["poses"].is_null()) << "no pose file: the front-end ran";
  EXPECT_EQ(j["inputs"]["init_variant"], "no_ffm");
  EXPECT_EQ(j["inputs"]["backend"], "cpu");
  EXPECT_DOUBLE_EQ(j["inputs"]["train_scale"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["timing"]["x_real_time"].get<double>(), 20.0 / 8.0);
  EXPECT_DOUBLE_EQ(j["timing"]["real_time_factor"].get<double>(), 8.0 / 20.0);
  EXPECT_DOUBLE_EQ(j["timing"]["total_over_stream"].get<double>(), 12.0 / 20.0);
  EXPECT_DOUBLE_EQ(j["timing"]["peak_rss_mib"].get<double>(), 321.0);
  EXPECT_EQ(j["mapper"]["frames"], 200);
  EXPECT_EQ(j["mapper"]["held_out"], 3);
  EXPECT_EQ(j["mapper"]["points_dropped_uncolored"], 70);
  EXPECT_EQ(j["mapper"]["candidates"], 1570);
  EXPECT_EQ(j["mapper"]["inserted"], 1308);
  EXPECT_EQ(j["mapper"]["duplicates"], 262);
  EXPECT_EQ(j["mapper"]["sky"], 44);
  EXPECT_EQ(j["mapper"]["from_pca"], 1000);
  EXPECT_EQ(j["mapper"]["from_heuristic"], 570);
  EXPECT_EQ(j["optimizer"]["live_iterations"], 500);
  EXPECT_EQ(j["optimizer"]["refine_iterations"], 50);
  EXPECT_EQ(j["optimizer"]["gaussians"], 5);
  EXPECT_EQ(j["optimizer"]["pruned"], 9);
  EXPECT_EQ(j["optimizer"]["training_keyframes"], 37);
  EXPECT_EQ(j["revisits"]["segments"], 3);
  EXPECT_EQ(j["revisits"]["inserted"], 8);
  EXPECT_EQ(j["revisits"]["map_before"], 1200);
  ASSERT_EQ(j["growth"].size(), 2u);
  EXPECT_EQ(j["growth"][1]["gaussians"], 1308);
  EXPECT_DOUBLE_EQ(j["growth"][0]["stream_s"].get<double>(), 2.5);
  EXPECT_TRUE(j["heldout"].is_null());
  EXPECT_FALSE(j.contains("psnr_mean"));
  // How tracking kept up (issue 19).
  const nlohmann::json& t = j["tracking"];
  EXPECT_EQ(t["frames"], 195);
  EXPECT_DOUBLE_EQ(t["latency_ms"]["p50"].get<double>(), 14.1);
  EXPECT_DOUBLE_EQ(t["latency_ms"]["p90"].get<double>(), 21.3);
  EXPECT_DOUBLE_EQ(t["latency_ms"]["p99"].get<double>(), 38.7);
  EXPECT_DOUBLE_EQ(t["latency_ms"]["max"].get<double>(), 61.25);
  EXPECT_DOUBLE_EQ(t["latency_ms"]["mean"].get<double>(), 15.5);
  EXPECT_EQ(t["late"], 2);
  EXPECT_EQ(t["dropped"], 5);
  EXPECT_EQ(t["resets"], 1);
  EXPECT_DOUBLE_EQ(t["waited_on_mapper_ms"].get<double>(), 250.5);
  EXPECT_EQ(t["waits_on_mapper"], 3);
  EXPECT_EQ(t["shed"]["max_level"], 2);
  EXPECT_EQ(t["shed"]["frames_shedding"], 30);
  EXPECT_EQ(t["shed"]["raises"], 4);
  EXPECT_EQ(t["shed"]["optimizer_iterations"], 77);
  EXPECT_EQ(t["shed"]["keyframes"], 6);
  EXPECT_TRUE(j["camera_calibration"].is_null());  // nothing estimated in this result

  // The online camera calibration: the last estimate and one trace sample per period.
  OfflineMappingResult calibrated = r;
  calibrated.camera_calibration = frontend::CameraCalibrationTrace(1.0);
  for (int k = 0; k < 3; ++k) {
    frontend::CameraCalibrationSample s;
    s.t = core::TimeNs(k) * 600'000'000;  // 0, 0.6, 1.2 s
    s.time_offset_ms = -5.0 + k;
    s.sigma_time_offset_ms = 2.0 / (k + 1);
    calibrated.camera_calibration.add(s);
  }
  const nlohmann::json c =
      mapping_report_json(description(), calibrated, nullptr)["camera_calibration"];
  ASSERT_EQ(c["trace"].size(), 2u);  // 0 and 1.2 s
  EXPECT_DOUBLE_EQ(c["final"]["time_offset_ms"].get<double>(), -3.0);
  EXPECT_DOUBLE_EQ(c["final"]["t_s"].get<double>(), 1.2);
  EXPECT_DOUBLE_EQ(c["trace"][0]["sigma_time_offset_ms"].get<double>(), 2.0);
  EXPECT_EQ(c["final"]["T_imu_camera"]["rotation_wxyz"].size(), 4u);
  EXPECT_TRUE(c["held_after_reset_at_s"].is_null());  // never held
  calibrated.camera_calibration.mark_held(core::TimeNs(900'000'000));
  const nlohmann::json held =
      mapping_report_json(description(), calibrated, nullptr)["camera_calibration"];
  EXPECT_DOUBLE_EQ(held["held_after_reset_at_s"].get<double>(), 0.9);

  RunDescription d = description();
  d.poses = "poses.tum";
  OfflineMappingResult stalled = r;
  stalled.live_wall_s = 0;
  const eval::HeldoutReport h = score_held_out(r, {});
  const nlohmann::json k = mapping_report_json(d, stalled, &h);
  EXPECT_EQ(k["inputs"]["poses"], "poses.tum");
  EXPECT_EQ(k["timing"]["x_real_time"].get<double>(), 0.0) << "no live time measured";
  EXPECT_NEAR(k["psnr_mean"].get<double>(), 40.0, 0.01);
  EXPECT_EQ(k["heldout"]["view_count"], 3);
}

struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() /
           ("rmgs_mapping_report_" +
            std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::string> out;
  for (std::string line; std::getline(f, line);)
    out.push_back(line);
  return out;
}

TEST(WriteMappingOutputs, WritesEveryFileReadableBack) {
  const TempDir tmp;
  const fs::path dir = tmp.path / "run";  // created by the writer
  const OfflineMappingResult r = result();
  const eval::HeldoutReport h = score_held_out(r, {});
  write_mapping_outputs(dir.string(), description(), r, &h, 2);

  const map::Gaussians g = storage::read_gaussian_ply((dir / "map.ply").string());
  ASSERT_EQ(g.size(), r.gaussians.size());
  for (std::size_t i = 0; i < g.size(); ++i) {
    EXPECT_EQ(g.means[i], r.gaussians.means[i]);
    EXPECT_EQ(g.opacity_logits[i], r.gaussians.opacity_logits[i]);
  }
  const storage::TumTrajectory t = storage::read_tum_trajectory((dir / "trajectory.tum").string());
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t[2].stamp, 300'000'000);
  EXPECT_LT((t[2].T_world_body.translation() - Eigen::Vector3d(2, 0, 0)).norm(), 1e-9);

  const storage::TumTrajectory fe =
      storage::read_tum_trajectory((dir / "trajectory_frontend.tum").string());
  ASSERT_EQ(fe.size(), 1u);
  EXPECT_LT((fe[0].T_world_body.translation() - Eigen::Vector3d(0, 1, 0)).norm(), 1e-9);

  std::ifstream jf(dir / "report.json");
  const nlohmann::json j = nlohmann::json::parse(jf);
  EXPECT_EQ(j, mapping_report_json(description(), r, &h));

  const auto growth = lines_of(dir / "growth.csv");
  ASSERT_EQ(growth.size(), 3u);
  EXPECT_EQ(growth[0], "wall_s,stream_s,gaussians,segments,rss_mib");
  EXPECT_EQ(growth[2], "2,5,1308,16,120");
  const auto segments = lines_of(dir / "segments.csv");
  ASSERT_EQ(segments.size(), 1u + r.segments.size());
  EXPECT_EQ(segments[0].rfind("segment,opened_at_ns,x,y,z,", 0), 0u);
  EXPECT_EQ(segments[14].rfind("13,13000000000,", 0), 0u) << segments[14];

  const auto md = lines_of(dir / "heldout.md");
  ASSERT_FALSE(md.empty());
  EXPECT_EQ(md[0].rfind("| view", 0), 0u);
  // Two views of three, spread: the first and the last.
  std::vector<std::string> pngs;
  for (const auto& e : fs::directory_iterator(dir / "views"))
    pngs.push_back(e.path().filename().string());
  std::sort(pngs.begin(), pngs.end());
  EXPECT_EQ(pngs, (std::vector<std::string>{"kf_10.png", "kf_12.png"}));
  const cv::Mat png = cv::imread((dir / "views" / "kf_12.png").string(), cv::IMREAD_COLOR);
  ASSERT_EQ(png.rows, 12);
  ASSERT_EQ(png.cols, 8);
  // Top: the recorded image (R = 50, G = B = 100); bottom: the render (+0.01 ≈ +3 levels).
  const cv::Vec3b top = png.at<cv::Vec3b>(0, 0), bottom = png.at<cv::Vec3b>(11, 7);
  EXPECT_EQ(top[2], 50);  // OpenCV reads BGR
  EXPECT_EQ(top[1], 100);
  EXPECT_EQ(top[0], 100);
  EXPECT_EQ(bottom[2], 53);
  EXPECT_EQ(bottom[1], 103);
}

TEST(WriteMappingOutputs, WithoutHeldOutViewsSkipsTheirFilesAndNamesBadDirs) {
  const TempDir tmp;
  const OfflineMappingResult r = result();
  write_mapping_outputs(tmp.path.string(), description(), r, nullptr);
  for (const char* f : {"map.ply", "trajectory.tum", "report.json", "growth.csv", "segments.csv"})
    EXPECT_TRUE(fs::exists(tmp.path / f)) << f;
  EXPECT_FALSE(fs::exists(tmp.path / "heldout.md"));
  EXPECT_FALSE(fs::exists(tmp.path / "views"));

  // A directory path that runs through a regular file cannot be created.
  const fs::path blocked = tmp.path / "map.ply" / "sub";
  try {
    write_mapping_outputs(blocked.string(), description(), r, nullptr);
    ADD_FAILURE() << "wrote under a file";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("map.ply"), std::string::npos) << e.what();
  }
}

TEST(FrameConversion, CopiesPointsAndMovesImages) {
  frontend::FrontendFrame f;
  f.frame_id = 7;
  f.stamp = 123456789;
  f.T_world_imu =
      core::SE3(core::SO3::exp(Eigen::Vector3d(0.1, 0.2, 0.3)), Eigen::Vector3d(1, 2, 3));
  f.held_out = true;
  f.width = 2;
  f.height = 1;
  f.rgb = {1, 2, 3, 4, 5, 6};
  f.depth = {0.f, 2.5f};
  for (int i = 0; i < 2; ++i) {
    frontend::FramePoint p;
    p.p_world = core::Vec3(i, -i, 2 * i);
    p.cov_world = (i + 1) * core::Mat3::Identity();
    p.rgb = {std::uint8_t(10 * i), 20, 30};
    p.colored = i == 1;
    f.points.push_back(p);
  }
  const mapping::MapperFrame m = to_mapper_frame(std::move(f));
  EXPECT_EQ(m.frame_id, 7u);
  EXPECT_EQ(m.stamp, 123456789);
  EXPECT_LT((m.T_world_imu.translation() - Eigen::Vector3d(1, 2, 3)).norm(), 1e-15);
  EXPECT_TRUE(m.held_out);
  EXPECT_EQ(m.width, 2);
  EXPECT_EQ(m.height, 1);
  EXPECT_EQ(m.rgb, (std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(m.depth, (std::vector<float>{0.f, 2.5f}));
  EXPECT_TRUE(m.has_image());
  ASSERT_EQ(m.points.size(), 2u);
  EXPECT_EQ(m.points[1].p, Eigen::Vector3d(1, -1, 2));
  EXPECT_EQ(m.points[1].cov, 2 * Eigen::Matrix3d::Identity());
  EXPECT_EQ(m.points[1].rgb, (std::array<std::uint8_t, 3>{10, 20, 30}));
  EXPECT_TRUE(m.points[1].colored);
  EXPECT_FALSE(m.points[0].colored);
}

}  // namespace
}  // namespace rmgs::service
