#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "sim/dataset_generator.hpp"
#include "sim/imu_model.hpp"
#include "sim/presets.hpp"
#include "sim/terrain.hpp"

namespace rmgs::sim {
namespace {

constexpr sensors::TimeNs kStart = 1'700'000'000'000'000'000;

// Integrates body rates and specific force (m/s²) with RK4, inputs linearly interpolated
// between samples.
struct Nav {
  Eigen::Quaterniond q;
  Eigen::Vector3d p, v;
};

Nav derivative(const Nav& x, const Eigen::Vector3d& w, const Eigen::Vector3d& f) {
  Nav d;
  const Eigen::Quaterniond wq(0, w.x(), w.y(), w.z());
  d.q.coeffs() = 0.5 * (x.q * wq).coeffs();
  d.p = x.v;
  d.v = x.q * f + kGravityWorld;
  return d;
}

Nav add(const Nav& x, const Nav& d, double h) {
  Nav y;
  y.q.coeffs() = x.q.coeffs() + h * d.q.coeffs();
  y.p = x.p + h * d.p;
  y.v = x.v + h * d.v;
  return y;
}

// Integrates noise-free IMU samples for 1 s from the ground-truth state at t0 and returns
// the final position error (m); velocity and rotation errors are checked inside.
double integration_error(double t0, const SimPreset& preset = make_preset("small_loop")) {
  const Trajectory traj(preset.trajectory);
  ImuModel imu(preset.imu, 7, /*noise_free=*/true);
  const double dt = 1.0 / preset.imu.rate_hz;
  const int k0 = static_cast<int>(std::lround(t0 / dt));
  const int steps = static_cast<int>(std::lround(1.0 / dt));
  std::vector<sensors::ImuSample> samples;
  for (int k = k0; k <= k0 + steps; ++k) {
    const double t = k * dt;
    samples.push_back(imu.measure(traj.state(t), kStart + core::from_seconds(t)));
    EXPECT_EQ(samples.back().unit, sensors::AccelUnit::kG);
  }
  const TrajectoryState s0 = traj.state(k0 * dt);
  Nav x{s0.T_world_imu.rotation().quaternion(), s0.T_world_imu.translation(), s0.velocity};
  for (int i = 0; i < steps; ++i) {
    const Eigen::Vector3d w0 = samples[i].gyro, w1 = samples[i + 1].gyro;
    const Eigen::Vector3d f0 = samples[i].accel * sensors::kStandardGravity;
    const Eigen::Vector3d f1 = samples[i + 1].accel * sensors::kStandardGravity;
    const Nav d1 = derivative(x, w0, f0);
    const Nav d2 = derivative(add(x, d1, dt / 2), (w0 + w1) / 2, (f0 + f1) / 2);
    const Nav d3 = derivative(add(x, d2, dt / 2), (w0 + w1) / 2, (f0 + f1) / 2);
    const Nav d4 = derivative(add(x, d3, dt), w1, f1);
    Nav next;
    next.q.coeffs() =
        x.q.coeffs() +
        dt / 6 * (d1.q.coeffs() + 2 * d2.q.coeffs() + 2 * d3.q.coeffs() + d4.q.coeffs());
    next.q.normalize();
    next.p = x.p + dt / 6 * (d1.p + 2 * d2.p + 2 * d3.p + d4.p);
    next.v = x.v + dt / 6 * (d1.v + 2 * d2.v + 2 * d3.v + d4.v);
    x = next;
  }
  const TrajectoryState s1 = traj.state((k0 + steps) * dt);
  EXPECT_GT((s1.T_world_imu.translation() - s0.T_world_imu.translation()).norm(), 0.3);
  // RK4 at 200 Hz leaves 3e-6 m/s and 4e-7 rad (measured); 1 cm/s and 1e-3 rad hid an IMU
  // model off by 0.1 % of a turn.
  EXPECT_LT((x.v - s1.velocity).norm(), 2e-5);
  EXPECT_LT(x.q.angularDistance(s1.T_world_imu.rotation().quaternion()), 2e-6);
  return (x.p - s1.T_world_imu.translation()).norm();
}

TEST(ImuModel, IntegratingNoiseFreeImuReproducesGroundTruth) {
  // Measured 1.0e-6 and 1.7e-6 m.
  EXPECT_LT(integration_error(3.0), 1e-5);   // accelerating out of the static phase
  EXPECT_LT(integration_error(12.0), 1e-5);  // cruising through a turn
}

// The IMU on hills and speed humps (terrain.hpp) measures the climb, the pitch and the roll
// the poses make: the specific force and the rates integrate back to the ground truth.
TEST(ImuModel, OnHillsIntegratingNoiseFreeImuReproducesGroundTruth) {
  GeneratorOptions o;
  o.realism = realism_profile("harsh");  // grades up to 14 %
  for (const std::string name : {"small_loop", "drive_fast"}) {
    const SimPreset p = apply_overrides(make_preset(name), o);
    ASSERT_TRUE(p.trajectory.terrain);
    EXPECT_LT(integration_error(3.0, p), 1e-5) << name;
    EXPECT_LT(integration_error(21.0, p), 1e-5) << name;
    // Over the first speed hump (crest half-way through the second).
    const Trajectory traj(p.trajectory);
    double crest = 0, top = 0;
    for (double t = 0; t < p.duration_s; t += 0.002) {
      double u, du, ddu, dddu;
      traj.path_parameter(t, u, du, ddu, dddu);
      const double h = p.trajectory.terrain->bump_height(u);
      if (h > top) top = h, crest = t;
      if (top > 0 && h == 0) break;
    }
    ASSERT_GT(top, 0) << name;
    EXPECT_LT(integration_error(crest - 0.5, p), 1e-5) << name << " at " << crest;
  }
}

TEST(ImuModel, NoiseMatchesTheDocumentedDensities) {
  SimPreset preset = make_preset("small_loop");
  preset.trajectory.static_duration = 200;  // all static: readings are bias + noise
  preset.trajectory.nominal_duration = 400;
  const Trajectory traj(preset.trajectory);
  ImuModel imu(preset.imu, 11, /*noise_free=*/false);
  const auto& n = preset.imu.noise;
  const double rate = preset.imu.rate_hz;
  const int N = 20000;
  Eigen::Vector3d sum_g = Eigen::Vector3d::Zero(), sum_gg = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_db = Eigen::Vector3d::Zero();
  Eigen::Vector3d prev_bias = imu.gyro_bias();
  const TrajectoryState s = traj.state(1.0);
  for (int k = 0; k < N; ++k) {
    const sensors::ImuSample m = imu.measure(s, kStart + k * 5'000'000LL);
    const Eigen::Vector3d e = m.gyro - imu.gyro_bias();
    sum_g += e;
    sum_gg += e.cwiseProduct(e);
    const Eigen::Vector3d db = imu.gyro_bias() - prev_bias;
    sum_db += db.cwiseProduct(db);
    prev_bias = imu.gyro_bias();
  }
  const double white = n.gyro_noise_density * std::sqrt(rate);
  const double walk = n.gyro_bias_random_walk / std::sqrt(rate);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(std::sqrt(sum_gg[i] / N), white, 0.05 * white);
    EXPECT_NEAR(std::sqrt(sum_db[i] / (N - 1)), walk, 0.05 * walk);
  }
  EXPECT_NEAR(imu.measure(s, kStart + N * 5'000'000LL).accel.z(), 1.0, 0.05);  // in g
}

TEST(ImuModel, SameSeedSameReadings) {
  const SimPreset preset = make_preset("small_loop");
  const Trajectory traj(preset.trajectory);
  ImuModel a(preset.imu, 5, false), b(preset.imu, 5, false), c(preset.imu, 6, false);
  for (int k = 0; k < 100; ++k) {
    const TrajectoryState s = traj.state(k * 0.005);
    const auto ma = a.measure(s, k), mb = b.measure(s, k), mc = c.measure(s, k);
    EXPECT_EQ(ma.gyro, mb.gyro);
    EXPECT_EQ(ma.accel, mb.accel);
    EXPECT_NE(ma.gyro, mc.gyro);
  }
}

}  // namespace
}  // namespace rmgs::sim
