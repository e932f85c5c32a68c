// FrontendFrames from given poses (PosedFrameBuilder) on a short simulated walk with its
// ground truth: a frame per image at its stamp, points on the simulated surfaces, the
// ground-truth poses, depth images and colours; no IMU needed; a LiDAR-only rig; images
// that arrive before their LiDAR; invalid poses; frames outside the pose range.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>

#include "bag/bag_reader.hpp"
#include "bag/dataset_config.hpp"
#include "core/angle_between.hpp"
#include "frontend/camera_image.hpp"
#include "frontend/lidar/point_covariance.hpp"
#include "frontend/posed_frames.hpp"
#include "sim/dataset_generator.hpp"
#include "sim/presets.hpp"
#include "sim/ray_caster.hpp"
#include "sim/scene.hpp"
#include "sim/trajectory.hpp"
#include "storage/tum_trajectory.hpp"

namespace rmgs::frontend {
namespace {

namespace fs = std::filesystem;
using sensors::SensorPacket;

struct PosedWalk {
  fs::path dir = fs::path(RMGS_BINARY_DIR) / "test-posed-frames-out" / std::to_string(::getpid());
  sim::GeneratorSummary summary;
  sensors::SensorConfig rig;
  std::vector<SensorPacket> packets;  // the whole stream, in bag order
  std::vector<PoseSample> gt;         // T_world_imu at every IMU stamp
  std::unique_ptr<sim::Trajectory> trajectory;
  std::unique_ptr<sim::Scene> scene;
  std::unique_ptr<sim::RayCaster> caster;
  core::TimeNs t0 = 0;

  PosedWalk() {
    fs::remove_all(dir);
    sim::GeneratorOptions o;
    o.out_dir = dir.string();
    o.duration_s = 4.5;  // 2.5 s at rest, then 2 s of walking
    const sim::SimPreset preset = sim::apply_overrides(sim::make_preset("small_loop"), o);
    summary = sim::generate_dataset(preset, o);
    rig = sensors::load_sensor_config((dir / "sensors.yaml").string());
    bag::BagReader reader(summary.bag_path,
                          bag::load_dataset_config((dir / "dataset.yaml").string()));
    while (auto p = reader.next())
      packets.push_back(std::move(*p));
    for (const auto& s : storage::read_tum_trajectory((dir / "groundtruth.tum").string()))
      gt.push_back({s.stamp, s.T_world_body});
    t0 = preset.start_stamp_ns;
    // The scene the simulator cast its rays into (same construction as generate_dataset).
    sim::SimPreset p = preset;
    trajectory = std::make_unique<sim::Trajectory>(p.trajectory);
    p.layout = sim::preset_layout(p, *trajectory);
    scene = std::make_unique<sim::Scene>(sim::build_campus(p.layout));
    caster = std::make_unique<sim::RayCaster>(*scene);
  }
  ~PosedWalk() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
  std::vector<sensors::CameraImage> images() const {
    std::vector<sensors::CameraImage> out;
    for (const auto& p : packets)
      if (const auto* c = std::get_if<sensors::CameraImage>(&p)) out.push_back(*c);
    return out;
  }
  std::vector<sensors::LidarScan> scans() const {
    std::vector<sensors::LidarScan> out;
    for (const auto& p : packets)
      if (const auto* l = std::get_if<sensors::LidarScan>(&p)) out.push_back(*l);
    return out;
  }
};

const PosedWalk& walk() {
  static const PosedWalk w;
  return w;
}

std::vector<FrontendFrame> run(const std::vector<SensorPacket>& packets,
                               const sensors::SensorConfig& rig,
                               const std::vector<PoseSample>& poses, PosedFrameStatus* status) {
  PosedFrameBuilder b(FrontendConfig{}, rig, poses);
  std::vector<FrontendFrame> frames;
  for (const auto& p : packets)
    b.push(p, &frames);
  b.finish(&frames);
  if (status) *status = b.status();
  return frames;
}

const PoseSample* gt_at(core::TimeNs t) {
  const auto& gt = walk().gt;
  const auto it = std::lower_bound(gt.begin(), gt.end(), t,
                                   [](const PoseSample& s, core::TimeNs v) { return s.stamp < v; });
  return it != gt.end() && it->stamp == t ? &*it : nullptr;
}

// Point-to-surface distances of a sample of the points of the frames in motion (after the
// walk's 2.5 s at rest, where undistortion matters): a ray from the LiDAR's position at the
// frame time through each point, its hit's plane against the point.
std::vector<double> surface_distances(const std::vector<FrontendFrame>& frames) {
  const PosedWalk& w = walk();
  const core::SE3& T_sw = w.trajectory->T_scene_world();
  std::vector<double> d;
  for (const auto& f : frames) {
    if (f.stamp < w.t0 + 2'700'000'000) continue;
    const core::Vec3 origin = T_sw * (f.T_world_imu * w.rig.T_imu_lidar).translation();
    for (std::size_t i = 0; i < f.points.size(); i += 7) {
      const core::Vec3 p = T_sw * f.points[i].p_world;
      const core::Vec3 dir = (p - origin).normalized();
      sim::Ray ray;
      ray.origin = origin.cast<float>();
      ray.direction = dir.cast<float>();
      const sim::Hit h = w.caster->cast(ray);
      if (!h.valid) {
        d.push_back(1e9);
        continue;
      }
      d.push_back(std::abs((p - h.point.cast<double>()).dot(h.normal.cast<double>())));
    }
  }
  std::sort(d.begin(), d.end());
  return d;
}

double quantile(const std::vector<double>& sorted, double q) {
  return sorted.empty() ? 1e9 : sorted[std::size_t(q * double(sorted.size() - 1))];
}

void expect_same_frames(const std::vector<FrontendFrame>& a, const std::vector<FrontendFrame>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].stamp, b[i].stamp) << i;
    ASSERT_EQ(a[i].points.size(), b[i].points.size()) << i;
    for (std::size_t k = 0; k < a[i].points.size(); ++k)
      ASSERT_LT((a[i].points[k].p_world - b[i].points[k].p_world).norm(), 1e-9) << i << " " << k;
    EXPECT_EQ(a[i].depth, b[i].depth) << i;
    EXPECT_EQ(a[i].rgb, b[i].rgb) << i;
  }
}

