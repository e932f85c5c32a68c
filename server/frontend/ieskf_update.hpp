// The iterated error-state update shared by the LiDAR and the visual updates (FAST-LIO /
// FAST-LIVO2 IESKF), in information form: at iterate x_k with δ_k = x_k ⊟ x_0, each
// measurement row contributes w (h Δ − r)² with r = z − h(x_k), and the step Δ minimizes
//   Σ w (h Δ − r)² + (δ_k + Δ)ᵀ P₀⁻¹ (δ_k + Δ)
// (a Gauss-Newton step of the MAP cost); x_{k+1} = x_k ⊞ Δ. After the last iteration the
// posterior covariance is (Σ w hᵀh + P₀⁻¹)⁻¹. The boxminus Jacobian at δ_k is taken as the
// identity, as in FAST-LIVO2 (δ_k stays small within one update).
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "frontend/state.hpp"

namespace rmgs::frontend {

using PoseRow = Eigen::Matrix<double, 1, 6>;         // ∂h/∂[δθ, δp]
using CalibRow = Eigen::Matrix<double, 1, kCamDim>;  // ∂h/∂[δφc, δtc, δdt]

// Σ w hᵀh and Σ w hᵀr over one iterate's measurement rows. Rows act on the pose (δθ, δp)
// and optionally the inverse exposure δτ and the camera calibration (the visual update).
struct NormalEquations {
  StateCov A = StateCov::Zero();
  StateVec b = StateVec::Zero();
  std::size_t rows = 0;
  double weighted_sq = 0;  // Σ w r², the weighted residual at the iterate

  // A row h = [h_pose, 0…, h_expo] with residual r and weight w (1/variance).
  void add(const PoseRow& h_pose, double r, double w, double h_expo = 0);
  // A row that also acts on the camera calibration: h = [h_pose, 0…, h_expo, h_calib].
  void add(const PoseRow& h_pose, double r, double w, double h_expo, const CalibRow& h_calib);
  // A LiDAR row that also acts on the LiDAR–IMU extrinsic: h = [h_pose, 0…, h_ext at kLidRot].
  void add_with_extrinsic(const PoseRow& h_pose, const PoseRow& h_ext, double r, double w);
  void clear() { *this = NormalEquations(); }
};

struct IeskfStep {
  NavState x;           // x_{k+1}
  double step_rot = 0;  // |Δθ|, rad
  double step_pos = 0;  // |Δp|, m
  bool ok = true;       // false: the system was not positive definite (x unchanged)
};

// P0⁻¹, the prior's information.
StateCov prior_information(const Belief& prior);

// One Gauss-Newton iteration from iterate x_k (prior x0, P0).
IeskfStep ieskf_iterate(const Belief& prior, const NavState& x_k, const NormalEquations& eq);
// The same with P0⁻¹ given (prior_information), for callers that iterate on one prior.
IeskfStep ieskf_iterate(const Belief& prior, const StateCov& P0inv, const NavState& x_k,
                        const NormalEquations& eq);

// The posterior covariance with the rows of the final iterate, symmetrized.
StateCov ieskf_posterior(const Belief& prior, const NormalEquations& eq);

}  // namespace rmgs::frontend
