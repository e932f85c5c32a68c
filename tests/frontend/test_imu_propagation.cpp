#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <limits>
#include <random>

#include "core/error.hpp"
#include "frontend/imu/imu_propagation.hpp"
#include "imu_test_motion.hpp"

namespace rmgs::frontend {
namespace {

using core::kNsPerSecond;
using core::Vec3;
using test::ConstantTwistMotion;

constexpr core::TimeNs kT0 = 1'700'000'000 * kNsPerSecond;
constexpr core::TimeNs kPeriod = 5'000'000;  // 200 Hz

struct Errors {
  double rot, pos, vel;
};

Errors errors(const NavState& est, const NavState& truth) {
  return {est.R_world_imu.boxminus(truth.R_world_imu).norm(),
          (est.p_world_imu - truth.p_world_imu).norm(), (est.v_world - truth.v_world).norm()};
}

TEST(ImuPropagation, CircleAtConstantSpeedMatchesClosedForm) {
  ConstantTwistMotion m;
  m.t0 = kT0;
  m.omega = Vec3(0, 0, 1.0);   // 1 rad/s yaw
  m.v_body = Vec3(3.0, 0, 0);  // 3 m/s forward: a circle of radius 3 m
  const core::TimeNs end = kT0 + 2 * kNsPerSecond;
  Belief b;
  b.x = m.state(kT0);
  b.P = StateCov::Identity() * 1e-6;
  ImuPropagator prop;
  const auto r = prop.propagate(b, m.imu(kT0, end, kPeriod), end);
  EXPECT_EQ(b.x.stamp, end);
  EXPECT_EQ(r.samples_used, 400);
  const Errors e = errors(b.x, m.state(end));
  // Midpoint integration error at 200 Hz (measured ~1e-5 m): second order in dt.
  EXPECT_LT(e.rot, 1e-9);
  EXPECT_LT(e.pos, 5e-5);
  EXPECT_LT(e.vel, 5e-5);
  // The motion really went round: 2 rad of a 3 m circle.
  EXPECT_NEAR(b.x.p_world_imu.norm(), 2 * 3.0 * std::sin(1.0), 1e-3);
}

TEST(ImuPropagation, TiltedHelixWithBiasesInGMatchesClosedForm) {
  ConstantTwistMotion m;
  m.t0 = kT0;
  m.R0 = core::SO3::exp(Vec3(0.3, -0.2, 1.0));
  m.p0 = Vec3(1, 2, 3);
  m.omega = Vec3(0.2, -0.3, 0.8);
  m.v_body = Vec3(2.0, 0.5, 0.3);
  const Vec3 bg(0.01, -0.02, 0.005), ba(0.1, -0.05, 0.2);
  const core::TimeNs end = kT0 + 2 * kNsPerSecond;
  // Readings in g, declared kUnknown: the detected scale converts them.
  const auto imu = m.imu(kT0 - kPeriod / 2, end + kPeriod, kPeriod, bg, ba,
                         sensors::AccelUnit::kUnknown, sensors::kStandardGravity);
  Belief b;
  b.x = m.state(kT0, bg, ba);
  ImuPropagator prop({}, sensors::kStandardGravity);
  prop.propagate(b, imu, end);
  const Errors e = errors(b.x, m.state(end, bg, ba));
  EXPECT_LT(e.rot, 1e-9);
  EXPECT_LT(e.pos, 2e-4);
  EXPECT_LT(e.vel, 2e-4);
  // The same data with a wrong scale is far off: the scale is really applied.
  Belief wrong;
  wrong.x = m.state(kT0, bg, ba);
  ImuPropagator(PropagationConfig{}, 1.0).propagate(wrong, imu, end);
  EXPECT_GT(errors(wrong.x, m.state(end, bg, ba)).pos, 1.0);
}

TEST(ImuPropagation, CovarianceGrowsAndStaysSymmetricPsd) {
  ConstantTwistMotion m;
  m.t0 = kT0;
  m.omega = Vec3(0.1, 0.2, 0.7);
  m.v_body = Vec3(1.5, 0, 0);
  Belief b;
  b.x = m.state(kT0);
  b.P = StateCov::Identity() * 1e-6;
  ImuPropagator prop;
  const auto imu = m.imu(kT0, kT0 + kNsPerSecond, kPeriod);
  double last_pos_var = b.P.block<3, 3>(kPos, kPos).trace();
  for (int k = 1; k <= 10; ++k) {
    const StateCov before = b.P;
    prop.propagate(b, imu, kT0 + k * kNsPerSecond / 10);
    EXPECT_EQ((b.P - b.P.transpose()).cwiseAbs().maxCoeff(), 0.0);
    const double min_eig = Eigen::SelfAdjointEigenSolver<StateCov>(b.P).eigenvalues().minCoeff();
    EXPECT_GT(min_eig, 0.0);
    // Gravity and the camera calibration have no process noise (the calibration is left as
    // it is: exactly); every other component gains uncertainty.
    for (int i = 0; i < kStateDim; ++i) {
      if (i >= kCamRot)
        EXPECT_EQ(b.P(i, i), before(i, i)) << "component " << i;
      else if (i >= kGrav && i < kGrav + 3)
        EXPECT_GE(b.P(i, i), before(i, i));
      else
        EXPECT_GT(b.P(i, i), before(i, i)) << "component " << i;
    }
    const double pos_var = b.P.block<3, 3>(kPos, kPos).trace();
    EXPECT_GT(pos_var, last_pos_var);
    last_pos_var = pos_var;
  }
}

// Central differences of propagate_step through ⊞/⊟ against propagation_transition.
void check_transition(const NavState& x, const ImuInput& u, double dt) {
  const StateCov F = propagation_transition(x, u, dt);
  const NavState y = propagate_step(x, u, dt);
  const double eps = 1e-6;
  for (int j = 0; j < kStateDim; ++j) {
    StateVec d = StateVec::Zero();
    d(j) = eps;
    const StateVec plus = propagate_step(x.boxplus(d), u, dt).boxminus(y);
    const StateVec minus = propagate_step(x.boxplus(-d), u, dt).boxminus(y);
    const StateVec numeric = (plus - minus) / (2 * eps);
    for (int i = 0; i < kStateDim; ++i)
      EXPECT_NEAR(F(i, j), numeric(i), 1e-7) << "F(" << i << ", " << j << "), dt " << dt;
  }
}

TEST(ImuPropagation, TransitionMatchesNumericalDifferentiation) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  const auto rv = [&](double s) -> Vec3 { return Vec3(n(rng), n(rng), n(rng)) * s; };
  for (int trial = 0; trial < 3; ++trial) {
    NavState x;
    x.R_world_imu = core::SO3::exp(rv(1.0));
    x.p_world_imu = rv(5);
    x.v_world = rv(2);
    x.gyro_bias = rv(0.02);
    x.accel_bias = rv(0.1);
    x.gravity = Vec3(0, 0, -9.8) + rv(0.05);
    x.inv_exposure = 0.8;
    ImuInput u;
    u.gyro = rv(1.5);
    u.accel = rv(3.0) + Vec3(0, 0, 9.8);
    check_transition(x, u, 0.005);
    check_transition(x, u, 0.1);  // a long step: the exact Jacobians matter
  }
}

TEST(ImuPropagation, NoiseFollowsFastLivo2Convention) {
  PropagationConfig c;
  NavState x;
  x.R_world_imu = core::SO3::exp(Vec3(0.4, -0.1, 2.0));
  ImuInput u;
  u.gyro = Vec3(0.1, 0.2, 0.3);
  u.accel = Vec3(0.5, 0.1, 9.8);
  const double dt = 0.005;
  const StateCov Q = propagation_noise(c, x, u, dt);
  const Eigen::Matrix3d I3 = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d Q_vel = Q.block<3, 3>(kVel, kVel), Q_rot = Q.block<3, 3>(kRot, kRot);
  const Eigen::Matrix3d Q_bg = Q.block<3, 3>(kBg, kBg), Q_ba = Q.block<3, 3>(kBa, kBa);
  const Eigen::Matrix3d Q_g = Q.block<3, 3>(kGrav, kGrav);
  // Isotropic accel noise rotated into W: acc_cov dt² on the velocity block.
  EXPECT_TRUE(Q_vel.isApprox(I3 * c.acc_cov * dt * dt, 1e-3));
  EXPECT_NEAR(Q_rot.trace(), 3 * c.gyr_cov * dt * dt, 1e-3 * c.gyr_cov * dt * dt);
  EXPECT_TRUE(Q_bg.isApprox(I3 * c.b_gyr_cov * dt * dt));
  EXPECT_TRUE(Q_ba.isApprox(I3 * c.b_acc_cov * dt * dt));
  EXPECT_DOUBLE_EQ(Q(kExpo, kExpo), c.inv_expo_cov * dt * dt);
  EXPECT_EQ(Q_g.norm(), 0.0);
  EXPECT_GE(Eigen::SelfAdjointEigenSolver<StateCov>(Q).eigenvalues().minCoeff(), -1e-18);
}

TEST(ImuPropagation, RecordsPosesAtSamplesAndTarget) {
  ConstantTwistMotion m;
  m.t0 = kT0;
  m.omega = Vec3(0, 0.3, 1.0);
  m.v_body = Vec3(2, 0, 0);
  const core::TimeNs start = kT0 + 1'234'567;  // between samples
  const core::TimeNs target = kT0 + 52'345'678;
  const auto imu = m.imu(kT0, kT0 + 100'000'000, kPeriod);
  Belief b;
  b.x = m.state(start);
  const auto r = ImuPropagator().propagate(b, imu, target);
  // start, the 10 samples at 5..50 ms, target.
  ASSERT_EQ(r.poses.size(), 12u);
  EXPECT_EQ(r.samples_used, 10);
  EXPECT_EQ(r.poses.front().stamp, start);
  EXPECT_EQ(r.poses.back().stamp, target);
  for (std::size_t i = 1; i + 1 < r.poses.size(); ++i) {
    const ImuPose& p = r.poses[i];
    EXPECT_EQ(p.stamp, kT0 + static_cast<core::TimeNs>(i) * kPeriod);
    const NavState t = m.state(p.stamp);
    EXPECT_LT(p.R_world_imu.boxminus(t.R_world_imu).norm(), 1e-9);
    EXPECT_LT((p.p_world_imu - t.p_world_imu).norm(), 1e-5);
    EXPECT_LT((p.angvel_imu - m.omega).norm(), 1e-12);
    EXPECT_LT((p.acc_world - t.R_world_imu * m.omega.cross(m.v_body)).norm(), 0.02);
    // The held motion of the previous pose reaches this one.
    const ImuPose& q = r.poses[i - 1];
    const double tau = core::to_seconds(p.stamp - q.stamp);
    EXPECT_LT(
        (q.p_world_imu + q.v_world * tau + 0.5 * tau * tau * q.acc_world - p.p_world_imu).norm(),
        1e-12);
    EXPECT_LT((q.v_world + q.acc_world * tau - p.v_world).norm(), 1e-12);
  }
  const Errors e = errors(b.x, m.state(target));
  EXPECT_LT(e.pos, 1e-5);
  EXPECT_LT(e.rot, 1e-9);
}

TEST(ImuPropagation, SplittingAtASampleGivesTheSameResult) {
  ConstantTwistMotion m;
  m.t0 = kT0;
  m.omega = Vec3(0.5, 0.3, 1.0);
  m.v_body = Vec3(2, 1, 0);
  const auto imu = m.imu(kT0, kT0 + kNsPerSecond, kPeriod);
  const core::TimeNs mid = kT0 + 40 * kPeriod, end = kT0 + 77 * kPeriod + 1'000'000;
  Belief once, twice;
  once.x = twice.x = m.state(kT0);
  ImuPropagator prop;
  prop.propagate(once, imu, end);
  prop.propagate(twice, imu, mid);
  prop.propagate(twice, imu, end);
  EXPECT_LT(once.x.boxminus(twice.x).norm(), 1e-12);
  EXPECT_LT((once.P - twice.P).cwiseAbs().maxCoeff(), 1e-12 * once.P.norm());
}

TEST(ImuPropagation, SkipsNonFiniteAndRepeatedSamples) {
  ConstantTwistMotion m;
  m.t0 = kT0;
  m.omega = Vec3(0.2, 0.1, 0.9);
  m.v_body = Vec3(1, 0, 0);
  const auto clean = m.imu(kT0, kT0 + kNsPerSecond / 10, kPeriod);
  auto dirty = clean;
  sensors::ImuSample bad = dirty[5];
  bad.stamp += 1;
  bad.accel.x() = std::numeric_limits<double>::quiet_NaN();
  dirty.insert(dirty.begin() + 6, bad);
  dirty.insert(dirty.begin() + 9, dirty[8]);  // a repeated stamp
  Belief a, b;
  a.x = b.x = m.state(kT0);
  ImuPropagator prop;
  prop.propagate(a, clean, kT0 + kNsPerSecond / 10);
  const auto r = prop.propagate(b, dirty, kT0 + kNsPerSecond / 10);
  EXPECT_EQ(r.skipped_samples, 2);
  EXPECT_TRUE(b.x.p_world_imu.allFinite());
  EXPECT_LT(a.x.boxminus(b.x).norm(), 1e-15);
}

// A 150 ms hole in a 200 Hz stream is one gap beyond max_gap_s (0.1 s), counted once even
// when an update time splits it into steps shorter than that; with max_gap_s 0.2 s, none.
TEST(ImuPropagation, CountsEachGapBeyondMaxGapOnce) {
  ConstantTwistMotion m;
  m.t0 = kT0;
  m.v_body = Vec3(1, 0, 0);
  auto imu = m.imu(kT0, kT0 + kNsPerSecond / 2, kPeriod);
  const core::TimeNs hole_from = kT0 + kNsPerSecond / 5, hole_to = hole_from + 150'000'000;
  imu.erase(std::remove_if(imu.begin(), imu.end(),
                           [&](const sensors::ImuSample& s) {
                             return s.stamp > hole_from && s.stamp < hole_to;
                           }),
            imu.end());
  const auto gaps = [&](double max_gap_s) {
    PropagationConfig c;
    c.max_gap_s = max_gap_s;
    const ImuPropagator prop(c);
    Belief b;
    b.x = m.state(kT0);
    int n = 0;
    for (core::TimeNs t : {hole_from + 50'000'000, hole_from + 100'000'000, kT0 + kNsPerSecond / 2})
      n += prop.propagate(b, imu, t).long_gaps;  // two updates inside the hole
    return n;
  };
  EXPECT_EQ(gaps(0.1), 1);
  EXPECT_EQ(gaps(0.2), 0);
}

TEST(ImuPropagation, WithoutSamplesKeepsVelocity) {
  NavState x;
  x.R_world_imu = core::SO3::exp(Vec3(0.1, 0.2, 0.3));
  x.v_world = Vec3(1, 2, 0);
  x.accel_bias = Vec3(0.1, 0, 0);
  x.gyro_bias = Vec3(0, 0.01, 0);
  Belief b;
  b.x = x;
  const auto r = ImuPropagator().propagate(b, {}, x.stamp + kNsPerSecond / 2);
  EXPECT_EQ(r.samples_used, 0);
  EXPECT_LT((b.x.p_world_imu - Vec3(0.5, 1.0, 0)).norm(), 1e-12);
  EXPECT_LT(b.x.R_world_imu.boxminus(x.R_world_imu).norm(), 1e-12);
}

TEST(ImuPropagation, RejectsTargetBeforeState) {
  Belief b;
  b.x.stamp = kT0;
  EXPECT_THROW(ImuPropagator().propagate(b, {}, kT0 - 1), std::invalid_argument);
}

TEST(ImuPropagation, SettingsParseAndValidate) {
  const auto node = core::ConfigNode::from_string("acc_cov: 0.1\ninv_expo_cov: 0.01\n", "<t>");
  const PropagationSettings c = parse_propagation_settings(node);
  ASSERT_TRUE(c.acc_cov.has_value());
  EXPECT_DOUBLE_EQ(*c.acc_cov, 0.1);
  EXPECT_DOUBLE_EQ(c.inv_expo_cov, 0.01);
  EXPECT_FALSE(c.gyr_cov.has_value());  // absent: the rig's value applies
  EXPECT_DOUBLE_EQ(c.max_gap_s, PropagationConfig{}.max_gap_s);
  EXPECT_THROW(parse_propagation_settings(core::ConfigNode::from_string("acc_covv: 1\n", "<t>")),
               core::ConfigError);
  EXPECT_THROW(parse_propagation_settings(core::ConfigNode::from_string("gyr_cov: -1\n", "<t>")),
               core::ConfigError);
}

sensors::ImuNoise test_noise() {
  sensors::ImuNoise noise;
  noise.accel_noise_density = 0.02;
  noise.gyro_noise_density = 0.001;
  noise.accel_bias_random_walk = 1e-3;
  noise.gyro_bias_random_walk = 1e-4;
  noise.rate_hz = 200;
  return noise;
}

TEST(ImuPropagation, VariancesFromDensities) {
  const PropagationConfig k = propagation_config_from_noise(test_noise());
  EXPECT_DOUBLE_EQ(k.acc_cov, 0.02 * 0.02 * 200);
  EXPECT_DOUBLE_EQ(k.gyr_cov, 1e-6 * 200);
  EXPECT_DOUBLE_EQ(k.b_acc_cov, 1e-6 * 200);
  EXPECT_DOUBLE_EQ(k.b_gyr_cov, 1e-8 * 200);
  // The default rig noise is FAST-LIVO2 Avia's filter values written as densities at 200 Hz.
  const PropagationConfig avia = propagation_config_from_noise(sensors::ImuNoise{});
  const PropagationConfig fast_livo2;
  EXPECT_NEAR(avia.acc_cov, fast_livo2.acc_cov, 1e-6);
  EXPECT_NEAR(avia.gyr_cov, fast_livo2.gyr_cov, 1e-6);
  EXPECT_NEAR(avia.b_acc_cov, fast_livo2.b_acc_cov, 1e-9);
  EXPECT_NEAR(avia.b_gyr_cov, fast_livo2.b_gyr_cov, 1e-9);
}

// Per step at the nominal rate the variance grows by σ² dt, as the continuous model's white
// noise integrates (velocity for the accelerometer, a bias for its random walk).
TEST(ImuPropagation, NoiseFromDensitiesGrowsAsTheContinuousModel) {
  const sensors::ImuNoise n = test_noise();
  const PropagationConfig c = propagation_config_from_noise(n);
  const double dt = 1.0 / n.rate_hz;
  NavState x;
  const StateCov Q = propagation_noise(c, x, ImuInput{}, dt);
  const double acc_var = n.accel_noise_density * n.accel_noise_density * dt;
  EXPECT_NEAR(Q(kVel, kVel), acc_var, 1e-12 * acc_var);
  const double walk_var = n.accel_bias_random_walk * n.accel_bias_random_walk * dt;
  EXPECT_NEAR(Q(kBa, kBa), walk_var, 1e-12 * walk_var);
}

TEST(ImuPropagation, TheRigsNoiseUnlessOverridden) {
  PropagationSettings s;
  s.inv_expo_cov = 0.05;
  s.max_gap_s = 0.2;
  const PropagationConfig rig = resolve_propagation(s, test_noise());
  const PropagationConfig want = propagation_config_from_noise(test_noise());
  EXPECT_DOUBLE_EQ(rig.acc_cov, want.acc_cov);
  EXPECT_DOUBLE_EQ(rig.gyr_cov, want.gyr_cov);
  EXPECT_DOUBLE_EQ(rig.b_acc_cov, want.b_acc_cov);
  EXPECT_DOUBLE_EQ(rig.b_gyr_cov, want.b_gyr_cov);
  EXPECT_DOUBLE_EQ(rig.inv_expo_cov, 0.05);
  EXPECT_DOUBLE_EQ(rig.max_gap_s, 0.2);
  s.gyr_cov = 0.7;
  s.b_acc_cov = 0.0;
  const PropagationConfig over = resolve_propagation(s, test_noise());
  EXPECT_DOUBLE_EQ(over.gyr_cov, 0.7);
  EXPECT_DOUBLE_EQ(over.b_acc_cov, 0.0);
  EXPECT_DOUBLE_EQ(over.acc_cov, want.acc_cov);  // not overridden
  EXPECT_DOUBLE_EQ(over.b_gyr_cov, want.b_gyr_cov);
}

}  // namespace
}  // namespace rmgs::frontend