TEST(PosedFrames, OneFramePerImageOnTheGroundTruth) {
  const PosedWalk& w = walk();
  PosedFrameStatus st;
  const auto frames = run(w.packets, w.rig, w.gt, &st);
  const auto images = w.images();
  ASSERT_GT(images.size(), 40u);
  ASSERT_EQ(frames.size(), images.size());
  EXPECT_EQ(st.frames, frames.size());
  EXPECT_EQ(st.images_skipped, 0u) << st.last_skip;
  EXPECT_EQ(st.lidar_only_frames, 0u);
  EXPECT_EQ(st.imu_ignored, w.summary.imu_messages);
  EXPECT_EQ(st.points_outside_poses, 0u);
  std::size_t held_out = 0, total_points = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const FrontendFrame& f = frames[i];
    total_points += f.points.size();
    EXPECT_EQ(f.frame_id, i);
    EXPECT_EQ(f.stamp, images[i].stamp + w.rig.camera_time_offset_ns);
    EXPECT_EQ(f.held_out, images[i].held_out) << i;
    held_out += f.held_out;
    EXPECT_TRUE(f.lio_accepted);
    EXPECT_LT(f.pose_cov.norm(), 1e-6);
    // The pose is the ground truth at the frame time (images are at IMU stamps here).
    const PoseSample* g = gt_at(f.stamp);
    ASSERT_NE(g, nullptr) << i;
    EXPECT_LT((f.T_world_imu.translation() - g->T_world_imu.translation()).norm(), 1e-9);
    EXPECT_LT(core::angle_between(f.T_world_imu.rotation(), g->T_world_imu.rotation()), 1e-9);
    const sim::TrajectoryState s = w.trajectory->state(core::to_seconds(f.stamp - w.t0));
    EXPECT_LT((f.v_world - s.velocity).norm(), 0.05) << i;
    // Image and depth image.
    ASSERT_EQ(f.width, int(w.rig.camera.width));
    ASSERT_EQ(f.height, int(w.rig.camera.height));
    ASSERT_EQ(f.rgb.size(), std::size_t(f.width) * f.height * 3);
    ASSERT_EQ(f.depth.size(), std::size_t(f.width) * f.height);
    if (i == 0) continue;  // at the first scan's start: (nearly) no LiDAR points before it
    ASSERT_GT(f.points.size(), 1000u) << i;
    const auto nonzero =
        std::count_if(f.depth.begin(), f.depth.end(), [](float d) { return d > 0; });
    EXPECT_GT(nonzero, 1000) << i;
    // Every point that projects finds a return at least as near at its pixel (the depth
    // image holds the nearest of all points, before downsampling), most the same one.
    const core::SE3 T_cw = (f.T_world_imu * w.rig.T_imu_camera).inverse();
    std::size_t in_view = 0, same = 0, colored = 0;
    for (const FramePoint& p : f.points) {
      const core::Vec3 pc = T_cw * p.p_world;
      double u, v;
      if (!project_pinhole(w.rig.camera, pc, 0.05, &u, &v)) {
        EXPECT_FALSE(p.colored);
        continue;
      }
      ++in_view;
      const float d = f.depth[std::size_t(std::lround(v)) * f.width + std::size_t(std::lround(u))];
      ASSERT_GT(d, 0.f);
      EXPECT_LE(d, pc.z() + 1e-4);
      same += std::abs(d - pc.z()) < 0.05;
      colored += p.colored;
    }
    ASSERT_GT(in_view, 100u) << i;
    EXPECT_GT(double(same) / double(in_view), 0.5) << i;
    EXPECT_GT(double(colored) / double(in_view), 0.5) << i;
    // World covariances are the measurement covariances (the given pose is exact).
    for (std::size_t k = 0; k < f.points.size(); k += 97) {
      const core::Vec3 p_imu = f.T_world_imu.inverse() * f.points[k].p_world;
      const core::Mat3 cov_imu =
          imu_point_covariance(p_imu, w.rig.T_imu_lidar, FrontendConfig{}.lio.noise);
      const core::Mat3 R = f.T_world_imu.rotation().matrix();
      const core::Mat3 expect =
          world_point_covariance(p_imu, cov_imu, f.T_world_imu.rotation(),
                                 core::Mat6::Identity() * PosedFrameBuilder::kPoseVariance);
      EXPECT_LT((f.points[k].cov_world - expect).norm(), 1e-9 + 1e-6 * expect.norm());
      // The pose term is negligible: Σ_W is R Σ_I Rᵀ up to ~1e-8 (1 + |p|²) m².
      EXPECT_LT((f.points[k].cov_world - R * cov_imu * R.transpose()).norm(),
                3e-8 * (1 + p_imu.squaredNorm()));
    }
  }
  EXPECT_EQ(st.points, total_points);
  EXPECT_GT(held_out, 0u);
  // The points lie on the simulated surfaces (range noise 2 cm, 1σ).
  const auto d = surface_distances(frames);
  ASSERT_GT(d.size(), 1000u);
  std::printf("  %zu frames, %zu points; surface distance median %.4f m, 90%% %.4f m\n",
              frames.size(), total_points, quantile(d, 0.5), quantile(d, 0.9));
  EXPECT_LT(quantile(d, 0.5), 0.012);
  EXPECT_LT(quantile(d, 0.9), 0.04);
}

