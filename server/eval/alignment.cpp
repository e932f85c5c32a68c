#include "eval/alignment.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "core/error.hpp"

namespace rmgs::eval {

std::string to_string(AlignmentMode mode) {
  switch (mode) {
    case AlignmentMode::kNone:
      return "none";
    case AlignmentMode::kSE3:
      return "se3";
    case AlignmentMode::kSim3:
      return "sim3";
  }
  return "?";
}

AlignmentMode parse_alignment_mode(const std::string& text) {
  if (text == "none") return AlignmentMode::kNone;
  if (text == "se3") return AlignmentMode::kSE3;
  if (text == "sim3") return AlignmentMode::kSim3;
  throw std::invalid_argument("alignment must be none, se3 or sim3, not '" + text + "'");
}

core::SE3 Sim3::apply(const core::SE3& T_est) const {
  return core::SE3(rotation * T_est.rotation(), *this * T_est.translation());
}

AlignmentResult umeyama_alignment(const std::vector<core::Vec3>& gt,
                                  const std::vector<core::Vec3>& est, AlignmentMode mode) {
  if (gt.size() != est.size())
    throw std::invalid_argument("umeyama_alignment: " + std::to_string(gt.size()) +
                                " gt positions but " + std::to_string(est.size()) +
                                " estimated ones");
  AlignmentResult out;
  if (mode == AlignmentMode::kNone) return out;
  const std::size_t n = gt.size();
  if (n < 3)
    throw core::InputError("degenerate alignment: " + std::to_string(n) +
                           " pose pairs, at least 3 are needed for " + to_string(mode));

  core::Vec3 mu_gt = core::Vec3::Zero(), mu_est = core::Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    mu_gt += gt[i];
    mu_est += est[i];
  }
  mu_gt /= static_cast<double>(n);
  mu_est /= static_cast<double>(n);

  core::Mat3 cross = core::Mat3::Zero();    // (1/n) sum (gt - mu_gt)(est - mu_est)^T
  core::Mat3 est_cov = core::Mat3::Zero();  // (1/n) sum (est - mu_est)(est - mu_est)^T
  for (std::size_t i = 0; i < n; ++i) {
    const core::Vec3 dg = gt[i] - mu_gt;
    const core::Vec3 de = est[i] - mu_est;
    cross += dg * de.transpose();
    est_cov += de * de.transpose();
  }
  cross /= static_cast<double>(n);
  est_cov /= static_cast<double>(n);
  const double est_var = est_cov.trace();  // mean squared distance to the centroid, m²
  if (!(est_var > 1e-6)) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "degenerate alignment: the %zu estimated positions lie within %.2g m of "
                  "one point, so no rotation can be fitted",
                  n, std::sqrt(std::max(est_var, 0.0)));
    throw core::InputError(buf);
  }

  const Eigen::JacobiSVD<core::Mat3> svd(cross, Eigen::ComputeFullU | Eigen::ComputeFullV);
  core::Vec3 sign = core::Vec3::Ones();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) sign.z() = -1;  // no mirror
  const core::Mat3 R = svd.matrixU() * sign.asDiagonal() * svd.matrixV().transpose();

  double scale = 1.0;
  if (mode == AlignmentMode::kSim3) {
    scale = svd.singularValues().dot(sign) / est_var;
    if (!(scale > 1e-9) || !std::isfinite(scale))
      throw core::InputError("degenerate alignment: sim3 scale " + std::to_string(scale) +
                             " is not positive (estimate and ground truth do not correspond)");
  }
  out.S_gt_est.rotation = core::SO3::from_matrix(R);
  out.S_gt_est.scale = scale;
  out.S_gt_est.translation = mu_gt - scale * (out.S_gt_est.rotation * mu_est);

  // Collinear estimate: the second principal spread is negligible against the first.
  const Eigen::SelfAdjointEigenSolver<core::Mat3> eig(est_cov, Eigen::EigenvaluesOnly);
  out.rotation_ambiguous = eig.eigenvalues()(1) < 1e-8 * eig.eigenvalues()(2);
  return out;
}

}  // namespace rmgs::eval
