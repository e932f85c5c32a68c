// Plane fitting and its 6×6 (normal, centre) covariance against Monte-Carlo; the association
// test of a point against a plane.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>
#include <vector>

#include "frontend/lidar/plane_fit.hpp"
#include "frontend/lidar/point_covariance.hpp"

using namespace rmgs;
using namespace rmgs::frontend;
using core::Mat3;
using core::Mat6;
using core::Vec3;
using Vec6 = Eigen::Matrix<double, 6, 1>;

namespace {

// n points uniformly in a side×side square of the plane through c with unit normal nrm.
std::vector<Vec3> square_on_plane(const Vec3& c, const Vec3& nrm, double side, int n,
                                  std::mt19937_64& rng) {
  const Vec3 a = std::abs(nrm.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 u = nrm.cross(a).normalized(), v = nrm.cross(u);
  std::uniform_real_distribution<double> U(-0.5 * side, 0.5 * side);
  std::vector<Vec3> out;
  for (int i = 0; i < n; ++i)
    out.push_back(c + U(rng) * u + U(rng) * v);
  return out;
}

double block_rel_err(const Mat6& emp, const Mat6& an, int r) {
  return (emp.block<3, 3>(r, r) - an.block<3, 3>(r, r)).norm() / an.block<3, 3>(r, r).norm();
}

}  // namespace

TEST(PlaneFit, RecoversNormalCentreAndOffsetOfANoisyPlane) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 0.005);
  const Vec3 n0 = Vec3(0.3, -0.5, 0.8).normalized();
  const Vec3 c0(2.0, -1.0, 0.5);
  std::vector<VoxelPoint> pts;
  for (const Vec3& p : square_on_plane(c0, n0, 0.4, 300, rng))
    pts.push_back({p + Vec3(g(rng), g(rng), g(rng)), 2.5e-5 * Mat3::Identity()});
  Plane pl;
  fit_plane(pts.data(), pts.size(), 0.0025, &pl);
  ASSERT_TRUE(pl.is_plane);
  EXPECT_GT(std::abs(pl.normal.dot(n0)), 0.999);
  EXPECT_NEAR(pl.normal.norm(), 1.0, 1e-12);
  EXPECT_LT((pl.centre - c0).norm(), 0.015);  // in-plane spread of the centroid: 0.4/√(12·300)
  EXPECT_NEAR(std::abs(n0.dot(pl.centre - c0)), 0.0, 0.002);
  EXPECT_NEAR(pl.normal.dot(pl.centre) + pl.d, 0.0, 1e-12);
  EXPECT_NEAR(pl.min_eigen, 2.5e-5, 0.6e-5);         // the noise variance along the normal
  EXPECT_NEAR(pl.max_eigen, 0.4 * 0.4 / 12, 0.003);  // uniform on a 0.4 m side
  EXPECT_NEAR(pl.radius, std::sqrt(pl.max_eigen), 1e-15);
  EXPECT_EQ(pl.num_points, 300);
}

TEST(PlaneFit, AVolumeOfPointsIsNotAPlane) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> U(0.0, 0.5);
  std::vector<VoxelPoint> pts;
  for (int i = 0; i < 100; ++i)
    pts.push_back({Vec3(U(rng), U(rng), U(rng)), 1e-4 * Mat3::Identity()});
  Plane pl;
  fit_plane(pts.data(), pts.size(), 0.0025, &pl);
  EXPECT_FALSE(pl.is_plane);
  EXPECT_GT(pl.min_eigen, 0.0025);
  // Two points: never a plane.
  fit_plane(pts.data(), 2, 0.0025, &pl);
  EXPECT_FALSE(pl.is_plane);
}

