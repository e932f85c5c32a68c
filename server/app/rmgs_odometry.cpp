// rmgs-odometry: the front-end alone on a bag, as fast as possible or paced at a multiple of
// the recorded rate: writes the estimated IMU trajectory (TUM) and prints per-frame timing,
// memory and the tracking figures the pipeline reports (frontend/tracking_figures.hpp), so
// the front-end alone compares with the front-end inside `rmgs run`.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "bag/bag_reader.hpp"
#include "bag/dataset_config.hpp"
#include "core/allocator_tuning.hpp"
#include "core/command_line.hpp"
#include "core/config_node.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/process_memory.hpp"
#include "core/progress_bar.hpp"
#include "core/stream_pacer.hpp"
#include "frontend/estimator.hpp"
#include "frontend/tracking_figures.hpp"
#include "sensors/sensor_config.hpp"
#include "storage/tum_trajectory.hpp"

namespace {

using namespace rmgs;

void usage(std::FILE* f) {
  std::fprintf(f,
               "usage: rmgs-odometry BAG --dataset D.yaml --sensors S.yaml --out est.tum\n"
               "                     [--mode lio|livo] [--config F.yaml] [--rate R|max]\n"
               "                     [--calibration-out calib.csv] [--log-level L]\n"
               "  BAG          ROS1 bag with the dataset's IMU, LiDAR and camera topics\n"
               "  --dataset    topic configuration (config/datasets/*.yaml)\n"
               "  --sensors    rig calibration (config/sensors/*.yaml)\n"
               "  --out        estimated T_world_imu per update, TUM (t tx ty tz qx qy qz qw)\n"
               "  --mode       lio: LiDAR-inertial, updates at scan ends; livo (default):\n"
               "               LiDAR-inertial-visual, updates at image times\n"
               "  --config     YAML with a `frontend:` section (defaults: FAST-LIVO2 Avia)\n"
               "  --rate       R x the recorded rate, or max (default) = as fast as possible\n"
               "  --calibration-out  livo: the online camera calibration over time, CSV\n"
               "               (estimate and sigma; frontend/visual/camera_calibration.hpp)\n"
               "  --log-level  trace|debug|info|warn|error (default info)\n");
}

struct Options {
  std::string bag, dataset, sensors, out, mode, config, calibration_out, log_level = "info";
  double rate = 0;  // 0: as fast as possible
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, std::size_t(q * double(v.size() - 1) + 0.5));
  return v[i];
}

// The online camera calibration's last estimate (livo).
void print_calibration(const frontend::CameraCalibrationTrace& trace) {
  if (trace.empty()) return;
  const frontend::CameraCalibrationSample& s = trace.latest();
  std::printf(
      "camera calibration at t = %.1f s: rotation correction %.3f deg (sigma %.3f), "
      "translation correction %.1f mm (sigma %.1f), time offset %.2f ms (sigma %.2f)\n",
      double(s.t) * 1e-9, s.rotation_deg.norm(), s.sigma_rotation_deg.norm(),
      s.translation_m.norm() * 1e3, s.sigma_translation_m.norm() * 1e3, s.time_offset_ms,
      s.sigma_time_offset_ms);
  if (trace.held_at() != 0)
    std::printf(
        "camera calibration held at sensors.yaml's values from t = %.1f s on: the front-end "
        "was reset while it was being estimated (visual.calibration.hold_after_reset)\n",
        double(trace.held_at()) * 1e-9);
}

