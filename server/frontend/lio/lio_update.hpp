// The LiDAR update of the IESKF (FAST-LIVO2's LIO update): iterated point-to-plane residuals
// of the undistorted scan against the voxel map of planes, re-associated at every iterate.
// Points are in I at the update time (undistortion.hpp), placed with sensors.yaml's LiDAR–IMU
// extrinsic; the update applies the state's correction of it (state.hpp) and, when
// configured, estimates it (FAST-LIO2's extrinsic_est_en). The map is in W. Units SI.
#pragma once

#include <cstddef>
#include <vector>

#include "core/config_node.hpp"
#include "frontend/lidar/point_covariance.hpp"
#include "frontend/lidar/voxel_map.hpp"
#include "frontend/state.hpp"

namespace rmgs::frontend {

struct LioUpdateConfig {
  int max_iterations = 5;          // FAST-LIVO2 Avia lio.max_iterations (PAPER.md: 5)
  double converge_rot_deg = 0.01;  // stop when the step is below both (FAST-LIO epsi 1e-3 rad·m
  double converge_pos_m = 0.001;   // class; chosen per component)
  double downsample_m = 0.1;       // FAST-LIVO2 Avia preprocess filter_size_surf (0.1 m)
  double weight_eps = 0.001;       // FAST-LIVO2: weight 1 / (0.001 + sigma_plane + nᵀΣn)
  // Bounded influence (chosen; not in FAST-LIVO2): a row whose residual exceeds robust_sigma
  // of its standard deviation sqrt(weight_eps + sigma_plane + nᵀΣn) has its weight scaled by
  // robust_sigma / |r/σ| (Huber), so the points of a moving object that still pass the
  // association gate (|r| < sigma_num·sqrt(sigma_l)) pull with a bounded force. 0: off, the
  // default: the gate already bounds |r/σ| below ~1.7, and 1.0 cost 0.2 mm of ATE on
  // small_loop lio (3.75 → 3.93 mm) with no measured gain (docs/frontend.md).
  double robust_sigma = 0.0;
  // Association gates with the prior's pose uncertainty in the first iteration, then with
  // the point noise alone. When the prior is uncertain (position std above
  // wide_gate_prior_std_m, e.g. after a divergence reset) the wide gate stays until an
  // iteration moves the pose by less than wide_gate_step_m / _deg (chosen: a few times the
  // LiDAR noise). Keeping it longer in normal tracking lets wrong planes in (corridor).
  double wide_gate_prior_std_m = 0.1;
  double wide_gate_step_m = 0.05;
  double wide_gate_step_deg = 0.5;
  // Divergence checks (chosen): an update is rejected when fewer than min_matched_ratio of
  // the points match a plane, or the weighted RMS residual per row exceeds max_rms_sigma.
  double min_matched_ratio = 0.1;
  double max_rms_sigma = 10.0;
  // Innovation check (chosen): a correction of the prior larger than both the absolute
  // bound and max_correction_sigma of the prior's standard deviation means the prior was
  // wrong (e.g. corrupted IMU), and the update is rejected as a divergence.
  double max_correction_m = 0.5;
  double max_correction_deg = 5.0;
  double max_correction_sigma = 5.0;
  LidarNoise noise;
  // Online LiDAR–IMU extrinsic (chosen; off by default, docs/frontend.md): estimated from
  // the point-to-plane rows, with a zero-mean prior of these σ on the correction. The points
  // are undistorted with the nominal extrinsic and corrected after (a second-order error:
  // the correction times the motion within a scan).
  bool estimate_extrinsic_rotation = false;
  bool estimate_extrinsic_translation = false;
  double extrinsic_prior_rotation_deg = 0.5;
  double extrinsic_prior_translation_m = 0.03;
};

// Sets the LiDAR–IMU extrinsic block of `belief` to the prior of `config`: correction zero,
// σ² of the estimated parts (kFixedCalibrationVariance for the others), uncorrelated.
void set_lidar_extrinsic_prior(const LioUpdateConfig& config, Belief* belief);

// Reads a `lio` section (keys above; `noise` as a lidar_noise sub-section). Throws
// core::ConfigError on unknown keys or out-of-range values.
LioUpdateConfig parse_lio_update_config(const core::ConfigNode& section);

// A downsampled scan ready for the update: points in I and their measurement covariances
// Σ_I (constant during the update).
struct LioScan {
  std::vector<core::Vec3> points_imu;
  std::vector<core::Mat3> cov_imu;
  std::vector<float> intensity;  // as received, when given
};

// One point per downsample_m cube (the one closest to the cube centre), with Σ_I;
// `intensity` (optional, one per point) is carried along.
LioScan prepare_lio_scan(const std::vector<core::Vec3>& points_imu, const core::SE3& T_imu_lidar,
                         const LioUpdateConfig& config,
                         const std::vector<float>* intensity = nullptr);

struct LioUpdateStats {
  std::size_t points = 0;
  std::size_t matched = 0;       // in the final iterate
  std::size_t downweighted = 0;  // matched rows beyond robust_sigma in the final iterate
  int iterations = 0;
  bool converged = false;
  bool accepted = false;      // false: the belief was left at the prior (see reason)
  double rms_residual_m = 0;  // of the matched points, final iterate
  double rms_sigma = 0;       // sqrt(Σ w r² / rows): residuals in units of their sigma
  const char* reason = "";    // why it was rejected
  bool diverged = false;      // rejected by the innovation check: the prior is not trusted
  double correction_m = 0, correction_deg = 0;  // of the final iterate from the prior
};

// Updates `belief` (the propagated prior at the scan's update time) in place. On rejection
// the belief keeps the prior. Matching runs over the points in parallel (TBB).
LioUpdateStats lio_update(const LioScan& scan, const VoxelMap& map, const LioUpdateConfig& config,
                          Belief& belief);

// The scan's points in W with their world covariances (measurement and pose uncertainty of
// `belief`, its LiDAR extrinsic correction applied), for VoxelMap::update after the update.
std::vector<VoxelPoint> world_voxel_points(const LioScan& scan, const Belief& belief);

}  // namespace rmgs::frontend
