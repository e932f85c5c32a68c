// Analytic rigid-body motion for the IMU tests: constant body angular rate ω and constant
// body-frame velocity v_b (a circle when ω ∥ z and v_b ⟂ ω, a helix otherwise), with the IMU
// readings it produces. Closed form:
//   R(t) = R0 Exp(ω t),  v_W(t) = R(t) v_b,  p(t) = p0 + R0 t Jl(ω t) v_b,
//   a_W(t) = R(t) (ω × v_b),  specific force f_I(t) = ω × v_b - R(t)ᵀ g.
#pragma once

#include <vector>

#include "core/se3.hpp"
#include "core/so3.hpp"
#include "core/time.hpp"
#include "frontend/state.hpp"
#include "sensors/types.hpp"

namespace rmgs::frontend::test {

struct ConstantTwistMotion {
  core::SO3 R0;
  core::Vec3 p0 = core::Vec3::Zero();
  core::Vec3 omega = core::Vec3::Zero();   // rad/s, body
  core::Vec3 v_body = core::Vec3::Zero();  // m/s, body
  core::Vec3 gravity = core::Vec3(0, 0, -9.80665);
  core::TimeNs t0 = 0;

  core::SO3 R(core::TimeNs t) const { return R0 * core::SO3::exp(omega * dt(t)); }
  core::Vec3 p(core::TimeNs t) const {
    const double s = dt(t);
    return p0 + R0 * (s * core::so3_left_jacobian(omega * s) * v_body);
  }
  core::Vec3 v(core::TimeNs t) const { return R(t) * v_body; }
  core::SE3 T(core::TimeNs t) const { return core::SE3(R(t), p(t)); }
  core::Vec3 specific_force(core::TimeNs t) const {
    return omega.cross(v_body) - (R(t).inverse() * gravity);
  }
  double dt(core::TimeNs t) const { return core::to_seconds(t - t0); }

  // The true state at t with the given biases.
  NavState state(core::TimeNs t, const core::Vec3& bg = core::Vec3::Zero(),
                 const core::Vec3& ba = core::Vec3::Zero()) const {
    NavState x;
    x.stamp = t;
    x.R_world_imu = R(t);
    x.p_world_imu = p(t);
    x.v_world = v(t);
    x.gyro_bias = bg;
    x.accel_bias = ba;
    x.gravity = gravity;
    return x;
  }

  // Noise-free samples every period_ns from first to last (inclusive), with biases added
  // and the acceleration divided by `accel_divisor` (kStandardGravity for readings in g).
  std::vector<sensors::ImuSample> imu(
      core::TimeNs first, core::TimeNs last, core::TimeNs period_ns,
      const core::Vec3& bg = core::Vec3::Zero(), const core::Vec3& ba = core::Vec3::Zero(),
      sensors::AccelUnit unit = sensors::AccelUnit::kMetersPerSecond2,
      double accel_divisor = 1.0) const {
    std::vector<sensors::ImuSample> out;
    for (core::TimeNs t = first; t <= last; t += period_ns) {
      sensors::ImuSample s;
      s.stamp = t;
      s.gyro = omega + bg;
      s.accel = (specific_force(t) + ba) / accel_divisor;
      s.unit = unit;
      out.push_back(s);
    }
    return out;
  }
};

}  // namespace rmgs::frontend::test
