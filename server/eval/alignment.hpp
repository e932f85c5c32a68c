// Umeyama alignment of an estimated trajectory to ground truth (S. Umeyama, "Least-squares
// estimation of transformation parameters between two point patterns", PAMI 1991).
#pragma once

#include <string>
#include <vector>

#include "core/se3.hpp"

namespace rmgs::eval {

enum class AlignmentMode {
  kNone,  // identity: the estimate is already in the ground-truth world frame
  kSE3,   // rotation + translation (the estimate's world frame is arbitrary)
  kSim3,  // rotation + translation + scale (monocular-style, scale unobservable)
};

// "none", "se3", "sim3".
std::string to_string(AlignmentMode mode);
// Inverse of to_string; throws std::invalid_argument for anything else.
AlignmentMode parse_alignment_mode(const std::string& text);

// A similarity transform S_gt_est: p_gt = scale * (R * p_est) + t.
struct Sim3 {
  core::SO3 rotation;
  core::Vec3 translation = core::Vec3::Zero();
  double scale = 1.0;

  core::Vec3 operator*(const core::Vec3& p) const { return scale * (rotation * p) + translation; }
  // The pose T_est (a T_world_body in the estimate's world) expressed in the gt world:
  // rotation R * R_est, position S * t_est. The body frame is not rescaled.
  core::SE3 apply(const core::SE3& T_est) const;
};

struct AlignmentResult {
  Sim3 S_gt_est;
  // The estimate positions are (nearly) collinear, so the rotation about their line is
  // not determined; positions after alignment are still optimal, rotation errors are not
  // meaningful.
  bool rotation_ambiguous = false;
};

// Finds S minimizing sum_i |gt_i - S * est_i|^2 with scale fixed to 1 for kSE3 and S the
// identity for kNone. gt and est are corresponding positions in metres. Throws
// std::invalid_argument when the sizes differ, core::InputError when the alignment is
// degenerate: fewer than 3 points (kSE3, kSim3), the estimated positions all at one point
// (spread below 1 mm), or a non-positive scale (kSim3).
AlignmentResult umeyama_alignment(const std::vector<core::Vec3>& gt,
                                  const std::vector<core::Vec3>& est, AlignmentMode mode);

}  // namespace rmgs::eval
