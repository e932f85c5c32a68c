#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "core/angle_between.hpp"
#include "core/error.hpp"
#include "frontend/imu/imu_initializer.hpp"
#include "frontend/imu/imu_propagation.hpp"

namespace rmgs::frontend {
namespace {

using core::Vec3;
using sensors::AccelUnit;
using sensors::ImuSample;
using sensors::kStandardGravity;

constexpr core::TimeNs kT0 = 1'700'000'000LL * core::kNsPerSecond;
constexpr core::TimeNs kPeriod = 5'000'000;  // 200 Hz

// A static IMU with orientation R_true (yaw included), biases and white noise.
struct StaticImu {
  core::SO3 R_true = core::SO3::exp(Vec3(0.1, -0.2, 0.7));
  Vec3 bg = Vec3(0.004, -0.006, 0.002);
  Vec3 ba = Vec3::Zero();
  double sigma_a = 0.03;   // m/s²
  double sigma_g = 0.003;  // rad/s
  double divisor = 1.0;    // kStandardGravity for readings in g
  AccelUnit unit = AccelUnit::kUnknown;
  std::mt19937 rng{42};
  int index = 0;

  Vec3 true_force() const { return R_true.inverse() * Vec3(0, 0, kStandardGravity) + ba; }
  ImuSample next() {
    std::normal_distribution<double> n(0, 1);
    ImuSample s;
    s.stamp = kT0 + index++ * kPeriod;
    s.gyro = bg + sigma_g * Vec3(n(rng), n(rng), n(rng));
    s.accel = (true_force() + sigma_a * Vec3(n(rng), n(rng), n(rng))) / divisor;
    s.unit = unit;
    return s;
  }
};

// Gravity direction seen in I: the estimate must agree with the truth. atan2, not acos
// of the dot product (which resolves nothing below ~1e-8 rad and needed a clamp). The
// window's accelerometer noise (0.03 m/s² over 100 samples) gives 3e-4 rad per axis: the
// tests measure 3.1-4.6e-4 rad and bound it at 1.5e-3 (5 sigma), the forced window too.
constexpr double kMaxTiltRad = 1.5e-3;
double tilt_error(const core::SO3& R_est, const core::SO3& R_true) {
  const Vec3 up_est = R_est.inverse() * Vec3::UnitZ();
  const Vec3 up_true = R_true.inverse() * Vec3::UnitZ();
  return core::angle_between(up_est, up_true);
}

void expect_good_static_init(const ImuInitResult& r, const StaticImu& imu,
                             double max_tilt_rad = kMaxTiltRad) {
  EXPECT_FALSE(r.forced);
  EXPECT_NEAR(r.gravity_norm, kStandardGravity, 0.01);
  EXPECT_LT(tilt_error(r.belief.x.R_world_imu, imu.R_true), max_tilt_rad);
  // Yaw 0: the x axis of I has no component along y of W beyond what roll/pitch give.
  const Eigen::Matrix3d R = r.belief.x.R_world_imu.matrix();
  EXPECT_NEAR(std::atan2(R(1, 0), R(0, 0)), 0.0, 1e-12);
  EXPECT_LT((r.belief.x.gyro_bias - imu.bg).norm(), 1.5e-3);
  EXPECT_EQ(r.belief.x.p_world_imu, Vec3::Zero());
  EXPECT_EQ(r.belief.x.v_world, Vec3::Zero());
  EXPECT_NEAR(r.belief.x.gravity.z(), -r.gravity_norm, 1e-12);
  EXPECT_EQ(r.belief.x.gravity.head<2>(), Eigen::Vector2d::Zero());
}

TEST(ImuInitializer, DetectsReadingsInG) {
  StaticImu imu;
  imu.divisor = kStandardGravity;
  ImuInitConfig c;
  ImuInitializer init(c);
  for (int i = 0; i < c.window_samples - 1; ++i)
    ASSERT_FALSE(init.add(imu.next()));
  EXPECT_EQ(init.status().static_samples, c.window_samples - 1);
  EXPECT_NE(init.status().message.find("99/100"), std::string::npos) << init.status().message;
  EXPECT_THROW(init.result(), std::logic_error);
  ASSERT_TRUE(init.add(imu.next()));
  const ImuInitResult& r = init.result();
  EXPECT_EQ(r.unit, AccelUnit::kG);
  EXPECT_DOUBLE_EQ(r.accel_scale, kStandardGravity);
  EXPECT_EQ(r.samples_used, c.window_samples);
  EXPECT_EQ(r.belief.x.stamp, kT0 + (c.window_samples - 1) * kPeriod);
  EXPECT_DOUBLE_EQ(r.belief.P(kRot, kRot), c.init_cov_rot);
  EXPECT_DOUBLE_EQ(r.belief.P(kBa, kBa), c.init_cov_accel_bias);
  EXPECT_DOUBLE_EQ(r.belief.P(kExpo, kExpo), c.init_cov_inv_exposure);
  expect_good_static_init(r, imu);
}

TEST(ImuInitializer, DetectsReadingsInMetersPerSecond2) {
  StaticImu imu;
  ImuInitializer init;
  while (!init.add(imu.next()))
    ASSERT_LT(imu.index, 1000);
  EXPECT_EQ(imu.index, 100);
  EXPECT_EQ(init.result().unit, AccelUnit::kMetersPerSecond2);
  EXPECT_DOUBLE_EQ(init.result().accel_scale, 1.0);
  expect_good_static_init(init.result(), imu);
}

TEST(ImuInitializer, RespectsDeclaredAndConfiguredUnits) {
  // The sensor config says g for unlabelled samples.
  {
    StaticImu imu;
    imu.divisor = kStandardGravity;
    ImuInitializer init({}, AccelUnit::kG);
    while (!init.add(imu.next()))
      ASSERT_LT(imu.index, 1000);
    EXPECT_EQ(init.result().unit, AccelUnit::kG);
    expect_good_static_init(init.result(), imu);
  }
  // Samples declared in m/s² whose values are ~1: not rescaled, so never gravity.
  {
    StaticImu imu;
    imu.divisor = kStandardGravity;
    imu.unit = AccelUnit::kMetersPerSecond2;
    ImuInitializer init;
    for (int i = 0; i < 300; ++i)
      EXPECT_FALSE(init.add(imu.next()));
    EXPECT_GE(init.status().restarts, 2);
    EXPECT_NE(init.status().last_restart_reason.find("not gravity"), std::string::npos);
  }
  // A sample's own kG wins over a configured m/s².
  {
    StaticImu imu;
    imu.divisor = kStandardGravity;
    imu.unit = AccelUnit::kG;
    ImuInitializer init({}, AccelUnit::kMetersPerSecond2);
    while (!init.add(imu.next()))
      ASSERT_LT(imu.index, 1000);
    EXPECT_EQ(init.result().unit, AccelUnit::kG);
    expect_good_static_init(init.result(), imu);
  }
}

TEST(ImuInitializer, RotationRestartsTheWindow) {
  StaticImu imu;
  ImuInitializer init;
  for (int i = 0; i < 60; ++i)
    ASSERT_FALSE(init.add(imu.next()));
  EXPECT_EQ(init.status().static_samples, 60);
  for (int i = 0; i < 10; ++i) {
    ImuSample s = imu.next();
    s.gyro += Vec3(0, 0, 0.5);
    ASSERT_FALSE(init.add(s));
  }
  EXPECT_EQ(init.status().static_samples, 0);
  EXPECT_EQ(init.status().restarts, 1);
  EXPECT_NE(init.status().message.find("rotating"), std::string::npos) << init.status().message;
  // A full window after the motion is needed.
  for (int i = 0; i < 99; ++i)
    ASSERT_FALSE(init.add(imu.next()));
  ASSERT_TRUE(init.add(imu.next()));
  EXPECT_EQ(init.result().belief.x.stamp, kT0 + 169 * kPeriod);
  expect_good_static_init(init.result(), imu);
}

TEST(ImuInitializer, AccelerationRestartsTheWindow) {
  StaticImu imu;
  imu.divisor = kStandardGravity;
  ImuInitializer init;
  // A 1 m/s² push along x for 10 samples, no rotation.
  for (int i = 0; i < 100; ++i) {
    ImuSample s = imu.next();
    if (i >= 30 && i < 40) s.accel.x() += 1.0 / kStandardGravity;
    ASSERT_FALSE(init.add(s));
  }
  EXPECT_EQ(init.status().restarts, 1);
  EXPECT_NE(init.status().last_restart_reason.find("accelerating"), std::string::npos);
  for (int i = 0; i < 99; ++i)
    ASSERT_FALSE(init.add(imu.next()));
  ASSERT_TRUE(init.add(imu.next()));
  expect_good_static_init(init.result(), imu);
}

// A machine idling: 0.3 m/s² RMS per axis at 25-35 Hz (issue 19's typical vibration) on a
// static IMU. The raw samples' deviation (0.52 m/s² as a norm) is above max_accel_std, the
// 50 ms block means' is not: the first window is static, and gravity is still found.
TEST(ImuInitializer, VibrationAtRestIsNotMotion) {
  const double freqs[3][3] = {{25.3, 29.1, 34.2}, {26.7, 31.9, 33.1}, {27.4, 28.8, 32.6}};
  const double amplitude = 0.3 * std::sqrt(2.0 / 3.0);  // three sines of 0.3 m/s² RMS in all
  // Feeds vibrating static samples until `init` is done; returns the samples fed.
  const auto run = [&](ImuInitializer& init, StaticImu& imu) {
    for (bool done = false; !done;) {
      ImuSample s = imu.next();
      const double t = core::to_seconds(s.stamp - kT0);
      for (int axis = 0; axis < 3; ++axis)
        for (int k = 0; k < 3; ++k)
          s.accel[axis] += amplitude * std::sin(2 * M_PI * freqs[axis][k] * t + axis + k);
      done = init.add(s);
      if (imu.index >= 1000) break;
    }
    return imu.index;
  };
  StaticImu imu;
  ImuInitializer init;
  EXPECT_EQ(run(init, imu), 100);  // the first window
  ASSERT_TRUE(init.status().initialized);
  EXPECT_GT(init.result().accel_std, 0.3);  // the raw deviation would have refused it
  // The 0.5 s mean keeps part of the sines (up to A / (π f T) ≈ 0.006 m/s² each): 1.7e-3 rad
  // measured.
  expect_good_static_init(init.result(), imu, 3e-3);
  // Without the block means (static_block_s 0) the same data is never static.
  ImuInitConfig raw;
  raw.static_block_s = 0;
  raw.timeout_s = 1.0;
  ImuInitializer strict(raw);
  StaticImu again;
  run(strict, again);
  ASSERT_TRUE(strict.status().initialized);
  EXPECT_TRUE(strict.result().forced);
}

TEST(ImuInitializer, TimeoutInitializesFromTheQuietestWindow) {
  StaticImu imu;
  ImuInitConfig c;
  c.timeout_s = 2.0;
  ImuInitializer init(c);
  // A rotation spike every 50 samples: never 100 static samples in a row.
  bool done = false;
  while (!done) {
    ImuSample s = imu.next();
    if (imu.index % 50 == 0) s.gyro += Vec3(0.4, 0, 0);
    done = init.add(s);
    ASSERT_LT(imu.index, 1000);
  }
  EXPECT_EQ(imu.index, 401);  // 2 s after the first sample
  const ImuInitResult& r = init.result();
  EXPECT_TRUE(r.forced);
  EXPECT_EQ(r.samples_used, c.window_samples);
  EXPECT_LT(tilt_error(r.belief.x.R_world_imu, imu.R_true), kMaxTiltRad);
  EXPECT_NE(init.status().message.find("forced"), std::string::npos);
}

TEST(ImuInitializer, StaysStillWhenPropagatedThroughStaticData) {
  StaticImu imu;
  imu.sigma_a = imu.sigma_g = 0;
  imu.ba = Vec3(0.05, -0.03, 0.08);
  imu.divisor = kStandardGravity;
  ImuInitializer init;
  while (!init.add(imu.next()))
    ASSERT_LT(imu.index, 1000);
  Belief b = init.result().belief;
  std::vector<ImuSample> more{imu.next()};
  for (int i = 0; i < 200; ++i)
    more.push_back(imu.next());
  ImuPropagator(PropagationConfig{}, init.result().accel_scale)
      .propagate(b, more, more.back().stamp);
  EXPECT_LT(b.x.p_world_imu.norm(), 1e-9);
  EXPECT_LT(b.x.v_world.norm(), 1e-9);
  EXPECT_LT(b.x.R_world_imu.boxminus(init.result().belief.x.R_world_imu).norm(), 1e-12);
}

TEST(ImuInitializer, SkipsInvalidSamples) {
  StaticImu imu;
  ImuInitializer init;
  for (int i = 0; i < 50; ++i)
    ASSERT_FALSE(init.add(imu.next()));
  ImuSample bad = imu.next();
  bad.accel.y() = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(init.add(bad));
  ImuSample old = bad;
  old.accel.setZero();
  old.stamp -= 3 * kPeriod;  // out of order
  EXPECT_FALSE(init.add(old));
  EXPECT_EQ(init.status().invalid_samples, 2);
  EXPECT_EQ(init.status().static_samples, 50);
  EXPECT_EQ(init.status().restarts, 0);
  for (int i = 0; i < 49; ++i)
    ASSERT_FALSE(init.add(imu.next()));
  EXPECT_TRUE(init.add(imu.next()));
  expect_good_static_init(init.result(), imu);
}

TEST(ImuInitializer, ConfigParsesAndValidates) {
  const auto node =
      core::ConfigNode::from_string("window_samples: 20\nmax_gyro_norm: 0.05\n", "<t>");
  const ImuInitConfig c = parse_imu_init_config(node);
  EXPECT_EQ(c.window_samples, 20);
  EXPECT_DOUBLE_EQ(c.max_gyro_norm, 0.05);
  EXPECT_DOUBLE_EQ(c.max_accel_std, ImuInitConfig{}.max_accel_std);
  EXPECT_THROW(parse_imu_init_config(core::ConfigNode::from_string("window: 20\n", "<t>")),
               core::ConfigError);
  EXPECT_THROW(parse_imu_init_config(core::ConfigNode::from_string("window_samples: 1\n", "<t>")),
               core::ConfigError);
}

}  // namespace
}  // namespace rmgs::frontend
