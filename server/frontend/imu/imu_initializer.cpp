#include "frontend/imu/imu_initializer.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "frontend/imu/accel_unit.hpp"

namespace rmgs::frontend {
namespace {

using sensors::AccelUnit;

AccelUnit effective_unit(const sensors::ImuSample& s, AccelUnit configured) {
  return s.unit != AccelUnit::kUnknown ? s.unit : configured;
}

// The rotation R_world_imu with yaw 0 (R = Ry(pitch) Rx(roll)) that maps the measured
// specific force direction f (in I; it points up when static) to +z of W.
core::SO3 gravity_aligned_rotation(const Eigen::Vector3d& f) {
  const Eigen::Vector3d u = f.normalized();
  const double roll = std::atan2(u.y(), u.z());
  const double pitch = std::atan2(-u.x(), std::hypot(u.y(), u.z()));
  const core::Quat q = Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                       Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  return core::SO3(q);
}

// The norm of the per-axis standard deviation of the means of consecutive blocks of
// `block_s` (by the window's mean sample period; the last partial block is left out); the
// samples' own standard deviation when a block is one sample or there are fewer than two.
template <class Value>
double block_mean_std(const std::deque<sensors::ImuSample>& w, const Value& value, double block_s) {
  const std::size_t n = w.size();
  const double span_s = n > 1 ? core::to_seconds(w.back().stamp - w.front().stamp) : 0.0;
  const double period_s = n > 1 ? span_s / static_cast<double>(n - 1) : 0.0;
  std::size_t per_block = 1;
  if (block_s > 0 && period_s > 0)
    per_block = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(block_s / period_s)));
  if (n / per_block < 2) per_block = 1;
  const std::size_t blocks = n / per_block;
  std::vector<Eigen::Vector3d> means(blocks, Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < blocks * per_block; ++i)
    means[i / per_block] += value(w[i]);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (auto& m : means) {
    m /= static_cast<double>(per_block);
    mean += m;
  }
  mean /= static_cast<double>(blocks);
  Eigen::Vector3d var = Eigen::Vector3d::Zero();
  for (const auto& m : means)
    var += (m - mean).cwiseAbs2();
  var /= std::max(1.0, static_cast<double>(blocks) - 1.0);
  return std::sqrt(var.sum());
}

}  // namespace

ImuInitConfig parse_imu_init_config(const core::ConfigNode& n) {
  ImuInitConfig c;
  c.window_samples = n.get_in_range<int>("window_samples", c.window_samples, 2, 100000);
  c.max_gyro_norm = n.get_in_range<double>("max_gyro_norm", c.max_gyro_norm, 1e-6, 10.0);
  c.max_accel_std = n.get_in_range<double>("max_accel_std", c.max_accel_std, 1e-6, 10.0);
  c.static_block_s = n.get_in_range<double>("static_block_s", c.static_block_s, 0.0, 10.0);
  c.max_gravity_deviation =
      n.get_in_range<double>("max_gravity_deviation", c.max_gravity_deviation, 1e-6, 5.0);
  c.timeout_s = n.get_in_range<double>("timeout_s", c.timeout_s, 0.0, 3600.0);
  const auto var = [&](const char* key, double& v) {
    v = n.get_in_range<double>(key, v, 0.0, 1e3);
  };
  var("init_cov_rot", c.init_cov_rot);
  var("init_cov_pos", c.init_cov_pos);
  var("init_cov_vel", c.init_cov_vel);
  var("init_cov_gyro_bias", c.init_cov_gyro_bias);
  var("init_cov_accel_bias", c.init_cov_accel_bias);
  var("init_cov_gravity", c.init_cov_gravity);
  var("init_cov_inv_exposure", c.init_cov_inv_exposure);
  n.check_no_unknown_keys();
  return c;
}

ImuInitializer::ImuInitializer(const ImuInitConfig& config, AccelUnit configured_unit)
    : config_(config), configured_unit_(configured_unit) {
  if (config_.window_samples < 2)
    throw std::invalid_argument("ImuInitializer: window_samples must be >= 2");
  status_.window_samples = config_.window_samples;
  update_message();
}