TEST(PosedFrames, NeedsNoImu) {
  const PosedWalk& w = walk();
  std::vector<SensorPacket> no_imu;
  for (const auto& p : w.packets)
    if (!std::holds_alternative<sensors::ImuSample>(p)) no_imu.push_back(p);
  PosedFrameStatus st;
  const auto frames = run(no_imu, w.rig, w.gt, &st);
  EXPECT_EQ(st.imu_ignored, 0u);
  EXPECT_EQ(frames.size(), w.images().size());
  expect_same_frames(frames, run(w.packets, w.rig, w.gt, nullptr));
}

TEST(PosedFrames, ImagesAheadOfTheirLidarWaitForIt) {
  // Each image moved before the previous LiDAR scan, and its stamp moved back by a camera
  // time offset the rig corrects: the same frames.
  const PosedWalk& w = walk();
  sensors::SensorConfig rig = w.rig;
  rig.camera_time_offset_ns = 3'000'000;
  std::vector<SensorPacket> moved;
  std::size_t last_scan = 0;
  for (const auto& p : w.packets) {
    if (const auto* c = std::get_if<sensors::CameraImage>(&p)) {
      sensors::CameraImage im = *c;
      im.stamp -= rig.camera_time_offset_ns;
      moved.insert(moved.begin() + std::ptrdiff_t(last_scan), im);
      continue;
    }
    if (std::holds_alternative<sensors::LidarScan>(p)) last_scan = moved.size();
    moved.push_back(p);
  }
  PosedFrameStatus st;
  const auto frames = run(moved, rig, w.gt, &st);
  EXPECT_EQ(st.images_skipped, 0u) << st.last_skip;
  expect_same_frames(frames, run(w.packets, w.rig, w.gt, nullptr));
}

