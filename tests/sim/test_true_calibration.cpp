// The realism profile's calibration errors: the data is made with the true extrinsics and
// time offsets, sensors.yaml keeps the nominal ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <unistd.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "bag/bag_reader.hpp"
#include "core/error.hpp"
#include "sensors/sensor_config.hpp"
#include "sim/camera_model.hpp"
#include "sim/dataset_generator.hpp"
#include "sim/ray_caster.hpp"
#include "sim/scene.hpp"
#include "sim/true_calibration.hpp"

namespace rmgs::sim {
namespace {
namespace fs = std::filesystem;

constexpr double kDeg = M_PI / 180;
constexpr double kRotationDeg = 1.0, kTranslationM = 0.05, kOffsetMs = 20;
// The run: 4.5 s of small_loop; its last frame (index 44, 4.4 s) is past the start of the
// motion, moving ~3 cm in the offset.
constexpr std::int64_t kFrames = 45, kLast = kFrames - 1;
constexpr double kLastTime = 4.4;

double angle_between(const core::SO3& a, const core::SO3& b) {
  return (a.inverse() * b).log().norm();
}

TEST(TrueCalibration, ZeroErrorsKeepTheNominalBits) {
  const SimPreset p = make_preset("small_loop");
  const TrueCalibration t = draw_true_calibration({}, p.T_imu_lidar, p.T_imu_camera, 1);
  EXPECT_EQ(t.lidar.T_imu_sensor.matrix(), p.T_imu_lidar.matrix());
  EXPECT_EQ(t.camera.T_imu_sensor.matrix(), p.T_imu_camera.matrix());
  EXPECT_EQ(t.lidar_time_offset_ns, 0);
  EXPECT_EQ(t.camera_time_offset_ns, 0);
}

TEST(TrueCalibration, ErrorsHaveExactlyTheRequestedSizeAndSeededAxes) {
  const SimPreset p = make_preset("small_loop");
  CalibrationErrors e;
  e.lidar_imu_rotation_deg = 0.2;
  e.lidar_imu_translation_m = 0.01;
  e.camera_imu_rotation_deg = 0.5;
  e.camera_imu_translation_m = 0.02;
  e.camera_time_offset_ms = 5;
  e.lidar_time_offset_ms = 1.5;
  const TrueCalibration t = draw_true_calibration(e, p.T_imu_lidar, p.T_imu_camera, 7);
  EXPECT_NEAR(angle_between(t.lidar.T_imu_sensor.rotation(), p.T_imu_lidar.rotation()), 0.2 * kDeg,
              1e-12);
  EXPECT_NEAR(angle_between(t.camera.T_imu_sensor.rotation(), p.T_imu_camera.rotation()),
              0.5 * kDeg, 1e-12);
  EXPECT_NEAR((t.lidar.T_imu_sensor.translation() - p.T_imu_lidar.translation()).norm(), 0.01,
              1e-15);
  EXPECT_NEAR((t.camera.T_imu_sensor.translation() - p.T_imu_camera.translation()).norm(), 0.02,
              1e-15);
  EXPECT_EQ(t.camera_time_offset_ns, 5'000'000);
  EXPECT_EQ(t.lidar_time_offset_ns, 1'500'000);
  // Seeded: the same seed the same axes, another seed others; the LiDAR's axis does not
  // depend on whether the camera is perturbed.
  const TrueCalibration same = draw_true_calibration(e, p.T_imu_lidar, p.T_imu_camera, 7);
  EXPECT_EQ(same.lidar.rotation_axis, t.lidar.rotation_axis);
  const TrueCalibration other = draw_true_calibration(e, p.T_imu_lidar, p.T_imu_camera, 8);
  EXPECT_LT(other.lidar.rotation_axis.dot(t.lidar.rotation_axis), 0.999);
  CalibrationErrors lidar_only = e;
  lidar_only.camera_imu_rotation_deg = lidar_only.camera_imu_translation_m = 0;
  EXPECT_EQ(draw_true_calibration(lidar_only, p.T_imu_lidar, p.T_imu_camera, 7).lidar.rotation_axis,
            t.lidar.rotation_axis);
  e.lidar_time_offset_ms = 1000;
  EXPECT_THROW(draw_true_calibration(e, p.T_imu_lidar, p.T_imu_camera, 7), core::InputError);
  e.lidar_time_offset_ms = 1;
  e.lidar_imu_rotation_deg = 180;
  EXPECT_THROW(draw_true_calibration(e, p.T_imu_lidar, p.T_imu_camera, 7), core::InputError);
}

// One short small_loop (moving at the end) with large errors, so they are plain to see.
struct MiscalibratedRun {
  fs::path dir = fs::path(RMGS_BINARY_DIR) / "test-sim-out" /
                 (std::to_string(::getpid()) + "-true-calibration");
  SimPreset preset;
  GeneratorOptions options;
  TrueCalibration truth;
  std::optional<Trajectory> traj;
  std::optional<Scene> scene;
  std::optional<RayCaster> caster;
  sensors::LidarScan last_scan;
  sensors::CameraImage last_image;
  std::int64_t scans = 0, images = 0;