const ImuInitResult& ImuInitializer::result() const {
  if (!status_.initialized) throw std::logic_error("ImuInitializer::result: not initialized");
  return result_;
}

ImuInitializer::WindowStats ImuInitializer::stats(const std::deque<sensors::ImuSample>& w) const {
  WindowStats st;
  bool all_known = true;
  for (const auto& s : w)
    all_known = all_known && effective_unit(s, configured_unit_) != AccelUnit::kUnknown;
  // Readings in m/s² where the unit is known, else raw (a stream has one unit).
  const auto value = [&](const sensors::ImuSample& s) -> Eigen::Vector3d {
    return all_known ? Eigen::Vector3d(s.accel *
                                       accel_unit_scale(effective_unit(s, configured_unit_), 1.0))
                     : s.accel;
  };
  const double n = static_cast<double>(w.size());
  st.mean_accel.setZero();
  st.mean_gyro.setZero();
  for (const auto& s : w) {
    st.mean_accel += value(s);
    st.mean_gyro += s.gyro;
    st.max_gyro_norm = std::max(st.max_gyro_norm, s.gyro.norm());
  }
  st.mean_accel /= n;
  st.mean_gyro /= n;
  Eigen::Vector3d var = Eigen::Vector3d::Zero();
  for (const auto& s : w)
    var += (value(s) - st.mean_accel).cwiseAbs2();
  var /= std::max(1.0, n - 1.0);
  const double raw_norm = st.mean_accel.norm();
  if (all_known) {
    st.scale = 1.0;
    const AccelUnit u = effective_unit(w.back(), configured_unit_);
    st.unit = u;
  } else {
    // The unit whose scaled norm is closer (in ratio) to standard gravity.
    const double in_g = std::abs(std::log(std::max(raw_norm, 1e-12)));
    const double in_mps2 =
        std::abs(std::log(std::max(raw_norm, 1e-12) / sensors::kStandardGravity));
    st.unit = in_g < in_mps2 ? AccelUnit::kG : AccelUnit::kMetersPerSecond2;
    st.scale = st.unit == AccelUnit::kG ? sensors::kStandardGravity : 1.0;
  }
  st.accel_std = std::sqrt(var.sum()) * st.scale;
  st.motion_std = block_mean_std(w, value, config_.static_block_s) * st.scale;
  st.gravity_norm = raw_norm * st.scale;
  return st;
}

double ImuInitializer::quietness_score(const WindowStats& st) const {
  // Each limit's use; the smallest sum is the quietest window.
  return st.motion_std / config_.max_accel_std + st.max_gyro_norm / config_.max_gyro_norm +
         std::abs(st.gravity_norm - sensors::kStandardGravity) / config_.max_gravity_deviation;
}

void ImuInitializer::restart(const std::string& reason) {
  if (!window_.empty()) ++status_.restarts;
  window_.clear();
  status_.last_restart_reason = reason;
}

