#include "sim/dataset_generator.hpp"

#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "core/error.hpp"
#include "sim/camera_model.hpp"
#include "sim/imu_model.hpp"
#include "sim/lidar_model.hpp"
#include "sim/manifest.hpp"
#include "sim/mover_records.hpp"
#include "sim/movers.hpp"
#include "sim/noise.hpp"
#include "sim/ray_caster.hpp"
#include "sim/scene.hpp"
#include "sim/terrain.hpp"
#include "sim/true_calibration.hpp"

namespace rmgs::sim {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// TUM line: seconds with all nine ns digits, then position and quaternion x y z w.
std::string tum_line(sensors::TimeNs stamp, const core::SE3& T) {
  const auto q = T.rotation().wxyz();
  const Eigen::Vector3d& p = T.translation();
  char buf[192];
  std::snprintf(buf, sizeof buf, "%" PRId64 ".%09" PRId64 " %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n",
                stamp / core::kNsPerSecond, stamp % core::kNsPerSecond, p.x(), p.y(), p.z(), q[1],
                q[2], q[3], q[0]);
  return buf;
}

void prepare_dir(const std::string& dir) {
  if (dir.empty()) throw core::InputError("no output directory given");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw core::InputError("cannot create output directory " + dir + ": " + ec.message());
  const fs::path probe = fs::path(dir) / ".rmgs-sim-write-test";
  {
    std::FILE* f = std::fopen(probe.c_str(), "wb");
    if (!f) throw core::InputError("output directory " + dir + " is not writable");
    std::fclose(f);
  }
  fs::remove(probe, ec);
}

sensors::AccelUnit accel_unit(const SimPreset& preset) {
  return preset.imu.report_in_g ? sensors::AccelUnit::kG : sensors::AccelUnit::kMetersPerSecond2;
}

}  // namespace

bag::DatasetConfig sim_dataset_config(sensors::AccelUnit accel_unit) {
  bag::DatasetConfig c;
  c.name = "sim";
  c.lidar_topic = "/livox/lidar";
  c.imu_topic = "/livox/imu";
  c.camera_topic = "/left_camera/image/compressed";
  c.imu_accel_unit = accel_unit;
  c.lidar_type = bag::kCustomMsgType;
  c.imu_type = bag::kImuType;
  c.camera_type = bag::kCompressedImageType;
  return c;
}

sensors::SensorConfig make_sensor_config(const SimPreset& preset, bool camera) {
  sensors::SensorConfig c;
  c.name = "sim_" + preset.name;
  c.has_camera = camera;
  c.camera = preset.camera.intrinsics;
  c.T_imu_lidar = preset.T_imu_lidar;
  c.T_imu_camera = preset.T_imu_camera;
  c.imu_noise = preset.imu.noise;
  c.imu_noise.rate_hz = preset.imu.rate_hz;
  c.accel_unit = accel_unit(preset);
  c.lidar_time_offset_ns = 0;  // one clock for all simulated sensors
  c.camera_time_offset_ns = 0;
  c.camera_rolling_shutter_readout_ns =
      std::llround(preset.camera.effects.rolling_shutter_readout_ms * 1e6);
  c.lidar_blind_range_m = 0.8;  // FAST-LIVO2 Avia: blind 0.8 m
  return c;
}

SimPreset apply_overrides(SimPreset preset, const GeneratorOptions& options) {
  preset.camera.effects = options.realism.camera;  // validated by CameraModel
  if (options.seed) {
    preset.seed = *options.seed;
    preset.layout.seed = *options.seed;
  }
  if (options.duration_s) {
    if (!(*options.duration_s > 0) || *options.duration_s > 24 * 3600)
      throw core::InputError("duration must be in (0, 86400] s");
    preset.duration_s = *options.duration_s;  // the motion (nominal duration) is unchanged
  }
  if (options.accel_unit) {
    if (*options.accel_unit != sensors::AccelUnit::kG &&
        *options.accel_unit != sensors::AccelUnit::kMetersPerSecond2)
      throw core::InputError("accel unit must be g or m/s^2");
    preset.imu.report_in_g = *options.accel_unit == sensors::AccelUnit::kG;
  }
  if (!(options.lidar_dropout >= 0 && options.lidar_dropout <= 1))
    throw core::InputError("lidar dropout must be a fraction in [0, 1]");
  if (const auto& b = options.camera_blackout) {
    if (!(b->start_s >= 0) || !(b->duration_s > 0) || !std::isfinite(b->start_s + b->duration_s))
      throw core::InputError("camera blackout needs a start >= 0 s and a duration > 0 s");
  }
  // After the seed: the hills are drawn from it.
  preset.trajectory.terrain = make_terrain(options.realism.terrain, preset);
  return preset;
}

bool lidar_scan_dropped(std::uint64_t seed, std::int64_t index, double fraction) {
  if (!(fraction > 0)) return false;
  const std::uint64_t key = derive_seed(seed, 0x44524F50 /* "DROP" */);
  return hashed_uniform(key, static_cast<std::uint64_t>(index)) < fraction;
}

bool in_camera_blackout(const std::optional<CameraBlackout>& blackout, double t) {
  return blackout && t >= blackout->start_s && t < blackout->start_s + blackout->duration_s;
}