  MiscalibratedRun() {
    fs::remove_all(dir);
    options.out_dir = dir.string();
    options.duration_s = kFrames / 10.0;
    options.noise = false;  // exact ranges: a point lies on the surface to float precision
    CalibrationErrors& c = options.realism.calibration;
    c.lidar_imu_rotation_deg = c.camera_imu_rotation_deg = kRotationDeg;
    c.lidar_imu_translation_m = c.camera_imu_translation_m = kTranslationM;
    c.lidar_time_offset_ms = c.camera_time_offset_ms = kOffsetMs;
    options.realism.name = "custom";
    preset = apply_overrides(make_preset("small_loop"), options);
    generate_dataset(preset, options);
    truth = draw_true_calibration(c, preset.T_imu_lidar, preset.T_imu_camera, preset.seed);
    traj.emplace(preset.trajectory);
    preset.layout = preset_layout(preset, *traj);
    scene.emplace(build_campus(preset.layout));
    caster.emplace(*scene);
    bag::BagReader reader((dir / "small_loop.bag").string(), sim_dataset_config());
    while (auto p = reader.next()) {
      if (auto* s = std::get_if<sensors::LidarScan>(&*p)) last_scan = *s, ++scans;
      if (auto* s = std::get_if<sensors::CameraImage>(&*p)) last_image = *s, ++images;
    }
  }
};

const MiscalibratedRun& run() {
  static const MiscalibratedRun r;
  return r;
}

TEST(TrueCalibration, SensorsYamlKeepsTheNominalCalibrationAndTheManifestTheTrue) {
  const MiscalibratedRun& r = run();
  const sensors::SensorConfig yaml = sensors::load_sensor_config((r.dir / "sensors.yaml").string());
  EXPECT_TRUE(yaml.T_imu_lidar.matrix().isApprox(r.preset.T_imu_lidar.matrix(), 1e-12));
  EXPECT_TRUE(yaml.T_imu_camera.matrix().isApprox(r.preset.T_imu_camera.matrix(), 1e-12));
  EXPECT_EQ(yaml.lidar_time_offset_ns, 0);
  EXPECT_EQ(yaml.camera_time_offset_ns, 0);
  std::ifstream f(r.dir / "manifest.json");
  const nlohmann::json truth = nlohmann::json::parse(f)["realism"]["truth"]["calibration"];
  const auto& t = truth["T_imu_lidar"]["translation"];
  const Eigen::Vector3d p_true(t[0], t[1], t[2]);
  EXPECT_NEAR((p_true - r.truth.lidar.T_imu_sensor.translation()).norm(), 0, 1e-12);
  EXPECT_EQ(truth["lidar_time_offset_ns"], 20'000'000);
  // The front-end adds sensors.yaml's offset to a stamp: undoing a +20 ms stamp error
  // takes −20 ms.
  EXPECT_EQ(truth["yaml_camera_time_offset_ns"], -20'000'000);
}

// |range − cast distance| of each real return when the scan is placed with `T_imu_lidar`
// and its stamps shifted back by `offset_ns`: 0 where that is how the scan was made.
std::vector<double> surface_residuals(const MiscalibratedRun& r, const core::SE3& T_imu_lidar,
                                      sensors::TimeNs offset_ns, std::vector<double>* ranges) {
  std::vector<double> res;
  for (const sensors::LidarPoint& lp : r.last_scan.points) {
    const Eigen::Vector3d p(lp.x, lp.y, lp.z);
    if (p.norm() < 1) continue;  // no-return zero points, and the carrier's own body
    const double t =
        core::to_seconds(r.last_scan.stamp + lp.offset_ns - offset_ns - r.preset.start_stamp_ns);
    const core::SE3 T = r.traj->pose_scene(t) * T_imu_lidar;
    Ray ray;
    ray.origin = T.translation().cast<float>();
    ray.direction = (T.rotation() * p.normalized()).cast<float>();
    ray.max_range = 1000;
    Hit hit;
    r.caster->cast(&ray, 1, &hit);
    res.push_back(hit.valid ? std::abs(hit.distance - p.norm()) : 1e3);
    if (ranges) ranges->push_back(p.norm());
  }
  return res;
}

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * (v.size() - 1))];
}

