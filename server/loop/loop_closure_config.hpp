// Settings of loop closure on the Gaussian map (PAPER.md Sec. III-D; config key `loop:` in
// config/mapping.yaml and config/server.yaml). Distances in metres, angles in degrees,
// times in seconds.
#pragma once

#include "core/config_node.hpp"
#include "loop/gaussian_gicp.hpp"
#include "loop/pose_graph.hpp"

namespace rmgs::loop {

struct LoopClosureConfig {
  bool enabled = true;
  // Loops within a session are searched, registered and applied with this on (off: only
  // loops against a stored map, which align a session extending it, always run). On
  // long_drive with a drifting front-end (bench/bench_loop.sh) the applied loops lower the
  // ATE from 0.35 m to 0.13 m, on campus_loop from 7.3 to 4.2 cm; with a precise odometry
  // they are found consistent with it and not applied.
  bool in_session_loops = true;
  // Candidates: historical loopframes within this distance of the current one (corrected
  // positions), skipping the `skip_recent` latest loopframes and those less than
  // `min_time_gap_s` older: those are the odometry's own neighbourhood, not a revisit.
  // Chosen: a LiDAR's overlap at 10 m is still most of the scene; 5 loopframes and 20 s
  // keep the previous lap out of a straight stretch.
  double candidate_radius_m = 10.0;
  int skip_recent = 5;
  double min_time_gap_s = 20.0;
  int max_attempts = 2;  // candidates registered per event, nearest first
  // After an accepted loop, the next this many loopframes search no candidates: they
  // revisit the same place, and one loop per stretch is what the graph needs (chosen:
  // ~5 m of a walk).
  int loopframes_between_loops = 5;
  // Before a session extending a stored map is aligned to it, its loopframes look for the
  // stored ones this far away (its initial pose may be off by metres).
  double stored_candidate_radius_m = 30.0;

  // Target set: Gaussians seen by the keyframes of the candidate's segment and of
  // `target_segments_around` segments on each side, within target_max_distance_m of a
  // keyframe; the source: the current segment's Gaussians within the same distance of its
  // keyframes (the sky shell is left out). Both thinned to one Gaussian per voxel.
  int target_segments_around = 1;
  double target_max_distance_m = 30.0;
  double voxel_m = 0.2;
  std::size_t min_source = 200, min_target = 500;
  // Covariances of the registration: from each thinned Gaussian's k nearest thinned
  // neighbours (the surface at the voxel's scale), or 0: the Gaussians' own shapes (the
  // paper's). Measured on 300 recorded simulated loop trials (rmgs-bench-loop-register,
  // docs/benchmarks.md): k = 10 is 0.007 m / 0.02° from the truth (median; p90 0.018 m /
  // 0.05°) where the Gaussians' shapes are 0.039 m / 0.16° (p90 0.15 m / 0.45°), 2.5× faster.
  int covariance_neighbors = 10;

  // Registration: within a session, one pass from the current estimate (the odometry's
  // drift is small); against a stored map not yet aligned, first a coarse pass (wide
  // correspondences, for an initial error of metres), then the fine one. Acceptance on
  // the fine one.
  double coarse_max_correspondence_m = 2.5;
  GicpConfig gicp;  // the fine pass (max_correspondence_m 1.0 by default)
  AcceptanceConfig acceptance;
  // A loop may not move the current segment by more than this plus drift_ratio × the
  // distance travelled since the candidate: a larger correction is a wrong match (e.g. a
  // repeated facade one bay over), not drift. Chosen: 0.5 m + 1 % of the path (LiDAR-
  // inertial odometry drifts well under 1 %: FAST-LIVO2 3.55 m on 551 m is 0.6 %), 5°.
  double max_correction_m = 0.5;
  double max_correction_drift_ratio = 0.01;
  double max_correction_deg = 5.0;
  // Information of a loop edge: the registration's Hessian times this. Its covariances are
  // the (1, 1, 1e-3) m² plane model, not measured noise, so the raw Hessian would make every
  // loop edge thousands of times stiffer than the odometry; chosen so one loop of ~10k
  // Gaussians weighs like a few centimetres / tenths of a degree.
  double loop_information_scale = 0.01;
  // Odometry edges: the front-end's covariance at the loopframe, floored at these standard
  // deviations (the filter's covariance is relative to its local map, so it understates the
  // drift between loopframes).
  double odometry_min_sigma_m = 0.02;
  double odometry_min_sigma_deg = 0.2;

  // A loop within the session whose correction is below both of these agrees with the
  // odometry to within what registering Gaussian maps resolves, so it is counted
  // ("consistent with the odometry") but not added: a precise odometry would otherwise be
  // pulled by the registration's own error. 0.075 m (was 0.05) from bench/bench_loop.sh:
  // with the default front-end (2 mm drift) campus_loop applied a loop 6.3 cm off at 0.05 m
  // and ended at 37 mm ATE instead of 2.1 mm, with 0.075 m it stays at 2.1 mm; with the
  // drifting front-end 3.0 / 3.1 cm (campus_loop) and 5.5 cm (long_drive) against 3.05 and
  // 5.4 cm at 0.05 m. The recorded trials' registrations are within 4.3 cm (worst).
  double min_loop_correction_m = 0.075;
  double min_loop_correction_deg = 0.5;

  PoseGraphOptions graph;
  PoseGraphSolveConfig solve;
  // Corrections smaller than these are not sent to the map (they would only churn it).
  double min_correction_m = 0.002;
  double min_correction_deg = 0.02;

  void check() const;  // std::invalid_argument naming the bad value
};

// Reads the `loop` section: every key above by its name (gicp and acceptance keys flat:
// fine_max_correspondence_m, max_iterations, min_inlier_ratio, max_rmse_m), range-checked;
// unknown keys are a core::ConfigError naming them.
LoopClosureConfig parse_loop_closure_config(const core::ConfigNode& section);

}  // namespace rmgs::loop