GeneratorSummary generate_dataset(const SimPreset& preset_in, const GeneratorOptions& options) {
  const auto t_start = Clock::now();
  SimPreset preset = apply_overrides(preset_in, options);
  prepare_dir(options.out_dir);
  const fs::path dir(options.out_dir);

  const Trajectory traj(preset.trajectory);
  preset.layout = preset_layout(preset, traj);
  const Scene scene = build_campus(preset.layout);
  const MovingWorld movers(
      make_movers(options.realism.movers, preset.layout, traj, preset.duration_s, preset.seed));
  const RayCaster caster(scene, &movers);
  GeneratorSummary sum;
  sum.scene_wall_s = seconds_since(t_start);
  sum.preset = preset.name;
  sum.seed = preset.seed;

  ImuModel imu(preset.imu, preset.seed, !options.noise, options.realism.imu);
  preset.lidar.effects = options.realism.lidar;
  // The sensors see the world through the true calibration; sensors.yaml (below) keeps the
  // nominal one, as a user's rig file would.
  const TrueCalibration calib = draw_true_calibration(
      options.realism.calibration, preset.T_imu_lidar, preset.T_imu_camera, preset.seed);
  const LidarModel lidar(caster, preset.lidar, calib.lidar.T_imu_sensor, preset.seed,
                         !options.noise);
  std::unique_ptr<CameraModel> camera;
  if (options.camera)
    camera = std::make_unique<CameraModel>(caster, preset.camera, calib.camera.T_imu_sensor);

  const sensors::TimeNs t0 = preset.start_stamp_ns;
  const sensors::TimeNs duration_ns = core::from_seconds(preset.duration_s);
  const sensors::TimeNs imu_period = core::from_seconds(1.0 / preset.imu.rate_hz);
  const sensors::TimeNs frame_period = lidar.scan_period_ns();
  // Whole scans only (images are triggered with the scan starts); IMU and ground truth cover
  // [0, duration], so the last scan's end is inside the IMU stream.
  const std::int64_t frames = duration_ns / frame_period;
  const std::int64_t imu_samples = duration_ns / imu_period + 1;

  sum.bag_path = (dir / (preset.name + ".bag")).string();
  std::string gt, held, mover_scans = mover_scans_header();
  gt.reserve(static_cast<std::size_t>(imu_samples) * 96);
  Eigen::Vector3d last_p = Eigen::Vector3d::Zero();
  {
    bag::BagWriter bag(sum.bag_path, sim_dataset_config(accel_unit(preset)), options.compression);
    std::int64_t next_imu = 0;
    // Writes IMU samples with stamps <= until, in order (the stream is stamp ordered).
    const auto write_imu_until = [&](sensors::TimeNs until) {
      for (; next_imu < imu_samples && t0 + next_imu * imu_period <= until; ++next_imu) {
        const sensors::TimeNs stamp = t0 + next_imu * imu_period;
        const TrajectoryState s = traj.state(core::to_seconds(stamp - t0));
        bag.write(imu.measure(s, stamp));
        gt += tum_line(stamp, s.T_world_imu);
        if (next_imu > 0) sum.path_length_m += (s.T_world_imu.translation() - last_p).norm();
        last_p = s.T_world_imu.translation();
        ++sum.imu_messages;
      }
    };
    for (std::int64_t k = 0; k < frames; ++k) {
      const sensors::TimeNs stamp = t0 + k * frame_period;
      write_imu_until(stamp);
      if (lidar_scan_dropped(preset.seed, k, options.lidar_dropout)) {
        ++sum.lidar_scans_dropped;
      } else {
        LidarScanStats st;
        // Stamps on the LiDAR's clock: scan k fires at trajectory time k·period but is
        // stamped t0 + offset + k·period.
        const sensors::LidarScan scan = lidar.scan(traj, t0 + calib.lidar_time_offset_ns, k, &st);
        // Recorded when the scan is complete, as a recorder on a real Avia writes it.
        bag.write(scan, scan.stamp + frame_period);
        ++sum.lidar_messages;
        sum.lidar_points += st.returned;
        sum.lidar_shots += st.shots;
        sum.lidar_mover_points += st.movers;
        // movers.csv is written only with movers.
        if (!movers.empty()) mover_scans += mover_scan_line(scan.stamp, st.returned, st.movers);
      }
      if (camera) {
        if (in_camera_blackout(options.camera_blackout,
                               core::to_seconds(k * camera->period_ns()))) {
          ++sum.images_blacked_out;
        } else {
          // The image shows the scene at trajectory time k·period, stamped with the offset.
          const sensors::CameraImage img =
              camera->capture(traj, t0 + calib.camera_time_offset_ns, k);
          bag.write(img);
          ++sum.image_messages;
          if (img.held_out) {
            held += std::to_string(img.stamp) + "\n";
            ++sum.held_out_images;
          }
        }
      }
      if (options.progress) options.progress(k + 1, frames);
    }
    write_imu_until(t0 + duration_ns);
    bag.close();
  }
  sum.duration_s = core::to_seconds(duration_ns);
  sum.bag_bytes = fs::file_size(sum.bag_path);

  write_text_file((dir / "groundtruth.tum").string(), gt);
  write_text_file((dir / "held_out.txt").string(), held);
  if (!movers.empty()) {
    write_text_file((dir / "movers.csv").string(), mover_scans);
    write_text_file((dir / "mover_tracks.csv").string(), mover_tracks_csv(movers.movers()));
  }
  write_text_file((dir / "sensors.yaml").string(),
                  sensors::sensor_config_to_yaml(make_sensor_config(preset, options.camera)));
  // The dataset declares its evaluation views, so tools reading the bag mark them held out.
  bag::DatasetConfig dataset = sim_dataset_config(accel_unit(preset));
  dataset.held_out_stamps_path = "held_out.txt";
  // Without images the bag has no camera topic; declaring one makes readers refuse the bag.
  if (!options.camera) dataset.camera_topic.clear();
  write_text_file((dir / "dataset.yaml").string(), bag::dataset_config_to_yaml(dataset));
  write_text_file((dir / "manifest.json").string(),
                  make_manifest(preset, options, traj, sum, movers.movers()).dump(2) + "\n");
  sum.wall_s = seconds_since(t_start);
  return sum;
}

}  // namespace rmgs::sim
