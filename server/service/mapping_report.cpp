#include "service/mapping_report.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/error.hpp"
#include "storage/gaussian_ply.hpp"

namespace rmgs::service {

namespace {

std::string view_name(const map::Keyframe& k) {
  return "kf_" + std::to_string(k.id);
}

eval::RgbImage clamped(const render::RenderImages& im) {
  eval::RgbImage out;
  out.width = im.width;
  out.height = im.height;
  out.rgb.resize(im.rgb.size());
  for (std::size_t i = 0; i < im.rgb.size(); ++i)
    out.rgb[i] = std::clamp(im.rgb[i], 0.f, 1.f);
  return out;
}

std::ofstream open_out(const std::string& path) {
  std::ofstream f(path);
  if (!f) throw core::InputError("cannot write " + path);
  return f;
}

void write_view_png(const std::string& path, const mapping::MapActor::HeldOutRender& v) {
  const int w = v.keyframe.width, h = v.keyframe.height;
  cv::Mat both(2 * h, w, CV_8UC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = (std::size_t(y) * w + x) * 3;
      for (int c = 0; c < 3; ++c) {
        // OpenCV writes BGR.
        both.at<cv::Vec3b>(y, x)[2 - c] = v.keyframe.rgb[i + c];
        both.at<cv::Vec3b>(y + h, x)[2 - c] =
            std::uint8_t(std::lround(255.f * std::clamp(v.images.rgb[i + c], 0.f, 1.f)));
      }
    }
  if (!cv::imwrite(path, both)) throw core::InputError("cannot write " + path);
}

}  // namespace

eval::HeldoutReport score_held_out(const OfflineMappingResult& r,
                                   const eval::HeldoutEvalOptions& options) {
  std::vector<eval::HeldoutView> views;
  for (const auto& v : r.held_out) {
    eval::HeldoutView hv;
    hv.name = view_name(v.keyframe);
    hv.stamp_ns = v.keyframe.stamp;
    hv.rendered = clamped(v.images);
    hv.reference = eval::rgb8_to_image(v.keyframe.rgb, v.keyframe.width, v.keyframe.height);
    views.push_back(std::move(hv));
  }
  if (views.empty())
    throw std::invalid_argument(
        "no held-out view: declare evaluation images in the dataset config (evaluation: "
        "held_out_stamps / held_out_every)");
  return eval::evaluate_heldout(views, options);
}

RevisitSummary summarize_revisits(const std::vector<mapping::SegmentReport>& s, double radius_m,
                                  std::size_t min_gap) {
  RevisitSummary out;
  std::size_t inserted_so_far = 0;
  bool first = true;
  for (std::size_t i = 0; i < s.size(); ++i) {
    bool revisit = false;
    for (std::size_t j = 0; j + min_gap <= i && !revisit; ++j)
      revisit = (s[i].position - s[j].position).norm() < radius_m;
    if (revisit) {
      if (first) out.map_before = inserted_so_far;
      first = false;
      ++out.revisit_segments;
      out.candidates += s[i].candidates;
      out.inserted += s[i].inserted;
    }
    inserted_so_far += s[i].inserted;
  }
  out.added_ratio = out.map_before > 0 ? double(out.inserted) / double(out.map_before) : 0.0;
  return out;
}

namespace {

nlohmann::json calibration_sample_json(const frontend::CameraCalibrationSample& s) {
  const auto vec = [](const core::Vec3& v) { return nlohmann::json{v.x(), v.y(), v.z()}; };
  const core::Quat q = s.T_imu_camera.rotation().quaternion();
  return {{"t_s", double(s.t) * 1e-9},
          {"T_imu_camera",
           {{"translation", vec(s.T_imu_camera.translation())},
            {"rotation_wxyz", {q.w(), q.x(), q.y(), q.z()}}}},
          {"rotation_correction_deg", vec(s.rotation_deg)},
          {"translation_correction_m", vec(s.translation_m)},
          {"time_offset_ms", s.time_offset_ms},
          {"sigma_rotation_deg", vec(s.sigma_rotation_deg)},
          {"sigma_translation_m", vec(s.sigma_translation_m)},
          {"sigma_time_offset_ms", s.sigma_time_offset_ms}};
}

}  // namespace

nlohmann::json camera_calibration_json(const frontend::CameraCalibrationTrace& trace) {
  if (trace.empty()) return nullptr;
  nlohmann::json samples = nlohmann::json::array();
  for (const frontend::CameraCalibrationSample& s : trace.samples())
    samples.push_back(calibration_sample_json(s));
  nlohmann::json held = nullptr;  // the IMU time it was held from after a reset (s)
  if (trace.held_at() != 0) held = double(trace.held_at()) * 1e-9;
  return {{"final", calibration_sample_json(trace.latest())},
          {"held_after_reset_at_s", held},
          {"trace", samples}};
}

nlohmann::json tracking_json(const frontend::TrackingFigures& t, const SheddingFigures& shed,
                             std::uint64_t optimizer_iterations_shed,
                             std::uint64_t keyframes_shed) {
  return {{"frames", t.frames},
          {"latency_ms",
           {{"p50", t.p50_ms},
            {"p90", t.p90_ms},
            {"p99", t.p99_ms},
            {"max", t.max_ms},
            {"mean", t.mean_ms}}},
          {"late", t.late},
          {"dropped", t.dropped},
          {"resets", t.resets},
          {"waited_on_mapper_ms", t.waited_ms},
          {"waits_on_mapper", t.waits},
          {"shed",
           {{"max_level", shed.max_level_reached},
            {"frames_shedding", shed.frames_shedding},
            {"raises", shed.raises},
            {"optimizer_iterations", optimizer_iterations_shed},
            {"keyframes", keyframes_shed}}}};
}

nlohmann::json mapping_report_json(const RunDescription& d, const OfflineMappingResult& r,
                                   const eval::HeldoutReport* heldout) {
  using nlohmann::json;
  json j;
  j["packets"] = {{"accepted", r.packets}, {"rejected", r.rejected}};
  j["inputs"] = {{"bag", d.bag},         {"dataset", d.dataset},
                 {"sensors", d.sensors}, {"poses", d.poses.empty() ? json() : json(d.poses)},
                 {"source", r.source},   {"init_variant", d.init_variant},
                 {"ffm", r.ffm_note},    {"train_scale", d.train_scale},
                 {"rate", d.rate},       {"backend", r.backend_name}};
  // real_time_factor as the wire's SessionStatus has it (processing / sensor time, <= 1
  // keeps up); x_real_time its inverse (how many times faster than real time).
  j["timing"] = {{"stream_s", r.stream_s},
                 {"live_wall_s", r.live_wall_s},
                 {"refine_wall_s", r.refine_wall_s},
                 {"eval_wall_s", r.eval_wall_s},
                 {"total_wall_s", r.total_wall_s},
                 {"real_time_factor", r.stream_s > 0 ? r.live_wall_s / r.stream_s : 0.0},
                 {"x_real_time", r.live_wall_s > 0 ? r.stream_s / r.live_wall_s : 0.0},
                 {"total_over_stream", r.stream_s > 0 ? r.total_wall_s / r.stream_s : 0.0},
                 {"peak_rss_mib", r.peak_rss_mib}};
  const auto& m = r.mapper;
  j["mapper"] = {{"frames", m.frames},
                 {"keyframes", m.keyframes},
                 {"held_out", m.held_out_keyframes},
                 {"loopframes", m.loopframes},
                 {"segments", m.segments},
                 {"points", m.points},
                 {"points_dropped_uncolored", m.uncolored_dropped},
                 {"candidates", m.candidates},
                 {"inserted", m.inserted},
                 {"duplicates", m.duplicates},
                 {"sky", m.sky},
                 {"from_model", m.model},
                 {"from_pca", m.pca},
                 {"from_heuristic", m.heuristic},
                 {"init_ms", m.init_ms}};
  const auto& a = r.actor;
  j["optimizer"] = {{"live_iterations", a.iterations},
                    {"live_first_loss", a.first_loss},
                    {"live_last_loss", a.last_loss},
                    {"refine_iterations", r.refine.iterations},
                    {"refine_first_loss", r.refine.first_loss},
                    {"refine_last_loss", r.refine.last_loss},
                    {"refine_s", r.refine.seconds},
                    {"gaussians", r.gaussians.size()},
                    {"pruned", a.pruned},
                    {"training_keyframes", a.keyframes}};
  j["tracking"] = tracking_json(r.tracking, r.shedding, a.iterations_shed, m.keyframes_shed);
  j["camera_calibration"] = camera_calibration_json(r.camera_calibration);
  const RevisitSummary rv = summarize_revisits(r.segments);
  j["revisits"] = {{"segments", rv.revisit_segments},
                   {"candidates", rv.candidates},
                   {"inserted", rv.inserted},
                   {"map_before", rv.map_before},
                   {"added_ratio", rv.added_ratio}};
  {
    const loop::LoopClosureStats& l = r.loop;
    json loops = json::array();
    for (const loop::LoopClosure& c : l.loops) {
      const core::Vec3 t = c.T_from_to.translation();
      const Eigen::Quaterniond q = c.T_from_to.rotation().quaternion();
      loops.push_back({{"from", c.from},
                       {"to", c.to},
                       {"from_stamp_ns", c.from_stamp},
                       {"to_stamp_ns", c.to_stamp},
                       {"T_from_to", {t.x(), t.y(), t.z(), q.w(), q.x(), q.y(), q.z()}},
                       {"to_stored_map", c.to_stored_map},
                       {"correction_m", c.correction_m},
                       {"correction_deg", c.correction_deg},
                       {"rmse_m", c.rmse_m},
                       {"inliers", c.inliers},
                       {"source", c.source},
                       {"target", c.target},
                       {"seconds", c.seconds}});
    }
    const double total = r.total_wall_s > 0 ? r.total_wall_s : r.live_wall_s;
    j["loop_closure"] = {{"events", l.events},
                         {"events_with_candidates", l.with_candidates},
                         {"candidates_tried", l.candidates_tried},
                         {"accepted", l.accepted},
                         {"consistent_with_odometry", l.consistent},
                         {"rejections", l.rejections},
                         {"loops", loops},
                         {"segments_corrected", l.segments_corrected},
                         {"aligned_to_stored_map", l.aligned_to_stored},
                         {"busy_s", l.busy_s},
                         {"max_event_s", l.max_event_s},
                         {"share_of_runtime", total > 0 ? l.busy_s / total : 0.0},
                         {"error", l.error}};
  }
  json growth = json::array();
  for (const GrowthSample& g : r.growth)
    growth.push_back({{"wall_s", g.wall_s},
                      {"stream_s", g.stream_s},
                      {"gaussians", g.gaussians},
                      {"segments", g.segments},
                      {"rss_mib", g.rss_mib}});
  j["growth"] = growth;
  if (heldout) {
    j["heldout"] = eval::heldout_report_json(*heldout);
    j["psnr_mean"] = heldout->psnr_mean;
    j["ssim_mean"] = heldout->ssim_mean;
  } else {
    j["heldout"] = nullptr;
  }
  return j;
}

nlohmann::json write_mapping_outputs(const std::string& dir, const RunDescription& d,
                                     const OfflineMappingResult& r,
                                     const eval::HeldoutReport* heldout, int view_pngs,
                                     const nlohmann::json& extra) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw core::InputError("cannot create " + dir + ": " + ec.message());
  const auto path = [&](const std::string& f) { return (fs::path(dir) / f).string(); };