TEST(PosedFrames, LidarOnlyRigGivesFramesAtScanEnds) {
  const PosedWalk& w = walk();
  sensors::SensorConfig rig = w.rig;
  rig.has_camera = false;
  PosedFrameStatus st;
  const auto frames = run(w.packets, rig, w.gt, &st);
  const auto scans = w.scans();
  ASSERT_EQ(frames.size(), scans.size());
  EXPECT_EQ(st.images_skipped, w.images().size());  // the rig has no camera
  EXPECT_EQ(st.scans_skipped, 0u);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].stamp, scans[i].end_stamp() + rig.lidar_time_offset_ns);
    EXPECT_TRUE(frames[i].rgb.empty());
    EXPECT_TRUE(frames[i].depth.empty());
    EXPECT_GT(frames[i].points.size(), 1000u);
  }
  const auto d = surface_distances(frames);
  std::printf("  lidar only: surface distance median %.4f m, 90%% %.4f m\n", quantile(d, 0.5),
              quantile(d, 0.9));
  EXPECT_LT(quantile(d, 0.5), 0.012);
  EXPECT_LT(quantile(d, 0.9), 0.04);
}

TEST(PosedFrames, FramesOutsideThePosesAreSkipped) {
  const PosedWalk& w = walk();
  const core::TimeNs a = w.t0 + 1'050'000'000, b = w.t0 + 3'000'000'000;
  std::vector<PoseSample> part;
  for (const auto& s : w.gt)
    if (s.stamp >= a && s.stamp <= b) part.push_back(s);
  for (const bool camera : {true, false}) {
    sensors::SensorConfig rig = w.rig;
    rig.has_camera = camera;
    PosedFrameStatus st;
    const auto frames = run(w.packets, rig, part, &st);
    std::size_t inside = 0, outside = 0;
    if (camera) {
      for (const auto& im : w.images())
        (im.stamp >= a && im.stamp <= b ? inside : outside)++;
    } else {
      for (const auto& sc : w.scans())
        (sc.end_stamp() >= a && sc.end_stamp() <= b ? inside : outside)++;
    }
    ASSERT_GT(inside, 5u);
    ASSERT_GT(outside, 5u);
    EXPECT_EQ(frames.size(), inside) << camera;
    EXPECT_EQ(camera ? st.images_skipped : st.scans_skipped, outside) << camera;
    EXPECT_NE(st.last_skip.find("after the last pose sample"), std::string::npos) << st.last_skip;
    EXPECT_GT(st.points_outside_poses, 0u);  // the first frame's points before `a`
    for (const auto& f : frames) {
      EXPECT_GE(f.stamp, a);
      EXPECT_LE(f.stamp, b);
    }
    const auto d = surface_distances(frames);
    EXPECT_LT(quantile(d, 0.5), 0.012);
    EXPECT_LT(quantile(d, 0.9), 0.04);
  }
}