TEST(TrueCalibration, LidarPointsLieOnTheSceneWithTheTrueExtrinsicAndTime) {
  const MiscalibratedRun& r = run();
  ASSERT_EQ(r.scans, kFrames);
  const sensors::TimeNs off = r.truth.lidar_time_offset_ns;
  // Stamped 20 ms late: scan k fired at k·period.
  EXPECT_EQ(r.last_scan.stamp, r.preset.start_stamp_ns + kLast * 100'000'000LL + off);
  // Moving at the end, or the time offset would show nothing.
  const double t_end = kLastTime;
  ASSERT_GT((r.traj->pose_world(t_end).translation() -
             r.traj->pose_world(t_end - kOffsetMs / 1000).translation())
                .norm(),
            0.02);
  std::vector<double> ranges;
  const std::vector<double> exact = surface_residuals(r, r.truth.lidar.T_imu_sensor, off, &ranges);
  ASSERT_GT(exact.size(), 5000u);
  EXPECT_LT(quantile(exact, 0.5), 1e-5);   // ~2e-7 m: float rounding
  EXPECT_LT(quantile(exact, 0.95), 1e-3);  // the rest: depth edges
  // With the nominal extrinsic (what sensors.yaml says) the points are off the surface by
  // up to angle·range (a range error of angle·range·tan(incidence) on a plane).
  const std::vector<double> nominal = surface_residuals(r, r.preset.T_imu_lidar, off, nullptr);
  std::vector<double> relative(nominal.size());
  for (std::size_t i = 0; i < nominal.size(); ++i)
    relative[i] = nominal[i] / (kRotationDeg * kDeg * ranges[i] + kTranslationM);
  EXPECT_GT(quantile(nominal, 0.5), 0.01);  // ~9 cm at 1°
  EXPECT_GT(quantile(relative, 0.5), 0.1);
  EXPECT_LT(quantile(relative, 0.5), 3.0);
  // Taking the stamps at face value (sensors.yaml's zero offset) misplaces them too.
  const std::vector<double> unshifted =
      surface_residuals(r, r.truth.lidar.T_imu_sensor, 0, nullptr);
  EXPECT_GT(quantile(unshifted, 0.5), 0.005);  // ~2 cm: 3 cm of motion in 20 ms
}

// Mean absolute difference (8-bit levels) between the last image of the bag and the scene
// rendered at trajectory time t through T_imu_camera.
double image_difference(const MiscalibratedRun& r, const core::SE3& T_imu_camera, double t) {
  const cv::Mat bag_bgr = cv::imdecode(r.last_image.data, cv::IMREAD_COLOR);
  CameraModel camera(*r.caster, r.preset.camera, T_imu_camera);
  ShadingParams shading = r.preset.camera.shading;
  shading.exposure = static_cast<float>(camera.exposure(kLastTime));  // the image's exposure
  const CameraRenderer renderer(*r.caster, r.preset.camera.intrinsics);
  cv::Mat rgb = renderer.render(r.traj->pose_scene(t) * T_imu_camera, shading), bgr, diff;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  cv::absdiff(bag_bgr, bgr, diff);
  const cv::Scalar m = cv::mean(diff);
  return (m[0] + m[1] + m[2]) / 3;
}

TEST(TrueCalibration, ImageShowsTheSceneAtItsStampMinusTheOffsetThroughTheTrueExtrinsic) {
  const MiscalibratedRun& r = run();
  ASSERT_EQ(r.images, kFrames);
  const sensors::TimeNs t0 = r.preset.start_stamp_ns, off = r.truth.camera_time_offset_ns;
  EXPECT_EQ(r.last_image.stamp, t0 + kLast * 100'000'000LL + off);
  CameraModel true_camera(*r.caster, r.preset.camera, r.truth.camera.T_imu_sensor);
  // Without an offset the same pixels carry a stamp exactly `off` earlier.
  const sensors::CameraImage at_capture = true_camera.capture(*r.traj, t0, kLast);
  EXPECT_EQ(at_capture.stamp, r.last_image.stamp - off);
  EXPECT_EQ(at_capture.data, r.last_image.data);
  // Rendered at the capture time through the true extrinsic, the picture matches to JPEG
  // precision; at the stamp itself, or through the nominal extrinsic, it does not.
  const double t_capture = kLastTime, t_stamp = t_capture + kOffsetMs / 1000;
  const double exact = image_difference(r, r.truth.camera.T_imu_sensor, t_capture);
  EXPECT_LT(exact, 2);  // JPEG quality 90: ~1.3 levels
  EXPECT_GT(image_difference(r, r.truth.camera.T_imu_sensor, t_stamp), 2 * exact + 1);
  EXPECT_GT(image_difference(r, r.preset.T_imu_camera, t_capture), 2 * exact + 1);
}

TEST(TrueCalibration, SameSeedAndProfileGiveTheSameBytes) {
  // Calibration and IMU errors of typical (this file's and imu_errors' effects), twice.
  GeneratorOptions o;
  o.duration_s = 0.5;
  o.realism = only_effects(
      realism_profile("typical"),
      {"lidar_imu_extrinsic", "camera_imu_extrinsic", "camera_time_offset", "lidar_time_offset",
       "imu_scale", "imu_misalignment", "imu_turn_on_bias", "imu_vibration"});
  const fs::path base = fs::path(RMGS_BINARY_DIR) / "test-sim-out" / std::to_string(::getpid());
  std::vector<std::string> bytes;
  for (const char* name : {"-typical-a", "-typical-b"}) {
    const fs::path dir = base.string() + name;
    fs::remove_all(dir);
    o.out_dir = dir.string();
    generate_dataset(make_preset("small_loop"), o);
    for (const char* f : {"small_loop.bag", "manifest.json", "sensors.yaml", "groundtruth.tum"}) {
      std::ifstream in(dir / f, std::ios::binary);
      bytes.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
  }
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_FALSE(bytes[i].empty()) << i;
    EXPECT_EQ(bytes[i], bytes[i + 4]) << i;
  }
}

}  // namespace
}  // namespace rmgs::sim
