// The rig's IMU noise densities (sensors.yaml) reach the filter: two rigs that differ only in
// their noise give different propagated covariances, and frontend.propagation's keys
// override the rig's values one by one.
#include <gtest/gtest.h>

#include "frontend/estimator.hpp"
#include "frontend/imu/rig_imu.hpp"

namespace rmgs::frontend {
namespace {

constexpr core::TimeNs kT0 = 1'000'000'000'000;  // any positive epoch stamp
constexpr core::TimeNs kImuStep = 5'000'000;     // 200 Hz

sensors::SensorConfig lidar_rig(double accel_density, double gyro_density) {
  sensors::SensorConfig rig;
  rig.name = "noise-test";
  rig.has_camera = false;
  rig.accel_unit = sensors::AccelUnit::kMetersPerSecond2;
  rig.imu_noise.accel_noise_density = accel_density;
  rig.imu_noise.gyro_noise_density = gyro_density;
  return rig;
}

// 1 s of a sensor at rest (the IMU initializes on the first 0.5 s) and one 100 ms LiDAR scan
// of a wall 5 m ahead from 0.6 s: the first frame carries the covariance propagated from
// the initialization to the scan end (the first scan only starts the map, no update).
// `hole_s`: IMU samples strictly inside (from, to) (s after kT0) are left out.
std::vector<sensors::SensorPacket> rest_and_one_scan(std::pair<double, double> hole_s = {0, 0}) {
  std::vector<sensors::SensorPacket> stream;
  const core::TimeNs scan_at = kT0 + 600'000'000;
  const core::TimeNs hole_from = kT0 + core::from_seconds(hole_s.first);
  const core::TimeNs hole_to = kT0 + core::from_seconds(hole_s.second);
  for (core::TimeNs t = kT0; t <= kT0 + 1'000'000'000; t += kImuStep) {
    if (t == scan_at) {
      sensors::LidarScan scan;
      scan.stamp = scan_at;
      for (int i = 0; i < 400; ++i) {
        sensors::LidarPoint p;
        p.x = 5.0f;
        p.y = -2.0f + 0.2f * float(i % 20);
        p.z = -1.0f + 0.1f * float(i / 20);
        p.offset_ns = std::uint32_t(i) * 250'000u;  // 0 to 100 ms
        scan.points.push_back(p);
      }
      stream.emplace_back(std::move(scan));
    }
    if (t > hole_from && t < hole_to) continue;
    sensors::ImuSample s;
    s.stamp = t;
    s.accel = Eigen::Vector3d(0, 0, sensors::kStandardGravity);
    s.unit = sensors::AccelUnit::kMetersPerSecond2;
    stream.emplace_back(s);
  }
  return stream;
}

// The first frame's 6×6 pose covariance (rotation, position).
Eigen::Matrix<double, 6, 6> first_pose_cov(const FrontendConfig& config,
                                           const sensors::SensorConfig& rig) {
  Estimator est(config, rig);
  std::vector<FrontendFrame> frames;
  for (const auto& p : rest_and_one_scan())
    est.push(p, &frames);
  est.finish(&frames);
  EXPECT_TRUE(est.status().initialized) << est.status().init_message;
  if (frames.empty()) {
    ADD_FAILURE() << "no frame";
    return Eigen::Matrix<double, 6, 6>::Zero();
  }
  return frames.front().pose_cov;
}

FrontendConfig lio() {
  FrontendConfig c;
  c.mode = FrontendMode::kLio;
  return c;
}

TEST(EstimatorImuNoise, TheFilterUsesTheRigsDensities) {
  const sensors::SensorConfig rig = lidar_rig(2e-3, 3e-4);  // the simulator's BMI088-like IMU
  const Estimator est(lio(), rig);
  const PropagationConfig want = propagation_config_from_noise(rig.imu_noise);
  EXPECT_DOUBLE_EQ(est.propagation_config().acc_cov, want.acc_cov);
  EXPECT_DOUBLE_EQ(est.propagation_config().gyr_cov, want.gyr_cov);
  EXPECT_DOUBLE_EQ(est.propagation_config().b_acc_cov, want.b_acc_cov);
  EXPECT_DOUBLE_EQ(est.propagation_config().b_gyr_cov, want.b_gyr_cov);
}

TEST(EstimatorImuNoise, ANoisierGyroWidensThePropagatedRotation) {
  const auto quiet = first_pose_cov(lio(), lidar_rig(2e-3, 3e-4));
  const auto noisy = first_pose_cov(lio(), lidar_rig(2e-3, 0.05));
  const double quiet_rot = quiet.topLeftCorner<3, 3>().trace();
  const double noisy_rot = noisy.topLeftCorner<3, 3>().trace();
  // 0.05² · 200 · dt² per step over ≥ 0.2 s of propagation: above 3 · 40 · 1.25e-5.
  EXPECT_GT(noisy_rot - quiet_rot, 1e-3) << quiet_rot << " vs " << noisy_rot;
  // The same rig twice: the same covariance (the comparison above is not run-to-run noise).
  EXPECT_TRUE(first_pose_cov(lio(), lidar_rig(2e-3, 3e-4)).isApprox(quiet, 1e-12));
}

TEST(EstimatorImuNoise, FrontendKeysOverrideTheRig) {
  const sensors::SensorConfig quiet = lidar_rig(2e-3, 3e-4);
  const sensors::SensorConfig noisy = lidar_rig(0.05, 0.05);
  // The quiet rig with the noisy rig's four values as overrides filters as the noisy rig.
  FrontendConfig c = lio();
  const PropagationConfig n = propagation_config_from_noise(noisy.imu_noise);
  c.propagation.acc_cov = n.acc_cov;
  c.propagation.gyr_cov = n.gyr_cov;
  c.propagation.b_acc_cov = n.b_acc_cov;
  c.propagation.b_gyr_cov = n.b_gyr_cov;
  EXPECT_TRUE(first_pose_cov(c, quiet).isApprox(first_pose_cov(lio(), noisy), 1e-12));
  // One override leaves the other three at the rig's values.
  FrontendConfig one = lio();
  one.propagation.gyr_cov = 0.3;
  const Estimator est(one, quiet);
  const PropagationConfig q = propagation_config_from_noise(quiet.imu_noise);
  EXPECT_DOUBLE_EQ(est.propagation_config().gyr_cov, 0.3);
  EXPECT_DOUBLE_EQ(est.propagation_config().acc_cov, q.acc_cov);
  EXPECT_DOUBLE_EQ(est.propagation_config().b_gyr_cov, q.b_gyr_cov);
}

// propagation.max_gap_s decides which IMU holes the estimator reports.
TEST(EstimatorImuNoise, ImuGapsBeyondMaxGapAreCounted) {
  const auto gaps = [](double max_gap_s) {
    FrontendConfig c = lio();
    c.propagation.max_gap_s = max_gap_s;
    Estimator est(c, lidar_rig(2e-3, 3e-4));
    std::vector<FrontendFrame> frames;
    for (const auto& p : rest_and_one_scan({0.55, 0.68}))  // 130 ms without samples
      est.push(p, &frames);
    est.finish(&frames);
    EXPECT_EQ(frames.size(), 1u);
    return est.status().imu_long_gaps;
  };
  EXPECT_EQ(gaps(0.1), 1u);
  EXPECT_EQ(gaps(0.2), 0u);
}

// The densities are converted at rate_hz and a sample's own unit wins: a stream that
// contradicts the rig is reported.
TEST(EstimatorImuNoise, AStreamThatContradictsTheRigIsReported) {
  const sensors::SensorConfig rig = lidar_rig(2e-3, 3e-4);  // 200 Hz, m/s²
  const auto stream = [](core::TimeNs step, sensors::AccelUnit unit) {
    std::deque<sensors::ImuSample> imu(100);
    for (std::size_t i = 0; i < imu.size(); ++i) {
      imu[i].stamp = kT0 + core::TimeNs(i) * step;
      imu[i].unit = unit;
    }
    return imu;
  };
  EXPECT_EQ(check_imu_stream(stream(kImuStep, sensors::AccelUnit::kMetersPerSecond2), rig), 0);
  EXPECT_EQ(check_imu_stream(stream(kImuStep, sensors::AccelUnit::kUnknown), rig), 0);
  EXPECT_EQ(check_imu_stream(stream(2 * kImuStep, sensors::AccelUnit::kMetersPerSecond2), rig), 1);
  EXPECT_EQ(check_imu_stream(stream(kImuStep, sensors::AccelUnit::kG), rig), 1);
}

}  // namespace
}  // namespace rmgs::frontend