  storage::write_gaussian_ply(path("map.ply"), r.gaussians);
  storage::write_tum_trajectory(path("trajectory.tum"), r.trajectory);
  if (r.loop.accepted > 0)  // the poses before the loop corrections, for comparison
    storage::write_tum_trajectory(path("trajectory_odometry.tum"), r.trajectory_as_mapped);
  // The front-end's own poses (no loop correction, no stored map's frame): its ATE inside
  // the pipeline compares with rmgs-odometry's on the same bag.
  storage::write_tum_trajectory(path("trajectory_frontend.tum"), r.trajectory_frontend);
  nlohmann::json report = mapping_report_json(d, r, heldout);
  report.update(extra);
  open_out(path("report.json")) << report.dump(2) << "\n";
  {
    std::ofstream f = open_out(path("growth.csv"));
    f << "wall_s,stream_s,gaussians,segments,rss_mib\n";
    for (const GrowthSample& g : r.growth)
      f << g.wall_s << "," << g.stream_s << "," << g.gaussians << "," << g.segments << ","
        << g.rss_mib << "\n";
  }
  {
    std::ofstream f = open_out(path("segments.csv"));
    f << "segment,opened_at_ns,x,y,z,keyframes,held_out,points,candidates,inserted,model,pca,"
         "heuristic,sky,beta,init_ms\n";
    for (const auto& s : r.segments)
      f << s.segment_id << "," << s.opened_at << "," << s.position.x() << "," << s.position.y()
        << "," << s.position.z() << "," << s.keyframes << "," << s.held_out << "," << s.points
        << "," << s.candidates << "," << s.inserted << "," << s.model << "," << s.pca << ","
        << s.heuristic << "," << s.sky << "," << s.beta << "," << s.init_ms << "\n";
  }
  if (!heldout) return report;
  open_out(path("heldout.md")) << eval::format_heldout_markdown(*heldout);
  const int n = int(r.held_out.size());
  const int k = std::min(view_pngs, n);
  if (k <= 0) return report;
  fs::create_directories(path("views"), ec);
  if (ec) throw core::InputError("cannot create " + path("views") + ": " + ec.message());
  for (int i = 0; i < k; ++i) {
    const auto& v = r.held_out[std::size_t(k == 1 ? 0 : i * (n - 1) / (k - 1))];
    write_view_png(path("views/" + view_name(v.keyframe) + ".png"), v);
  }
  return report;
}

}  // namespace rmgs::service