bool ImuInitializer::add(const sensors::ImuSample& s) {
  if (status_.initialized) return true;
  if (!s.accel.allFinite() || !s.gyro.allFinite() || (have_first_ && s.stamp <= last_stamp_)) {
    ++status_.invalid_samples;
    update_message();
    return false;
  }
  if (!have_first_) {
    have_first_ = true;
    first_stamp_ = s.stamp;
  }
  last_stamp_ = s.stamp;
  const auto n = static_cast<std::size_t>(config_.window_samples);

  recent_.push_back(s);
  if (recent_.size() > n) recent_.pop_front();
  if (recent_.size() == n) {
    const double score = quietness_score(stats(recent_));
    if (best_.empty() || score < best_score_) {
      best_ = recent_;
      best_score_ = score;
    }
  }

  const double w = s.gyro.norm();
  if (w > config_.max_gyro_norm) {
    std::ostringstream why;
    why << "rotating, |w| " << w << " rad/s > " << config_.max_gyro_norm;
    restart(why.str());
  } else {
    window_.push_back(s);
    if (window_.size() == n) {
      const WindowStats st = stats(window_);
      const double dev = std::abs(st.gravity_norm - sensors::kStandardGravity);
      if (st.motion_std <= config_.max_accel_std && dev <= config_.max_gravity_deviation) {
        finish(window_, st, false);
        return true;
      }
      std::ostringstream why;
      if (st.motion_std > config_.max_accel_std)
        why << "accelerating, accel std " << st.motion_std << " m/s² > " << config_.max_accel_std;
      else
        why << "|accel| " << st.gravity_norm << " m/s² is not gravity (off by " << dev << ")";
      restart(why.str());
    }
  }

  if (core::to_seconds(s.stamp - first_stamp_) >= config_.timeout_s && recent_.size() >= 2) {
    const auto& w_used = best_.empty() ? recent_ : best_;
    const WindowStats st = stats(w_used);
    spdlog::warn(
        "IMU init: no static window of {} samples in {:.1f} s ({} restarts, last: {}); "
        "initializing from the quietest window (accel std {:.3f} m/s², max |w| {:.3f} rad/s, "
        "|g| {:.3f} m/s²)",
        config_.window_samples, config_.timeout_s, status_.restarts, status_.last_restart_reason,
        st.accel_std, st.max_gyro_norm, st.gravity_norm);
    finish(w_used, st, true);
    return true;
  }
  update_message();
  return false;
}

void ImuInitializer::finish(const std::deque<sensors::ImuSample>& w, const WindowStats& st,
                            bool forced) {
  ImuInitResult& r = result_;
  r.unit = st.unit;
  r.accel_scale = st.unit == AccelUnit::kG ? sensors::kStandardGravity : 1.0;
  r.gravity_norm = st.gravity_norm;
  r.accel_std = st.accel_std;
  r.samples_used = static_cast<int>(w.size());
  r.forced = forced;

  NavState& x = r.belief.x;
  x = NavState{};
  x.stamp = w.back().stamp;
  x.R_world_imu = gravity_aligned_rotation(st.mean_accel);
  x.gyro_bias = st.mean_gyro;
  x.gravity = Eigen::Vector3d(0, 0, -st.gravity_norm);

  StateVec d = StateVec::Zero();
  d.segment<3>(kRot).setConstant(config_.init_cov_rot);
  d.segment<3>(kPos).setConstant(config_.init_cov_pos);
  d.segment<3>(kVel).setConstant(config_.init_cov_vel);
  d.segment<3>(kBg).setConstant(config_.init_cov_gyro_bias);
  d.segment<3>(kBa).setConstant(config_.init_cov_accel_bias);
  d.segment<3>(kGrav).setConstant(config_.init_cov_gravity);
  d(kExpo) = config_.init_cov_inv_exposure;
  // The camera and LiDAR calibrations are the estimator's to set (their priors).
  d.tail<kStateDim - kCamRot>().setConstant(kFixedCalibrationVariance);
  r.belief.P = d.asDiagonal();

  status_.initialized = true;
  status_.static_samples = static_cast<int>(w.size());
  update_message();
}

void ImuInitializer::update_message() {
  std::ostringstream m;
  if (status_.initialized) {
    m << "IMU initialized" << (result_.forced ? " (forced after timeout)" : "") << ": |g| "
      << result_.gravity_norm << " m/s², unit " << (result_.unit == AccelUnit::kG ? "g" : "m/s²")
      << ", " << result_.samples_used << " samples";
  } else {
    status_.static_samples = static_cast<int>(window_.size());
    m << "IMU init: " << status_.static_samples << "/" << status_.window_samples
      << " static samples";
    if (status_.restarts > 0)
      m << " (" << status_.restarts << " restarts: " << status_.last_restart_reason << ")";
    if (status_.invalid_samples > 0) m << ", " << status_.invalid_samples << " invalid skipped";
  }
  status_.message = m.str();
}

}  // namespace rmgs::frontend
