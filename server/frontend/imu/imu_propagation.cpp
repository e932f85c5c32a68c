#include "frontend/imu/imu_propagation.hpp"

#include <stdexcept>
#include <string>

#include "frontend/imu/accel_unit.hpp"

namespace rmgs::frontend {
namespace {

using core::Mat3;
using core::Vec3;
using Mat3xState = Eigen::Matrix<double, 3, kStateDim>;

// The linearized step: how an error δ (and the gyro/accel noise) moves the mid-step world
// acceleration and the end rotation. See the header for the scheme.
struct StepLinearization {
  Mat3 R_mid;        // R Exp(ω dt/2)
  Mat3 dacc_dtheta;  // ∂a_W/∂δθ
  Mat3 dacc_dbg;     // ∂a_W/∂δbg (also for the gyro noise)
  Mat3 drot_dtheta;  // ∂δθ'/∂δθ
  Mat3 drot_dbg;     // ∂δθ'/∂δbg (also for the gyro noise)
};

StepLinearization linearize(const NavState& x, const ImuInput& u, double dt) {
  const Vec3 w = u.gyro - x.gyro_bias;
  const Vec3 a = u.accel - x.accel_bias;
  const Vec3 half = 0.5 * dt * w;
  const Mat3 E_half = core::SO3::exp(half).matrix();
  StepLinearization L;
  L.R_mid = x.R_world_imu.matrix() * E_half;
  // R_mid(δ) = R̂_mid Exp(E_halfᵀ δθ - Jr(ω dt/2) dt/2 δbg), and R_mid a ≈ R̂_mid (a + φ × a).
  const Mat3 Ra_hat = L.R_mid * core::hat(a);
  L.dacc_dtheta = -Ra_hat * E_half.transpose();
  L.dacc_dbg = Ra_hat * core::so3_right_jacobian(half) * (0.5 * dt);
  // R'(δ) = R̂ Exp(δθ) Exp(ω dt - δbg dt) = R̂' Exp(Exp(ω dt)ᵀ δθ - Jr(ω dt) dt δbg).
  L.drot_dtheta = core::SO3::exp(dt * w).matrix().transpose();
  L.drot_dbg = -core::so3_right_jacobian(dt * w) * dt;
  return L;
}

// The input that keeps the motion constant (zero world acceleration, no rotation).
ImuInput hold_input(const NavState& x) {
  ImuInput u;
  u.gyro = x.gyro_bias;
  u.accel = x.accel_bias - (x.R_world_imu.inverse() * x.gravity);
  return u;
}

}  // namespace

PropagationSettings parse_propagation_settings(const core::ConfigNode& n) {
  PropagationSettings c;
  const auto noise = [&n](const char* key, std::optional<double>& v) {
    if (n.has(key)) v = n.get_in_range<double>(key, 0.0, 0.0, 1e3);
  };
  noise("acc_cov", c.acc_cov);
  noise("gyr_cov", c.gyr_cov);
  noise("b_acc_cov", c.b_acc_cov);
  noise("b_gyr_cov", c.b_gyr_cov);
  c.inv_expo_cov = n.get_in_range<double>("inv_expo_cov", c.inv_expo_cov, 0.0, 1e3);
  c.max_gap_s = n.get_in_range<double>("max_gap_s", c.max_gap_s, 1e-4, 10.0);
  n.check_no_unknown_keys();
  return c;
}

PropagationConfig propagation_config_from_noise(const sensors::ImuNoise& noise) {
  PropagationConfig c;
  const double f = noise.rate_hz;
  if (!(f > 0)) throw std::invalid_argument("propagation_config_from_noise: rate_hz must be > 0");
  c.acc_cov = noise.accel_noise_density * noise.accel_noise_density * f;
  c.gyr_cov = noise.gyro_noise_density * noise.gyro_noise_density * f;
  c.b_acc_cov = noise.accel_bias_random_walk * noise.accel_bias_random_walk * f;
  c.b_gyr_cov = noise.gyro_bias_random_walk * noise.gyro_bias_random_walk * f;
  return c;
}

PropagationConfig resolve_propagation(const PropagationSettings& s, const sensors::ImuNoise& rig) {
  PropagationConfig c = propagation_config_from_noise(rig);
  c.acc_cov = s.acc_cov.value_or(c.acc_cov);
  c.gyr_cov = s.gyr_cov.value_or(c.gyr_cov);
  c.b_acc_cov = s.b_acc_cov.value_or(c.b_acc_cov);
  c.b_gyr_cov = s.b_gyr_cov.value_or(c.b_gyr_cov);
  c.inv_expo_cov = s.inv_expo_cov;
  c.max_gap_s = s.max_gap_s;
  return c;
}

NavState propagate_step(const NavState& x, const ImuInput& u, double dt) {
  const Vec3 w = u.gyro - x.gyro_bias;
  const Vec3 a = u.accel - x.accel_bias;
  const core::SO3 R_mid = x.R_world_imu * core::SO3::exp(0.5 * dt * w);
  const Vec3 acc_world = R_mid * a + x.gravity;
  NavState o = x;
  o.stamp = x.stamp + core::from_seconds(dt);
  o.R_world_imu = x.R_world_imu * core::SO3::exp(dt * w);
  o.p_world_imu = x.p_world_imu + x.v_world * dt + 0.5 * dt * dt * acc_world;
  o.v_world = x.v_world + dt * acc_world;
  return o;
}

StateCov propagation_transition(const NavState& x, const ImuInput& u, double dt) {
  const StepLinearization L = linearize(x, u, dt);
  // ∂a_W/∂δ over the whole error state.
  Mat3xState A = Mat3xState::Zero();
  A.block<3, 3>(0, kRot) = L.dacc_dtheta;
  A.block<3, 3>(0, kBg) = L.dacc_dbg;
  A.block<3, 3>(0, kBa) = -L.R_mid;
  A.block<3, 3>(0, kGrav) = Mat3::Identity();

  StateCov F = StateCov::Identity();
  F.block<3, 3>(kRot, kRot) = L.drot_dtheta;
  F.block<3, 3>(kRot, kBg) = L.drot_dbg;
  F.block<3, kStateDim>(kPos, 0) += 0.5 * dt * dt * A;
  F.block<3, 3>(kPos, kVel) += Mat3::Identity() * dt;
  F.block<3, kStateDim>(kVel, 0) += dt * A;
  return F;
}

StateCov propagation_noise(const PropagationConfig& c, const NavState& x, const ImuInput& u,
                           double dt) {
  const StepLinearization L = linearize(x, u, dt);
  // Gyro noise enters like δbg, accel noise like δba.
  Eigen::Matrix<double, kStateDim, 3> Gg = Eigen::Matrix<double, kStateDim, 3>::Zero();
  Gg.block<3, 3>(kRot, 0) = L.drot_dbg;
  Gg.block<3, 3>(kPos, 0) = 0.5 * dt * dt * L.dacc_dbg;
  Gg.block<3, 3>(kVel, 0) = dt * L.dacc_dbg;
  Eigen::Matrix<double, kStateDim, 3> Ga = Eigen::Matrix<double, kStateDim, 3>::Zero();
  Ga.block<3, 3>(kPos, 0) = -0.5 * dt * dt * L.R_mid;
  Ga.block<3, 3>(kVel, 0) = -dt * L.R_mid;

  // FAST-LIVO2 convention: Gg, Ga already carry one factor dt, so the variances are used as
  // they are (they enter as cov · dt²).
  StateCov Q = c.gyr_cov * Gg * Gg.transpose() + c.acc_cov * Ga * Ga.transpose();
  const double dt2 = dt * dt;
  Q.block<3, 3>(kBg, kBg).diagonal().array() += c.b_gyr_cov * dt2;
  Q.block<3, 3>(kBa, kBa).diagonal().array() += c.b_acc_cov * dt2;
  Q(kExpo, kExpo) += c.inv_expo_cov * dt2;
  return 0.5 * (Q + Q.transpose());
}

ImuPropagator::ImuPropagator(const PropagationConfig& config, double detected_accel_scale)
    : config_(config), accel_scale_(detected_accel_scale) {
  if (!(detected_accel_scale > 0))
    throw std::invalid_argument("ImuPropagator: detected_accel_scale must be > 0");
}

PropagationResult ImuPropagator::propagate(Belief& b, const std::vector<sensors::ImuSample>& imu,
                                           core::TimeNs target) const {
  const core::TimeNs start = b.x.stamp;
  if (target < start)
    throw std::invalid_argument("ImuPropagator::propagate: target " + std::to_string(target) +
                                " ns is before the state's stamp " + std::to_string(start));
  const auto input_of = [&](const sensors::ImuSample& s) {
    ImuInput u;
    u.gyro = s.gyro;
    u.accel = accel_in_mps2(s, accel_scale_);
    return u;
  };
  const auto mid = [](const ImuInput& p, const ImuInput& q) {
    ImuInput m;
    m.gyro = 0.5 * (p.gyro + q.gyro);
    m.accel = 0.5 * (p.accel + q.accel);
    return m;
  };

  // Valid samples in time order; the head is the last one at or before the start (or the
  // first one when all are later).
  PropagationResult r;
  std::vector<const sensors::ImuSample*> ordered;
  ordered.reserve(imu.size());
  for (const auto& s : imu) {
    if (!s.gyro.allFinite() || !s.accel.allFinite() ||
        (!ordered.empty() && s.stamp <= ordered.back()->stamp)) {
      ++r.skipped_samples;
      continue;
    }
    ordered.push_back(&s);
  }
  std::size_t head = 0;
  while (head + 1 < ordered.size() && ordered[head + 1]->stamp <= start)
    ++head;

  const auto record = [&](const NavState& x, const ImuInput& u, double dt) {
    ImuPose pose;
    pose.stamp = x.stamp;
    pose.R_world_imu = x.R_world_imu;
    pose.p_world_imu = x.p_world_imu;
    pose.v_world = x.v_world;
    pose.angvel_imu = u.gyro - x.gyro_bias;
    // The world acceleration of the step that starts here (mid-step rotation, as in
    // propagate_step), so that p + v τ + ½ a_W τ² reaches the next pose exactly at τ = dt.
    const core::SO3 R_mid = x.R_world_imu * core::SO3::exp(0.5 * dt * pose.angvel_imu);
    pose.acc_world = R_mid * (u.accel - x.accel_bias) + x.gravity;
    r.poses.push_back(pose);
  };
  const auto step = [&](const ImuInput& u, core::TimeNs t_end) {
    const double dt = core::to_seconds(t_end - b.x.stamp);
    record(b.x, u, dt);
    const StateCov F = propagation_transition(b.x, u, dt);
    const StateCov Q = propagation_noise(config_, b.x, u, dt);
    b.P = F * b.P * F.transpose() + Q;
    b.x = propagate_step(b.x, u, dt);
    b.x.stamp = t_end;  // exact, without the rounding of dt
  };

  ImuInput last = ordered.empty() ? hold_input(b.x) : input_of(*ordered[head]);
  for (std::size_t k = head; k < ordered.size(); ++k) {
    const sensors::ImuSample& s = *ordered[k];
    if (s.stamp <= start) continue;  // the head itself
    if (s.stamp > target) break;
    // A gap ends at the first sample after it, which one propagation alone uses: counted once
    // however the update times split it.
    if (k > 0 && core::to_seconds(s.stamp - ordered[k - 1]->stamp) > config_.max_gap_s)
      ++r.long_gaps;
    const ImuInput u = input_of(s);
    step(mid(last, u), s.stamp);
    last = u;
    ++r.samples_used;
  }
  if (b.x.stamp < target) step(last, target);
  // The pose at the target holds the last sample's input for extrapolation past it.
  record(b.x, last, 0.0);
  b.P = (0.5 * (b.P + b.P.transpose())).eval();  // eval: P is read transposed
  return r;
}

}  // namespace rmgs::frontend
