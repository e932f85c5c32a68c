#include "frontend/visual/patch_equations.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

namespace rmgs::frontend {
namespace {

// M = Pᵀ L D Lᵀ P: rows √D_j (LᵀP)_j with residuals (L⁻¹ P b)_j / √D_j reproduce M and b
// exactly (b lies in M's range). Columns 0, 1 act through J; column 2 (N = 3) is exposure.
template <int N>
int add_rows(const Eigen::Matrix<double, N, N>& M, const Eigen::Matrix<double, N, 1>& b,
             const Mat26& J, const Mat27* J_calib, NormalEquations* eq, double* added_sq) {
  using MatN = Eigen::Matrix<double, N, N>;
  using VecN = Eigen::Matrix<double, N, 1>;
  const Eigen::LDLT<MatN> ldlt(M);
  const MatN P = ldlt.transpositionsP() * MatN::Identity();
  const MatN L = ldlt.matrixL();
  const VecN D = ldlt.vectorD();
  const MatN LtP = L.transpose() * P;
  const VecN z = L.template triangularView<Eigen::UnitLower>().solve(P * b);
  const double dmax = std::max(D.maxCoeff(), 0.0);
  int added = 0;
  for (int j = 0; j < N; ++j) {
    if (!(D(j) > 1e-12 * dmax) || !(D(j) > 0)) continue;
    const double sd = std::sqrt(D(j));
    const PoseRow h = sd * (LtP(j, 0) * J.row(0) + LtP(j, 1) * J.row(1));
    const double r = z(j) / sd;
    const double h_expo = N == 3 ? sd * LtP(j, N - 1) : 0.0;
    if (J_calib)
      eq->add(h, r, 1.0, h_expo, sd * (LtP(j, 0) * J_calib->row(0) + LtP(j, 1) * J_calib->row(1)));
    else
      eq->add(h, r, 1.0, h_expo);
    *added_sq += r * r;
    ++added;
  }
  return added;
}

}  // namespace

int add_patch_rows(const PatchSystem& s, const Mat26& J, bool with_exposure, NormalEquations* eq,
                   const Mat27* J_calib) {
  if (s.pixels == 0) return 0;
  double added_sq = 0;
  int added = 0;
  if (with_exposure) {
    Eigen::Matrix3d M;
    M << s.m00, s.m01, s.m02,  //
        s.m01, s.m11, s.m12,   //
        s.m02, s.m12, s.m22;
    added = add_rows<3>(M, Eigen::Vector3d(s.b0, s.b1, s.b2), J, J_calib, eq, &added_sq);
  } else {
    Eigen::Matrix2d M;
    M << s.m00, s.m01, s.m01, s.m11;
    added = add_rows<2>(M, Eigen::Vector2d(s.b0, s.b1), J, J_calib, eq, &added_sq);
  }
  eq->rows += static_cast<std::size_t>(s.pixels - added);
  eq->weighted_sq += s.wrr - added_sq;
  return added;
}

}  // namespace rmgs::frontend