TEST(PosedFrames, CameraBlackoutGivesLidarOnlyFramesAndAStalledLidarDoesNotBlock) {
  const PosedWalk& w = walk();
  const core::TimeNs gap_a = w.t0 + 1'000'000'000, gap_b = w.t0 + 1'600'000'000;
  const core::TimeNs lidar_end = w.t0 + 3'000'000'000;
  std::vector<SensorPacket> cut;
  std::size_t images_kept = 0, images_after_lidar = 0;
  for (const auto& p : w.packets) {
    if (const auto* c = std::get_if<sensors::CameraImage>(&p)) {
      if (c->stamp >= gap_a && c->stamp < gap_b) continue;  // camera blackout
      ++images_kept;
      images_after_lidar += c->stamp > lidar_end;
    }
    if (const auto* l = std::get_if<sensors::LidarScan>(&p))
      if (l->stamp >= lidar_end) continue;  // the LiDAR stream stops
    cut.push_back(p);
  }
  ASSERT_GT(images_after_lidar, 2u);
  PosedFrameBuilder b(FrontendConfig{}, w.rig, w.gt);
  std::vector<FrontendFrame> frames;
  for (const auto& p : cut)
    b.push(p, &frames);
  // Images more than kLidarWaitNs behind the stream do not wait for the LiDAR.
  const std::size_t before_finish = frames.size();
  b.finish(&frames);
  EXPECT_LT(frames.size() - before_finish, images_after_lidar);
  const PosedFrameStatus& st = b.status();
  EXPECT_GT(st.lidar_only_frames, 0u);
  EXPECT_EQ(st.images_skipped, 0u) << st.last_skip;
  EXPECT_EQ(frames.size(), images_kept + st.lidar_only_frames);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (i > 0) {
      EXPECT_GT(frames[i].stamp, frames[i - 1].stamp);
    }
    const bool in_gap = frames[i].stamp > gap_a && frames[i].stamp < gap_b;
    EXPECT_EQ(frames[i].rgb.empty(), in_gap) << i;
    if (frames[i].stamp > lidar_end) {
      EXPECT_TRUE(frames[i].points.empty()) << i;
    }
  }
}

TEST(PosedFrames, InvalidPosesAreRejectedNamingTheSample) {
  const PosedWalk& w = walk();
  const auto rejects = [&](std::vector<PoseSample> poses, const std::string& needle) {
    try {
      PosedFrameBuilder b(FrontendConfig{}, w.rig, std::move(poses));
      ADD_FAILURE() << "accepted, expected: " << needle;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  rejects({}, "none");
  std::vector<PoseSample> p(w.gt.begin(), w.gt.begin() + 5);
  auto q = p;
  q[3].stamp = q[2].stamp;
  rejects(q, "pose sample 3");
  q = p;
  q[2].T_world_imu = core::SE3(core::SO3(), core::Vec3(0, std::nan(""), 0));
  rejects(q, "pose sample 2");
  q = p;
  q[1].T_world_imu = core::SE3(core::SO3(core::Quat(0, 0, 0, 0)), core::Vec3::Zero());
  rejects(q, "pose sample 1");
  q = p;
  q[4].T_world_imu = core::SE3(core::SO3(core::Quat(std::nan(""), 0, 0, 1)), core::Vec3::Zero());
  rejects(q, "pose sample 4");
  EXPECT_NO_THROW(PosedFrameBuilder(FrontendConfig{}, w.rig, p));
}

TEST(PosedFrames, InterpolatesLinearlyAndBySlerp) {
  std::vector<PoseSample> p(2);
  p[0].stamp = 1000;
  p[1].stamp = 3000;
  p[1].T_world_imu = core::SE3(core::SO3::exp(core::Vec3(0, 0, 1.0)), core::Vec3(2, 4, -2));
  const core::SE3 m = interpolate_pose(p, 2000);
  EXPECT_LT((m.translation() - core::Vec3(1, 2, -1)).norm(), 1e-12);
  EXPECT_LT((m.rotation().log() - core::Vec3(0, 0, 0.5)).norm(), 1e-12);
  EXPECT_LT((interpolate_pose(p, 3000).translation() - core::Vec3(2, 4, -2)).norm(), 1e-12);
  EXPECT_THROW(interpolate_pose(p, 999), std::out_of_range);
  EXPECT_THROW(interpolate_pose(p, 3001), std::out_of_range);
}

}  // namespace
}  // namespace rmgs::frontend