// The online LiDAR–IMU extrinsic's last estimate, when the LiDAR update estimates it.
void print_lidar_extrinsic(const frontend::LioUpdateConfig& lio, const frontend::Belief& b,
                           const core::SE3& nominal_T_imu_lidar) {
  if (!lio.estimate_extrinsic_rotation && !lio.estimate_extrinsic_translation) return;
  using namespace frontend;
  const core::SE3 T = b.x.lidar_correction() * nominal_T_imu_lidar;
  const core::Quat q = T.rotation().quaternion();
  const double deg = 180.0 / M_PI;
  std::printf(
      "LiDAR extrinsic: rotation correction %.3f deg (sigma %.3f), translation correction "
      "%.1f mm (sigma %.1f); T_imu_lidar t = (%.4f, %.4f, %.4f) q_wxyz = (%.7f, %.7f, %.7f, "
      "%.7f)\n",
      b.x.lidar_rot_correction.log().norm() * deg,
      std::sqrt(b.P.block<3, 3>(kLidRot, kLidRot).trace()) * deg,
      b.x.lidar_pos_correction.norm() * 1e3,
      std::sqrt(b.P.block<3, 3>(kLidPos, kLidPos).trace()) * 1e3, T.translation().x(),
      T.translation().y(), T.translation().z(), q.w(), q.x(), q.y(), q.z());
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  rmgs::core::CommandLine cl(argc, argv, "rmgs-odometry");
  while (cl.next()) {
    const std::string a = cl.arg();
    const auto value = [&cl] { return cl.value(); };
    if (a == "--dataset")
      o.dataset = value();
    else if (a == "--sensors")
      o.sensors = value();
    else if (a == "--out")
      o.out = value();
    else if (a == "--mode")
      o.mode = value();
    else if (a == "--config")
      o.config = value();
    else if (a == "--calibration-out")
      o.calibration_out = value();
    else if (a == "--log-level")
      o.log_level = value();
    else if (a == "--rate") {
      const std::string v = value();
      const std::optional<double> r = v == "max" ? 0.0 : core::parse_decimal(v);
      o.rate = r.value_or(0.0);
      if (v != "max" && !(o.rate > 0)) {
        std::fprintf(stderr, "rmgs-odometry: --rate wants a positive number or max, got %s\n",
                     v.c_str());
        return 2;
      }
    } else if (a == "-h" || a == "--help") {
      usage(stdout);
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "rmgs-odometry: unknown option %s\n", a.c_str());
      usage(stderr);
      return 2;
    } else if (o.bag.empty()) {
      o.bag = a;
    } else {
      std::fprintf(stderr, "rmgs-odometry: more than one bag given (%s)\n", a.c_str());
      return 2;
    }
  }
  if (o.bag.empty() || o.dataset.empty() || o.sensors.empty() || o.out.empty()) {
    std::fprintf(stderr, "rmgs-odometry: BAG, --dataset, --sensors and --out are required\n");
    usage(stderr);
    return 2;
  }
  try {
    core::init_logging(o.log_level);
    core::keep_freed_memory();
    frontend::FrontendConfig cfg;
    if (!o.config.empty()) {
      const core::ConfigNode root = core::ConfigNode::load_file(o.config);
      cfg = frontend::parse_frontend_config(root.child("frontend"));
    }
    if (!o.mode.empty()) cfg.mode = frontend::parse_frontend_mode(o.mode);
    const sensors::SensorConfig rig = sensors::load_sensor_config(o.sensors);
    const bag::DatasetConfig dataset = bag::load_dataset_config(o.dataset);
    bag::BagReader reader(o.bag, dataset);
    frontend::Estimator est(cfg, rig);
    std::printf("rmgs-odometry: %s, mode %s, rig %s\n", o.bag.c_str(), to_string(est.mode()),
                rig.name.c_str());

    using clock = std::chrono::steady_clock;
    const auto ms = [](clock::duration d) {
      return std::chrono::duration<double, std::milli>(d).count();
    };
    std::vector<double> frame_ms;
    frontend::FrameTiming stage_sum;
    storage::TumTrajectory traj;
    std::vector<frontend::FrontendFrame> frames;
    const auto take = [&](double spent) {
      for (const auto& f : frames) {
        traj.push_back({f.stamp, f.T_world_imu});
        frame_ms.push_back(spent / double(frames.size()));
        stage_sum += f.timing;
      }
      frames.clear();
    };
    core::ProgressBar bar("odometry", reader.message_count());
    const auto t0 = clock::now();
    std::uint64_t n = 0;
    core::TimeNs first = 0, last = 0;
    frontend::TrackingRecorder tracking;
    core::StreamPacer pacer(o.rate);
    while (auto p = reader.next()) {
      const core::TimeNs s = sensors::packet_stamp(*p);
      if (n == 0) first = s;
      last = std::max(last, s);
      pacer.wait(s);  // as run_offline_mapping paces
      const auto a = clock::now();
      est.push(*p, &frames);
      // The packet arrives when it is read: the latency of the poses it completes is the
      // push's time, as the pipeline measures from its push().
      const double spent = ms(clock::now() - a);
      for (const auto& f : frames)
        tracking.add_frame(f.stamp, spent);
      if (!frames.empty()) take(spent);
      if (++n % 200 == 0) bar.update(n, "frames " + std::to_string(est.status().frames));
    }
    const auto a = clock::now();
    est.finish(&frames);
    if (!frames.empty()) take(ms(clock::now() - a));
    bar.finish("frames " + std::to_string(est.status().frames));
    const double wall_s = ms(clock::now() - t0) * 1e-3;
    storage::write_tum_trajectory(o.out, traj);

    const auto& st = est.status();
    if (!st.initialized) throw core::InputError("the IMU never initialized: " + st.init_message);
    double mean = 0;
    for (double v : frame_ms)
      mean += v;
    mean = frame_ms.empty() ? 0 : mean / double(frame_ms.size());
    const double duration_s = double(last - first) * 1e-9;
    std::printf(
        "\n| frames | mean ms | median ms | p99 ms | max ms | peak RSS MiB | map voxels "
        "| x real time |\n|---|---|---|---|---|---|---|---|\n");
    std::printf("| %zu | %.2f | %.2f | %.2f | %.2f | %.1f | %zu | %.1f |\n", frame_ms.size(), mean,
                percentile(frame_ms, 0.5), percentile(frame_ms, 0.99),
                frame_ms.empty() ? 0.0 : *std::max_element(frame_ms.begin(), frame_ms.end()),
                core::peak_resident_mib(), st.map_voxels, wall_s > 0 ? duration_s / wall_s : 0.0);
    const double nf = frame_ms.empty() ? 1.0 : double(frame_ms.size());
    std::printf(
        "\nmean ms per stage: propagate %.2f, undistort %.2f, LiDAR update %.2f, visual "
        "update %.2f, map update %.2f, image decode %.2f, frame output %.2f\n",
        stage_sum.propagate / nf, stage_sum.undistort / nf, stage_sum.lio / nf,
        stage_sum.visual / nf, stage_sum.map / nf, stage_sum.image / nf, stage_sum.output / nf);
    std::printf(
        "LiDAR updates rejected %llu, recoveries %llu, visual updates %llu (limited by the "
        "LiDAR %llu), images dropped %llu, LiDAR-only updates (camera timeout) %llu, IMU gaps "
        "over max_gap_s %llu, IMU samples skipped %llu\n",
        (unsigned long long)st.lio_rejected, (unsigned long long)st.recoveries,
        (unsigned long long)st.visual_applied, (unsigned long long)st.visual_limited,
        (unsigned long long)st.images_dropped, (unsigned long long)st.lidar_only_updates,
        (unsigned long long)st.imu_long_gaps, (unsigned long long)st.imu_skipped);
    std::printf(
        "moving objects: LiDAR rows down-weighted %llu, free-space beams %llu, map planes "
        "cleared %llu, voxels cleared %llu\n",
        (unsigned long long)st.lio_downweighted, (unsigned long long)st.free_space_rays,
        (unsigned long long)st.map_planes_cleared, (unsigned long long)st.map_voxels_cleared);
    tracking.set_counts(st.images_dropped, st.recoveries);
    std::printf("%s\n", frontend::format_tracking_line(tracking.figures()).c_str());
    print_calibration(est.calibration_trace());
    print_lidar_extrinsic(est.config().lio, est.belief(), rig.T_imu_lidar);
    if (!o.calibration_out.empty()) {
      frontend::write_calibration_csv(o.calibration_out, est.calibration_trace());
      std::printf("camera calibration trace: %s\n", o.calibration_out.c_str());
    }
    std::printf("trajectory: %s (%zu poses)\n", o.out.c_str(), traj.size());
  } catch (const core::ConfigError& e) {
    std::fprintf(stderr, "rmgs-odometry: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmgs-odometry: %s\n", e.what());
    return 1;
  }
  return 0;
}
