// IMU forward propagation of the IESKF state and its 19×19 error covariance (FAST-LIVO2's
// forward propagation), recording the IMU poses that the backward propagation
// (undistortion.hpp) uses. Frames: W world (gravity aligned, z up), I IMU body. Units SI,
// time int64 ns (DESIGN.md §4). Error-state layout and right perturbation: state.hpp.
//
// One integration step over dt with the raw measurements u = (ω_m, a_m) averaged over the
// step (the midpoint of the two samples, as FAST-LIVO2):
//   ω = ω_m - bg,  a = a_m - ba,  R_mid = R Exp(ω dt/2),  a_W = R_mid a + g
//   R' = R Exp(ω dt),  p' = p + v dt + ½ a_W dt²,  v' = v + a_W dt,  bg, ba, g, τ constant.
// FAST-LIVO2 rotates a by the end-of-step R; the half-step rotation here makes the scheme
// second-order accurate in dt. The noise follows FAST-LIVO2's discrete convention: each
// *_cov is a per-sample variance and enters the covariance multiplied by dt²; the rig's
// continuous densities are converted to it by propagation_config_from_noise.
#pragma once

#include <optional>
#include <vector>

#include "core/config_node.hpp"
#include "core/so3.hpp"
#include "core/time.hpp"
#include "frontend/state.hpp"
#include "sensors/sensor_config.hpp"
#include "sensors/types.hpp"

namespace rmgs::frontend {

// What the propagator uses. The four noise terms are FAST-LIVO2's per-sample variances (its
// imu/acc_cov, gyr_cov, b_acc_cov, b_gyr_cov): each enters the covariance as cov · dt² per
// step. The filter takes them from the rig's densities (resolve_propagation); the defaults
// here are FAST-LIVO2's Avia values, what propagation_config_from_noise gives for the
// default sensors::ImuNoise.
struct PropagationConfig {
  double acc_cov = 0.5;       // (m/s²)²: FAST-LIVO2 Avia imu/acc_cov
  double gyr_cov = 0.3;       // (rad/s)²: FAST-LIVO2 Avia imu/gyr_cov
  double b_acc_cov = 1e-4;    // (m/s³)², accel bias random walk: FAST-LIVO2 Avia imu/b_acc_cov
  double b_gyr_cov = 1e-4;    // (rad/s²)², gyro bias random walk: FAST-LIVO2 Avia imu/b_gyr_cov
  double inv_expo_cov = 0.2;  // inverse-exposure random walk: FAST-LIVO2 cov_inv_expo default
  // A gap between consecutive samples above this is integrated anyway but counted in
  // PropagationResult::long_gaps, and the estimator reports it (FAST-LIVO2 has no such
  // check; 0.1 s = 20 samples at 200 Hz).
  double max_gap_s = 0.1;
};

// The `frontend.propagation` section. The rig's calibration (sensors.yaml `imu:` densities)
// sets the IMU noise; each of the four noise keys here, when present, overrides the value
// the rig gives (a tuning knob in FAST-LIVO2's per-sample units, e.g. to inflate the noise
// of a vibrating mount). inv_expo_cov and max_gap_s are the filter's own.
struct PropagationSettings {
  std::optional<double> acc_cov, gyr_cov, b_acc_cov, b_gyr_cov;  // units as PropagationConfig
  double inv_expo_cov = PropagationConfig{}.inv_expo_cov;
  double max_gap_s = PropagationConfig{}.max_gap_s;
};

// Reads the keys above from `node` (all optional); throws ConfigError on an unknown key or a
// value out of range.
PropagationSettings parse_propagation_settings(const core::ConfigNode& node);

// FAST-LIVO2-convention variances from continuous noise densities (Kalibr convention):
// white noise of density σ (unit/√Hz) sampled at rate f has a per-sample variance σ² f, so
// that σ² f · dt² = σ² dt, the continuous model's growth over one step at the nominal rate;
// a bias random walk density σ_b gives σ_b² f the same way. inv_expo_cov and max_gap_s keep
// their defaults.
PropagationConfig propagation_config_from_noise(const sensors::ImuNoise& noise);

// The filter's configuration: propagation_config_from_noise(rig), then each override set in
// `settings`, and its inv_expo_cov and max_gap_s.
PropagationConfig resolve_propagation(const PropagationSettings& settings,
                                      const sensors::ImuNoise& rig);

// The raw measurement over one step: angular rate (rad/s) and specific force (m/s²), in I,
// biases not removed.
struct ImuInput {
  core::Vec3 gyro = core::Vec3::Zero();
  core::Vec3 accel = core::Vec3::Zero();
};

// The IMU state at `stamp` and the motion held constant from `stamp` to the next pose:
// FAST-LIVO2's Pose6D, used by the backward propagation.
struct ImuPose {
  core::TimeNs stamp = 0;
  core::SO3 R_world_imu;
  core::Vec3 p_world_imu = core::Vec3::Zero();  // m, in W
  core::Vec3 v_world = core::Vec3::Zero();      // m/s, in W
  // a_W = R_mid (a_m - ba) + g of the step starting here (R_mid = R for the last pose), m/s²
  core::Vec3 acc_world = core::Vec3::Zero();
  core::Vec3 angvel_imu = core::Vec3::Zero();  // ω_m - bg, rad/s, in I
};

// One step of the scheme above (x.stamp advances by dt).
NavState propagate_step(const NavState& x, const ImuInput& u, double dt);
// The error-state transition F = ∂(x' ⊟ x̂')/∂δ of propagate_step at x (exact to first order
// in the error, right perturbation on R).
StateCov propagation_transition(const NavState& x, const ImuInput& u, double dt);
// The process noise Q of one step (symmetric PSD), in the layout of state.hpp.
StateCov propagation_noise(const PropagationConfig& c, const NavState& x, const ImuInput& u,
                           double dt);

struct PropagationResult {
  // Poses at the start time, at every sample strictly inside (start, target) and at the
  // target, in time order; the last one holds the last sample's input for extrapolation.
  std::vector<ImuPose> poses;
  int samples_used = 0;     // samples with stamp in (start, target]
  int long_gaps = 0;        // sample-to-sample gaps > max_gap_s ending in (start, target]
  int skipped_samples = 0;  // non-finite, or not later than their predecessor
};

class ImuPropagator {
 public:
  // `detected_accel_scale` converts kUnknown-unit accelerations to m/s² (from the IMU
  // initializer); samples that declare kG or kMetersPerSecond2 are converted by that unit.
  explicit ImuPropagator(const PropagationConfig& config = {}, double detected_accel_scale = 1.0);

  // Propagates `belief` (state and covariance) from belief.x.stamp to `target`
  // (≥ belief.x.stamp, else std::invalid_argument) through `imu`, sorted by stamp (samples
  // not later than their predecessor, or non-finite, are skipped). The step that ends at a sample
  // uses the midpoint of it and its predecessor; the first step starts from the last sample at or
  // before the start time (or, with none, the first sample) and the last step extrapolates
  // the last sample not after the target, as FAST-LIVO2. Samples after the target are
  // ignored. With no sample at all the state keeps its velocity and orientation (zero world
  // acceleration). On return belief.x.stamp == target and P is symmetric.
  PropagationResult propagate(Belief& belief, const std::vector<sensors::ImuSample>& imu,
                              core::TimeNs target) const;

  const PropagationConfig& config() const { return config_; }
  double detected_accel_scale() const { return accel_scale_; }

 private:
  PropagationConfig config_;
  double accel_scale_;
};

}  // namespace rmgs::frontend
