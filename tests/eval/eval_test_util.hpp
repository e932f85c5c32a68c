// Synthetic trajectories for the eval tests.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

#include "core/se3.hpp"
#include "storage/tum_trajectory.hpp"

namespace rmgs_eval_test {

using rmgs::core::SE3;
using rmgs::core::SO3;
using rmgs::core::Vec3;
using rmgs::storage::StampedPose;
using rmgs::storage::TumTrajectory;

constexpr std::int64_t kT0 = 1'700'000'000'000'000'000;  // the simulator's epoch

// A figure-eight at 1.5 m height with some climb, heading along the velocity plus a small
// roll and pitch: a non-degenerate 3-D pose at every time t (seconds).
inline SE3 figure_eight(double t) {
  const double w = 2 * M_PI / 20.0;  // one lap in 20 s
  const Vec3 p(10 * std::sin(w * t), 5 * std::sin(2 * w * t), 1.5 + 0.5 * std::sin(0.3 * t));
  const Vec3 v(10 * w * std::cos(w * t), 10 * w * std::cos(2 * w * t), 0);
  const double yaw = std::atan2(v.y(), v.x());
  const SO3 R = SO3::exp(Vec3(0, 0, yaw)) * SO3::exp(Vec3(0.05 * std::sin(t), 0.03 * t / 20, 0));
  return SE3(R, p);
}

// Samples figure_eight at `rate_hz` from `t_begin_s` for `duration_s`.
inline TumTrajectory sample(double rate_hz, double duration_s, double t_begin_s = 0) {
  TumTrajectory out;
  const auto period = static_cast<std::int64_t>(std::llround(1e9 / rate_hz));
  const auto begin = static_cast<std::int64_t>(std::llround(t_begin_s * 1e9));
  for (std::int64_t k = 0; begin + k * period <= begin + std::llround(duration_s * 1e9); ++k) {
    const std::int64_t rel = begin + k * period;
    out.push_back({kT0 + rel, figure_eight(rel * 1e-9)});
  }
  return out;
}

// Each pose moved to another world frame: T' = M * T (positions scaled by `scale` first),
// plus isotropic position noise of `sigma_m` per axis.
inline TumTrajectory transformed(const TumTrajectory& in, const SE3& M, double scale = 1.0,
                                 double sigma_m = 0.0, unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  TumTrajectory out;
  for (const StampedPose& p : in) {
    const Vec3 noise = sigma_m * Vec3(n(rng), n(rng), n(rng));
    const SE3 scaled(p.T_world_body.rotation(), scale * p.T_world_body.translation() + noise);
    out.push_back({p.stamp, M * scaled});
  }
  return out;
}

}  // namespace rmgs_eval_test
