#include "frontend/ieskf_update.hpp"

#include <Eigen/Cholesky>

namespace rmgs::frontend {

void NormalEquations::add(const PoseRow& h, double r, double w, double h_expo) {
  A.topLeftCorner<6, 6>().noalias() += w * h.transpose() * h;
  b.head<6>() += (w * r) * h.transpose();
  if (h_expo != 0) {
    A.block<6, 1>(0, kExpo) += (w * h_expo) * h.transpose();
    A.block<1, 6>(kExpo, 0) += (w * h_expo) * h;
    A(kExpo, kExpo) += w * h_expo * h_expo;
    b(kExpo) += w * h_expo * r;
  }
  weighted_sq += w * r * r;
  ++rows;
}

void NormalEquations::add(const PoseRow& h, double r, double w, double h_expo,
                          const CalibRow& h_calib) {
  // The exposure and the calibration are adjacent (kExpo, then kCamRot…): one tail block.
  static_assert(kCamRot == kExpo + 1 && kCamRot + kCamDim == kLidRot);
  constexpr int kTail = kCamDim + 1;
  Eigen::Matrix<double, 1, kTail> tail;
  tail << h_expo, h_calib;
  A.topLeftCorner<6, 6>().noalias() += w * h.transpose() * h;
  A.block<6, kTail>(0, kExpo).noalias() += w * h.transpose() * tail;
  A.block<kTail, 6>(kExpo, 0).noalias() += w * tail.transpose() * h;
  A.block<kTail, kTail>(kExpo, kExpo).noalias() += w * tail.transpose() * tail;
  b.head<6>() += (w * r) * h.transpose();
  b.segment<kTail>(kExpo) += (w * r) * tail.transpose();
  weighted_sq += w * r * r;
  ++rows;
}

void NormalEquations::add_with_extrinsic(const PoseRow& h, const PoseRow& h_ext, double r,
                                         double w) {
  A.topLeftCorner<6, 6>().noalias() += w * h.transpose() * h;
  A.block<6, 6>(0, kLidRot).noalias() += w * h.transpose() * h_ext;
  A.block<6, 6>(kLidRot, 0).noalias() += w * h_ext.transpose() * h;
  A.block<6, 6>(kLidRot, kLidRot).noalias() += w * h_ext.transpose() * h_ext;
  b.head<6>() += (w * r) * h.transpose();
  b.segment<6>(kLidRot) += (w * r) * h_ext.transpose();
  weighted_sq += w * r * r;
  ++rows;
}

StateCov prior_information(const Belief& prior) {
  return prior.P.ldlt().solve(StateCov::Identity());
}

IeskfStep ieskf_iterate(const Belief& prior, const NavState& x_k, const NormalEquations& eq) {
  return ieskf_iterate(prior, prior_information(prior), x_k, eq);
}

IeskfStep ieskf_iterate(const Belief& prior, const StateCov& P0inv, const NavState& x_k,
                        const NormalEquations& eq) {
  IeskfStep s;
  s.x = x_k;
  const StateVec delta_k = x_k.boxminus(prior.x);
  const StateCov H = eq.A + P0inv;
  const Eigen::LDLT<StateCov> ldlt(H);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) {
    s.ok = false;
    return s;
  }
  const StateVec step = ldlt.solve(eq.b - P0inv * delta_k);
  if (!step.allFinite()) {
    s.ok = false;
    return s;
  }
  s.x = x_k.boxplus(step);
  s.step_rot = step.segment<3>(kRot).norm();
  s.step_pos = step.segment<3>(kPos).norm();
  return s;
}

StateCov ieskf_posterior(const Belief& prior, const NormalEquations& eq) {
  const StateCov info = eq.A + prior_information(prior);
  StateCov P = info.ldlt().solve(StateCov::Identity());
  return 0.5 * (P + P.transpose());
}

}  // namespace rmgs::frontend