TEST(PlaneFit, CovarianceOfNormalAndCentreMatchesMonteCarlo) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  const Vec3 n0 = Vec3(0.1, 0.2, 1.0).normalized();
  const Vec3 c0(4.0, 1.0, -1.2);
  const Vec3 sensor(0.0, 0.0, 0.5);    // covariances of a LiDAR at this position
  const LidarNoise noise{0.02, 0.05};  // Avia: range-dominated, anisotropic Σ_i
  std::vector<VoxelPoint> truth;
  std::vector<Mat3> chol;
  for (const Vec3& p : square_on_plane(c0, n0, 1.0, 30, rng)) {
    const Mat3 S = lidar_point_covariance(p - sensor, noise);
    truth.push_back({p, S});
    chol.push_back(S.llt().matrixL());
  }
  Plane ref;
  fit_plane(truth.data(), truth.size(), 0.0025, &ref);
  ASSERT_TRUE(ref.is_plane);

  constexpr int kTrials = 4000;
  std::vector<Vec6> xs;
  std::vector<VoxelPoint> noisy = truth;
  Plane pl;
  for (int t = 0; t < kTrials; ++t) {
    for (std::size_t i = 0; i < truth.size(); ++i)
      noisy[i].p = truth[i].p + chol[i] * Vec3(g(rng), g(rng), g(rng));
    fit_plane(noisy.data(), noisy.size(), 0.0025, &pl);
    Vec6 x;
    x << (pl.normal.dot(ref.normal) < 0 ? -pl.normal : pl.normal), pl.centre;  // n's sign
    xs.push_back(x);
  }
  Vec6 mean = Vec6::Zero();
  for (const auto& x : xs)
    mean += x;
  mean /= kTrials;
  Mat6 emp = Mat6::Zero();
  for (const auto& x : xs)
    emp += (x - mean) * (x - mean).transpose();
  emp /= kTrials - 1;

  // Sampling error of a covariance from 4000 draws is about √(2/4000) ≈ 2%.
  EXPECT_LT(block_rel_err(emp, ref.cov, 0), 0.08) << emp << "\nvs\n" << ref.cov;
  EXPECT_LT(block_rel_err(emp, ref.cov, 3), 0.08) << emp << "\nvs\n" << ref.cov;
  const Mat3 cross_an = ref.cov.block<3, 3>(0, 3), cross_emp = emp.block<3, 3>(0, 3);
  const double scale =
      std::sqrt(ref.cov.block<3, 3>(0, 0).norm() * ref.cov.block<3, 3>(3, 3).norm());
  EXPECT_LT((cross_emp - cross_an).norm() / scale, 0.08);
  // The normal's covariance is rank 2: no variance along the normal itself.
  const Mat3 cov_n = ref.cov.topLeftCorner<3, 3>();
  const Mat3 emp_n = emp.topLeftCorner<3, 3>();
  EXPECT_LT(ref.normal.dot(cov_n * ref.normal), 1e-9 * cov_n.trace());
  // Sanity of the test: a covariance ignoring the per-point Σ_i (isotropic instead) is off.
  std::vector<VoxelPoint> iso = truth;
  for (auto& p : iso)
    p.cov = (p.cov.trace() / 3.0) * Mat3::Identity();
  Plane wrong;
  fit_plane(iso.data(), iso.size(), 0.0025, &wrong);
  const Mat3 wrong_n = wrong.cov.topLeftCorner<3, 3>();
  EXPECT_GT((wrong_n - emp_n).norm() / emp_n.norm(), 0.3);
}

TEST(PlaneMatchTest, PointsOnThePlaneMatchAndFarPointsDoNot) {
  std::mt19937_64 rng(6);
  std::normal_distribution<double> g(0.0, 0.003);
  const Vec3 n0 = Vec3::UnitZ();
  std::vector<VoxelPoint> pts;
  for (const Vec3& p : square_on_plane(Vec3(0.25, 0.25, 0.1), n0, 0.5, 50, rng))
    pts.push_back({p + Vec3(0, 0, g(rng)), 1e-5 * Mat3::Identity()});
  Plane pl;
  fit_plane(pts.data(), pts.size(), 0.0025, &pl);
  ASSERT_TRUE(pl.is_plane);
  const Mat3 cov_p = 1e-4 * Mat3::Identity();
  PlaneMatch m;
  ASSERT_TRUE(match_plane(pl, Vec3(0.3, 0.2, 0.102), cov_p, 3.0, 0.0, &m));
  EXPECT_LT(std::abs(m.residual), 0.01);
  EXPECT_NEAR(m.residual, m.normal.dot(Vec3(0.3, 0.2, 0.102)) + m.d, 1e-15);
  EXPECT_GT(m.sigma_plane, 0.0);
  EXPECT_NEAR(m.sigma_l, m.sigma_plane + 1e-4, 1e-12);
  EXPECT_GT(m.probability, 0.0);
  EXPECT_EQ(m.plane_cov, pl.cov);
  // 1 m above, and 0.2 m above (both beyond 3σ ≈ 3 cm).
  EXPECT_FALSE(match_plane(pl, Vec3(0.3, 0.2, 1.1), cov_p, 3.0, 0.0, &m));
  EXPECT_FALSE(match_plane(pl, Vec3(0.3, 0.2, 0.3), cov_p, 3.0, 0.0, &m));
  // In the plane but far beyond 3·radius of its centre.
  EXPECT_FALSE(match_plane(pl, Vec3(3.0, 0.2, 0.1), cov_p, 3.0, 0.0, &m));
  // A large point covariance widens the gate: 0.2 m passes with σ = 0.1 m.
  EXPECT_TRUE(match_plane(pl, Vec3(0.3, 0.2, 0.3), 1e-2 * Mat3::Identity(), 3.0, 0.0, &m));
  // Not better than the given probability: rejected, out untouched.
  PlaneMatch keep;
  keep.probability = 1e9;
  EXPECT_FALSE(match_plane(pl, Vec3(0.3, 0.2, 0.102), cov_p, 3.0, keep.probability, &keep));
  EXPECT_EQ(keep.probability, 1e9);
}
