#include "loop/loop_closure_config.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rmgs::loop {

void LoopClosureConfig::check() const {
  const auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v))
      throw std::invalid_argument(std::string("loop: ") + name + " must be positive");
  };
  positive(candidate_radius_m, "candidate_radius_m");
  positive(stored_candidate_radius_m, "stored_candidate_radius_m");
  positive(target_max_distance_m, "target_max_distance_m");
  positive(voxel_m, "voxel_m");
  positive(coarse_max_correspondence_m, "coarse_max_correspondence_m");
  positive(max_correction_m, "max_correction_m");
  positive(max_correction_deg, "max_correction_deg");
  positive(loop_information_scale, "loop_information_scale");
  positive(odometry_min_sigma_m, "odometry_min_sigma_m");
  positive(odometry_min_sigma_deg, "odometry_min_sigma_deg");
  if (covariance_neighbors != 0 && covariance_neighbors < 3)
    throw std::invalid_argument("loop: covariance_neighbors must be 0 or at least 3");
  if (skip_recent < 0 || max_attempts < 1 || loopframes_between_loops < 0 ||
      target_segments_around < 0 || min_time_gap_s < 0 || max_correction_drift_ratio < 0 ||
      min_correction_m < 0 || min_correction_deg < 0 || min_loop_correction_m < 0 ||
      min_loop_correction_deg < 0)
    throw std::invalid_argument("loop: counts, gaps and ratios must not be negative");
  gicp.validate();
  acceptance.validate();
  graph.validate();
  solve.validate();
}

LoopClosureConfig parse_loop_closure_config(const core::ConfigNode& s) {
  LoopClosureConfig c;
  c.enabled = s.get_or<bool>("enabled", c.enabled);
  c.in_session_loops = s.get_or<bool>("in_session_loops", c.in_session_loops);
  c.candidate_radius_m =
      s.get_in_range<double>("candidate_radius_m", c.candidate_radius_m, 0.1, 1e4);
  c.skip_recent = s.get_in_range<int>("skip_recent", c.skip_recent, 0, 100000);
  c.min_time_gap_s = s.get_in_range<double>("min_time_gap_s", c.min_time_gap_s, 0.0, 1e6);
  c.max_attempts = s.get_in_range<int>("max_attempts", c.max_attempts, 1, 100);
  c.loopframes_between_loops =
      s.get_in_range<int>("loopframes_between_loops", c.loopframes_between_loops, 0, 100000);
  c.stored_candidate_radius_m =
      s.get_in_range<double>("stored_candidate_radius_m", c.stored_candidate_radius_m, 0.1, 1e4);
  c.target_segments_around =
      s.get_in_range<int>("target_segments_around", c.target_segments_around, 0, 100);
  c.target_max_distance_m =
      s.get_in_range<double>("target_max_distance_m", c.target_max_distance_m, 1.0, 1e4);
  c.voxel_m = s.get_in_range<double>("voxel_m", c.voxel_m, 0.01, 10.0);
  c.covariance_neighbors =
      s.get_in_range<int>("covariance_neighbors", c.covariance_neighbors, 0, 1000);
  c.coarse_max_correspondence_m = s.get_in_range<double>("coarse_max_correspondence_m",
                                                         c.coarse_max_correspondence_m, 0.05, 50.0);
  c.gicp.max_correspondence_m =
      s.get_in_range<double>("fine_max_correspondence_m", c.gicp.max_correspondence_m, 0.05, 50.0);
  c.gicp.max_iterations = s.get_in_range<int>("max_iterations", c.gicp.max_iterations, 1, 10000);
  c.acceptance.min_inlier_ratio =
      s.get_in_range<double>("min_inlier_ratio", c.acceptance.min_inlier_ratio, 0.0, 1.0);
  c.acceptance.max_rmse_m =
      s.get_in_range<double>("max_rmse_m", c.acceptance.max_rmse_m, 0.001, 10.0);
  c.max_correction_m = s.get_in_range<double>("max_correction_m", c.max_correction_m, 0.01, 1e4);
  c.max_correction_drift_ratio =
      s.get_in_range<double>("max_correction_drift_ratio", c.max_correction_drift_ratio, 0.0, 1.0);
  c.max_correction_deg =
      s.get_in_range<double>("max_correction_deg", c.max_correction_deg, 0.01, 180.0);
  c.min_loop_correction_m =
      s.get_in_range<double>("min_loop_correction_m", c.min_loop_correction_m, 0.0, 100.0);
  c.min_loop_correction_deg =
      s.get_in_range<double>("min_loop_correction_deg", c.min_loop_correction_deg, 0.0, 90.0);
  c.loop_information_scale =
      s.get_in_range<double>("loop_information_scale", c.loop_information_scale, 1e-9, 1e9);
  c.odometry_min_sigma_m =
      s.get_in_range<double>("odometry_min_sigma_m", c.odometry_min_sigma_m, 1e-6, 100.0);
  c.odometry_min_sigma_deg =
      s.get_in_range<double>("odometry_min_sigma_deg", c.odometry_min_sigma_deg, 1e-6, 90.0);
  c.graph.loop_loss_scale =
      s.get_in_range<double>("loop_loss_scale", c.graph.loop_loss_scale, 0.01, 1e6);
  c.solve.max_iterations =
      s.get_in_range<int>("graph_max_iterations", c.solve.max_iterations, 1, 10000);
  s.check_no_unknown_keys();
  try {
    c.check();
  } catch (const std::invalid_argument& e) {
    s.fail("", e.what());
  }
  return c;
}

}  // namespace rmgs::loop
