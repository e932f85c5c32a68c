#include "frontend/lidar/plane_fit.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace rmgs::frontend {

void fit_plane(const VoxelPoint* pts, std::size_t n, double min_eigen_threshold, Plane* out) {
  Plane& pl = *out;
  pl.num_points = static_cast<int>(n);
  pl.is_plane = false;
  pl.cov.setZero();
  if (n == 0) return;
  const double inv_n = 1.0 / static_cast<double>(n);
  core::Vec3 q = core::Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i)
    q += pts[i].p;
  q *= inv_n;
  pl.centre = q;
  if (n < 3) return;
  core::Mat3 C = core::Mat3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const core::Vec3 e = pts[i].p - q;
    C.noalias() += e * e.transpose();
  }
  C *= inv_n;
  const Eigen::SelfAdjointEigenSolver<core::Mat3> es(C);  // ascending eigenvalues
  const core::Vec3 lam = es.eigenvalues();
  const core::Mat3 V = es.eigenvectors();
  const core::Vec3 nrm = V.col(0);
  pl.normal = nrm;
  pl.d = -nrm.dot(q);
  pl.min_eigen = lam(0);
  pl.mid_eigen = lam(1);
  pl.max_eigen = lam(2);
  pl.radius = std::sqrt(std::max(lam(2), 0.0));
  const double gap1 = lam(0) - lam(1), gap2 = lam(0) - lam(2);  // λ_k − λ_m, both ≤ 0
  if (!(lam(0) < min_eigen_threshold) || -gap1 <= 1e-12) return;
  pl.is_plane = true;

  // Σ_i J_i Σ_i J_iᵀ with J_i = [V F_i; I/N]; rows 1, 2 of F_i are f_m = (p_i − q)ᵀ M_m with
  // M_m = (v_k v_mᵀ + v_m v_kᵀ) / (N (λ_k − λ_m)); row 0 is zero.
  const core::Mat3 M1 = (nrm * V.col(1).transpose() + V.col(1) * nrm.transpose()) * (inv_n / gap1);
  const core::Mat3 M2 = (nrm * V.col(2).transpose() + V.col(2) * nrm.transpose()) * (inv_n / gap2);
  Eigen::Matrix<double, 6, 3> J;
  J.bottomRows<3>() = inv_n * core::Mat3::Identity();
  for (std::size_t i = 0; i < n; ++i) {
    const core::Vec3 e = pts[i].p - q;
    // V F_i = v_1 f_1 + v_2 f_2 (3×3)
    J.topRows<3>().noalias() = V.col(1) * (M1 * e).transpose() + V.col(2) * (M2 * e).transpose();
    pl.cov.noalias() += J * pts[i].cov * J.transpose();
  }
}

bool match_plane(const Plane& plane, const core::Vec3& p, const core::Mat3& cov_p, double sigma_num,
                 double min_probability, PlaneMatch* out) {
  const core::Vec3& n = plane.normal;
  const double r = n.dot(p) + plane.d;
  const core::Vec3 pq = p - plane.centre;
  const double in_plane2 = pq.squaredNorm() - r * r;
  if (in_plane2 > 9.0 * plane.radius * plane.radius) return false;
  Eigen::Matrix<double, 1, 6> J;
  J.head<3>() = pq.transpose();
  J.tail<3>() = -n.transpose();
  const double sigma_plane = J * plane.cov * J.transpose();
  const double sigma_l = sigma_plane + n.dot(cov_p * n);
  if (!(sigma_l > 0) || std::abs(r) >= sigma_num * std::sqrt(sigma_l)) return false;
  const double prob = std::exp(-0.5 * r * r / sigma_l) / std::sqrt(sigma_l);
  if (!(prob > min_probability)) return false;
  out->normal = n;
  out->centre = plane.centre;
  out->d = plane.d;
  out->residual = r;
  out->sigma_plane = sigma_plane;
  out->sigma_l = sigma_l;
  out->probability = prob;
  out->plane_cov = plane.cov;
  return true;
}

}  // namespace rmgs::frontend
