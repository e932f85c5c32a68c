#include <gtest/gtest.h>

#include <random>

#include "frontend/imu/imu_propagation.hpp"
#include "frontend/imu/undistortion.hpp"
#include "frontend/lidar_cut.hpp"
#include "imu_test_motion.hpp"

namespace rmgs::frontend {
namespace {

using core::Vec3;
using test::ConstantTwistMotion;

constexpr core::TimeNs kT0 = 1'700'000'000LL * core::kNsPerSecond;
constexpr core::TimeNs kPeriod = 5'000'000;        // 200 Hz IMU
constexpr core::TimeNs kScanLength = 100'000'000;  // 10 Hz LiDAR

struct Scenario {
  ConstantTwistMotion motion;
  UndistortionConfig config;
  sensors::LidarScan scan;
  std::vector<Vec3> world_points;  // the static scene point behind each scan point
  core::TimeNs update_time = 0;
};

// A static scene of random points seen by a moving LiDAR: each point is expressed in L at
// its own time (the scan clock lags the IMU clock by lidar_time_offset_ns).
Scenario make_scenario(const ConstantTwistMotion& motion, int n_points) {
  Scenario s;
  s.motion = motion;
  s.config.T_imu_lidar = core::SE3(core::SO3::exp(Vec3(0.02, -0.03, 0.05)), Vec3(0.05, -0.02, 0.1));
  s.config.lidar_time_offset_ns = 3'000'000;
  s.config.blind_range_m = 0.5;
  s.scan.stamp = kT0 + 1'500'000;  // not on an IMU sample
  s.scan.frame_id = "livox";
  s.update_time = s.scan.stamp + s.config.lidar_time_offset_ns + kScanLength;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> coord(-20, 20);
  std::uniform_int_distribution<std::uint32_t> offset(0, kScanLength);
  for (int i = 0; i < n_points; ++i) {
    sensors::LidarPoint p;
    p.offset_ns = offset(rng);
    p.intensity = static_cast<float>(i % 256);
    const core::TimeNs t = s.scan.stamp + p.offset_ns + s.config.lidar_time_offset_ns;
    Vec3 p_w = motion.p(t) + Vec3(coord(rng), coord(rng), 0.2 * coord(rng));
    const Vec3 p_l = (motion.T(t) * s.config.T_imu_lidar).inverse() * p_w;
    p.x = static_cast<float>(p_l.x());
    p.y = static_cast<float>(p_l.y());
    p.z = static_cast<float>(p_l.z());
    // The scene point the float coordinates really describe.
    s.world_points.push_back(motion.T(t) * s.config.T_imu_lidar * Vec3(p.x, p.y, p.z));
    s.scan.points.push_back(p);
  }
  return s;
}

// Propagates exact IMU from the true state at the scan start to the update time and
// undistorts; returns the largest error against the scene seen from the update-time pose.
double max_undistortion_error(const Scenario& s, UndistortedScan* out = nullptr) {
  const core::TimeNs start = s.scan.stamp + s.config.lidar_time_offset_ns;
  Belief b;
  b.x = s.motion.state(start);
  const auto imu = s.motion.imu(kT0 - 2 * kPeriod, s.update_time + 2 * kPeriod, kPeriod);
  const PropagationResult r = ImuPropagator().propagate(b, imu, s.update_time);
  const UndistortedScan u = undistort_scan(s.scan, r.poses, s.update_time, s.config);
  EXPECT_EQ(u.points.size(), s.scan.points.size());
  EXPECT_EQ(u.extrapolated, 0u);
  const core::SE3 T_end_world = s.motion.T(s.update_time).inverse();
  double worst = 0;
  for (std::size_t i = 0; i < u.points.size(); ++i) {
    worst = std::max(worst, (u.points[i].p_imu - T_end_world * s.world_points[i]).norm());
  }
  if (out) *out = u;
  return worst;
}

// The error of skipping the compensation (every point as if taken at the update time).
double max_distorted_error(const Scenario& s) {
  const core::SE3 T_end_world = s.motion.T(s.update_time).inverse();
  double worst = 0;
  for (std::size_t i = 0; i < s.scan.points.size(); ++i) {
    const auto& p = s.scan.points[i];
    const Vec3 naive = s.config.T_imu_lidar * Vec3(p.x, p.y, p.z);
    worst = std::max(worst, (naive - T_end_world * s.world_points[i]).norm());
  }
  return worst;
}

TEST(Undistortion, MovingSensorMatchesTheStaticScene) {
  ConstantTwistMotion m;
  m.t0 = kT0;
  m.R0 = core::SO3::exp(Vec3(0.1, 0.05, 0.4));
  m.omega = Vec3(0.1, -0.2, 1.2);
  m.v_body = Vec3(5.0, 0.5, 0.2);
  const Scenario s = make_scenario(m, 3000);
  UndistortedScan u;
  EXPECT_LT(max_undistortion_error(s, &u), 1e-4);
  EXPECT_GT(max_distorted_error(s), 0.5);  // the motion matters
  // Intensity and the point's own (IMU-clock) time are kept.
  for (std::size_t i = 0; i < u.points.size(); ++i) {
    EXPECT_EQ(u.points[i].intensity, s.scan.points[i].intensity);
    EXPECT_EQ(u.points[i].stamp,
              s.scan.stamp + s.scan.points[i].offset_ns + s.config.lidar_time_offset_ns);
  }
  EXPECT_EQ(u.stamp, s.update_time);
}

TEST(Undistortion, RotationOnly) {
  ConstantTwistMotion m;
  m.t0 = kT0;
  m.R0 = core::SO3::exp(Vec3(-0.2, 0.1, 2.0));
  m.omega = Vec3(0.5, 0.3, 2.5);  // fast spin in place
  const Scenario s = make_scenario(m, 2000);
  EXPECT_LT(max_undistortion_error(s), 1e-4);
  EXPECT_GT(max_distorted_error(s), 1.0);
}

// The front-end's flow: LiDAR cut at camera times, propagation from the previous update to
// each camera time, undistortion of the points in between to that time.
TEST(Undistortion, ChunksCutAtCameraTimes) {
  ConstantTwistMotion m;
  m.t0 = kT0;
  m.omega = Vec3(0.05, -0.1, 0.8);
  m.v_body = Vec3(4, 0, 0.1);
  UndistortionConfig c;
  c.T_imu_lidar = core::SE3(core::SO3::exp(Vec3(0, 0.1, 0)), Vec3(0.1, 0, 0.05));
  c.lidar_time_offset_ns = -2'000'000;
  LidarCutBuffer buffer(c.lidar_time_offset_ns);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> coord(-15, 15);
  std::uniform_int_distribution<std::uint32_t> offset(0, kScanLength - 1);
  std::vector<std::pair<core::TimeNs, Vec3>> truth;  // IMU-clock time, world point
  for (int scan_index = 0; scan_index < 4; ++scan_index) {
    sensors::LidarScan scan;
    scan.stamp = kT0 + scan_index * kScanLength;
    for (int i = 0; i < 500; ++i) {
      sensors::LidarPoint p;
      p.offset_ns = offset(rng);
      const core::TimeNs t = scan.stamp + p.offset_ns + c.lidar_time_offset_ns;
      const Vec3 p_w = m.p(t) + Vec3(coord(rng), coord(rng), 3.0);
      const Vec3 p_l = (m.T(t) * c.T_imu_lidar).inverse() * p_w;
      p.x = static_cast<float>(p_l.x());
      p.y = static_cast<float>(p_l.y());
      p.z = static_cast<float>(p_l.z());
      scan.points.push_back(p);
    }
    buffer.push(scan);
  }
  const auto imu = m.imu(kT0 - 20 * kPeriod, kT0 + 5 * kScanLength, kPeriod);
  Belief b;
  core::TimeNs previous = kT0 - 2'000'000;  // the first point's earliest time
  b.x = m.state(previous);
  std::size_t total = 0;
  for (core::TimeNs cut = kT0 + 37'000'000; cut < kT0 + 3 * kScanLength; cut += 100'000'000) {
    const sensors::LidarScan chunk = buffer.cut(cut);
    const PropagationResult r = ImuPropagator().propagate(b, imu, cut);
    const UndistortedScan u = undistort_scan(chunk, r.poses, cut, c);
    EXPECT_EQ(u.extrapolated, 0u);
    ASSERT_EQ(u.points.size(), chunk.points.size());
    const core::SE3 T_end_world = m.T(cut).inverse();
    for (std::size_t i = 0; i < u.points.size(); ++i) {
      const auto& p = chunk.points[i];
      const core::TimeNs t = u.points[i].stamp;
      EXPECT_GE(t, previous);
      EXPECT_LE(t, cut);
      const Vec3 p_w = m.T(t) * (c.T_imu_lidar * Vec3(p.x, p.y, p.z));
      EXPECT_LT((u.points[i].p_imu - T_end_world * p_w).norm(), 1e-4);
    }
    total += u.points.size();
    previous = cut;
  }
  EXPECT_GT(total, 1000u);
}

TEST(Undistortion, DropsNoReturnAndBlindPoints) {
  ConstantTwistMotion m;
  m.t0 = kT0;
  m.v_body = Vec3(1, 0, 0);
  Scenario s = make_scenario(m, 10);
  sensors::LidarPoint zero;  // the simulator's no-return
  zero.offset_ns = 1000;
  sensors::LidarPoint close;
  close.x = 0.3f;
  close.y = 0.2f;
  close.offset_ns = 2000;
  sensors::LidarPoint nan;
  nan.x = std::numeric_limits<float>::quiet_NaN();
  s.scan.points.insert(s.scan.points.begin() + 3, zero);
  s.scan.points.push_back(close);
  s.scan.points.push_back(nan);
  const core::TimeNs start = s.scan.stamp + s.config.lidar_time_offset_ns;
  Belief b;
  b.x = m.state(start);
  const auto r = ImuPropagator().propagate(b, m.imu(kT0, s.update_time, kPeriod), s.update_time);
  const UndistortedScan u = undistort_scan(s.scan, r.poses, s.update_time, s.config);
  EXPECT_EQ(u.points.size(), 10u);
  EXPECT_EQ(u.dropped_zero, 2u);
  EXPECT_EQ(u.dropped_blind, 1u);
}

TEST(Undistortion, PoseLookupAndExtrapolation) {
  ConstantTwistMotion m;
  m.t0 = kT0;
  m.omega = Vec3(0, 0, 0.5);
  m.v_body = Vec3(2, 0, 0);
  Belief b;
  b.x = m.state(kT0);
  const core::TimeNs end = kT0 + 50'000'000;
  const auto r = ImuPropagator().propagate(b, m.imu(kT0, end + kPeriod, kPeriod), end);
  for (const ImuPose& p : r.poses) {
    const core::SE3 T = imu_pose_at(r.poses, p.stamp);
    EXPECT_LT((T.translation() - p.p_world_imu).norm(), 1e-15);
    EXPECT_LT(T.rotation().boxminus(p.R_world_imu).norm(), 1e-15);
  }
  // 10 ms before the first and after the last pose: extrapolated, still close to the truth.
  for (const core::TimeNs t : {kT0 - 10'000'000, end + 10'000'000}) {
    const core::SE3 T = imu_pose_at(r.poses, t);
    EXPECT_LT((T.translation() - m.p(t)).norm(), 1e-4);
  }
  sensors::LidarScan scan;
  scan.stamp = end + 1'000'000;  // after the update time
  sensors::LidarPoint p;
  p.x = 5;
  scan.points.push_back(p);
  UndistortionConfig c;
  EXPECT_EQ(undistort_scan(scan, r.poses, end, c).extrapolated, 1u);
  EXPECT_THROW(imu_pose_at({}, kT0), std::invalid_argument);
}

}  // namespace
}  // namespace rmgs::frontend
