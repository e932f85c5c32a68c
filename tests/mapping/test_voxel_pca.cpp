#include "mapping/voxel_pca.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "core/error.hpp"

namespace rmgs::mapping {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using map::WorldPoint;

WorldPoint make_point(const Vec3& p, const Mat3& cov) {
  WorldPoint w;
  w.p = p;
  w.cov = cov;
  return w;
}

// A random SPD covariance with per-axis std in [lo, hi] along a random frame.
Mat3 random_cov(std::mt19937& rng, double lo, double hi) {
  std::uniform_real_distribution<double> s(lo, hi);
  std::normal_distribution<double> g;
  const Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  const Mat3 R = q.normalized().toRotationMatrix();
  const Vec3 d(s(rng), s(rng), s(rng));
  return R * d.cwiseAbs2().asDiagonal() * R.transpose();
}

// A tilted plane patch inside the root voxel [0, 0.5)³ with a few mm of fixed scatter.
std::vector<WorldPoint> tilted_plane(std::mt19937& rng, int n, double cov_lo, double cov_hi) {
  std::uniform_real_distribution<double> u(0.1, 0.4), off(-0.003, 0.003);
  std::vector<WorldPoint> pts;
  for (int i = 0; i < n; ++i) {
    const double x = u(rng), y = u(rng);
    const Vec3 p(x, y, 0.25 + 0.3 * (x - 0.25) - 0.2 * (y - 0.25) + off(rng));
    pts.push_back(make_point(p, random_cov(rng, cov_lo, cov_hi)));
  }
  return pts;
}

// A thin slanted line through the voxel centre, about 1.5 cm thick.
std::vector<WorldPoint> thin_line(std::mt19937& rng, int n, double cov_lo, double cov_hi) {
  const Vec3 d = Vec3(1.0, 0.5, 0.3).normalized();
  const Vec3 a = d.unitOrthogonal(), b = d.cross(a);
  std::uniform_real_distribution<double> t(-0.2, 0.2), off(-0.008, 0.008), off2(-0.004, 0.004);
  std::vector<WorldPoint> pts;
  for (int i = 0; i < n; ++i) {
    const Vec3 p = Vec3::Constant(0.25) + t(rng) * d + off(rng) * a + off2(rng) * b;
    pts.push_back(make_point(p, random_cov(rng, cov_lo, cov_hi)));
  }
  return pts;
}

VoxelPcaConfig single_voxel_config() {
  VoxelPcaConfig c;
  c.max_depth = 0;  // the whole cloud is one root voxel: Σg of exactly that point set
  return c;
}

struct McAgreement {
  double dir_rel = 0, mean_rel = 0, max_corr_dev = 0;
};

// Resamples every point from N(p_i, Σ_i), recomputes g, and compares the empirical
// covariance of g with Σg: relative Frobenius error of the direction and mean blocks, and the
// largest deviation after normalising both by sqrt(diag Σg) (covers the cross block).
McAgreement monte_carlo(const std::vector<WorldPoint>& pts, VoxelClass expect, int samples) {
  const VoxelPcaConfig cfg = single_voxel_config();
  const VoxelPcaResult nominal = compute_voxel_pca(pts, cfg);
  EXPECT_EQ(nominal.voxels.size(), 1u);
  const VoxelRecord& r0 = nominal.voxels.at(0);
  EXPECT_EQ(r0.cls, expect);
  std::vector<Mat3> L;
  for (const auto& w : pts)
    L.push_back(w.cov.llt().matrixL());
  std::mt19937 rng(99);
  std::normal_distribution<double> g;
  std::vector<WorldPoint> noisy = pts;
  Vec6 sum = Vec6::Zero();
  Mat6 sum2 = Mat6::Zero();
  for (int s = 0; s < samples; ++s) {
    for (std::size_t i = 0; i < pts.size(); ++i)
      noisy[i].p = pts[i].p + L[i] * Vec3(g(rng), g(rng), g(rng));
    const VoxelPcaResult r = compute_voxel_pca(noisy, cfg);
    Vec6 d = r.voxels.at(0).g;
    EXPECT_EQ(r.voxels.at(0).cls, expect);
    if (d.head<3>().dot(r0.g.head<3>()) < 0) d.head<3>() *= -1.0;  // eigenvector sign is free
    sum += d;
    sum2 += d * d.transpose();
  }
  const Vec6 mean = sum / samples;
  const Mat6 emp = (sum2 - samples * mean * mean.transpose()) / (samples - 1);
  const Mat6& sg = r0.sigma_g;
  McAgreement a;
  a.dir_rel = (emp.topLeftCorner<3, 3>() - sg.topLeftCorner<3, 3>()).norm() /
              sg.topLeftCorner<3, 3>().norm();
  a.mean_rel = (emp.bottomRightCorner<3, 3>() - sg.bottomRightCorner<3, 3>()).norm() /
               sg.bottomRightCorner<3, 3>().norm();
  const Vec6 isd = sg.diagonal().cwiseSqrt().cwiseInverse();
  a.max_corr_dev = (isd.asDiagonal() * (emp - sg) * isd.asDiagonal()).cwiseAbs().maxCoeff();
  return a;
}

TEST(VoxelPca, SigmaGMatchesMonteCarloPlanar) {
  std::mt19937 rng(1);
  const auto pts = tilted_plane(rng, 40, 0.002, 0.008);
  const McAgreement a = monte_carlo(pts, VoxelClass::kPlanar, 20000);
  std::printf("planar MC: direction block rel err %.4f, mean block %.4f, max normalised %.4f\n",
              a.dir_rel, a.mean_rel, a.max_corr_dev);
  EXPECT_LT(a.dir_rel, 0.05);
  EXPECT_LT(a.mean_rel, 0.05);
  EXPECT_LT(a.max_corr_dev, 0.05);
}

TEST(VoxelPca, SigmaGMatchesMonteCarloLinear) {
  std::mt19937 rng(2);
  const auto pts = thin_line(rng, 40, 0.002, 0.008);
  const McAgreement a = monte_carlo(pts, VoxelClass::kLinear, 20000);
  std::printf("linear MC: direction block rel err %.4f, mean block %.4f, max normalised %.4f\n",
              a.dir_rel, a.mean_rel, a.max_corr_dev);
  EXPECT_LT(a.dir_rel, 0.05);
  EXPECT_LT(a.mean_rel, 0.05);
  EXPECT_LT(a.max_corr_dev, 0.05);
}

TEST(VoxelPca, LinearDescriptorIsTheLineDirection) {
  // k = max for lines: g's direction is v_max (the line), not the ill-defined v_min.
  std::mt19937 rng(3);
  const auto pts = thin_line(rng, 40, 0.002, 0.008);
  const VoxelPcaResult r = compute_voxel_pca(pts, single_voxel_config());
  const VoxelRecord& v = r.voxels.at(0);
  EXPECT_NEAR(std::abs(v.g.head<3>().dot(Vec3(1.0, 0.5, 0.3).normalized())), 1.0, 1e-3);
  EXPECT_NEAR(v.g.head<3>().dot(v.eigenvectors.col(2)), 1.0, 1e-12);
  EXPECT_TRUE(v.g.tail<3>().isApprox(v.mu));
}

TEST(VoxelPca, ClassifiesPlaneLineBlob) {
  std::mt19937 rng(4);
  const VoxelPcaConfig cfg = single_voxel_config();
  const auto plane = compute_voxel_pca(tilted_plane(rng, 200, 0.001, 0.002), cfg);
  ASSERT_EQ(plane.voxels.size(), 1u);
  EXPECT_EQ(plane.voxels[0].cls, VoxelClass::kPlanar);
  EXPECT_EQ(plane.planar_points, 200u);
  EXPECT_EQ(plane.reliable_points, 200u);
  const Vec3 n = Vec3(-0.3, 0.2, 1.0).normalized();
  EXPECT_NEAR(std::abs(plane.voxels[0].g.head<3>().dot(n)), 1.0, 1e-3);

  const auto line = compute_voxel_pca(thin_line(rng, 200, 0.001, 0.002), cfg);
  ASSERT_EQ(line.voxels.size(), 1u);
  EXPECT_EQ(line.voxels[0].cls, VoxelClass::kLinear);
  EXPECT_EQ(line.linear_voxels, 1);
  EXPECT_EQ(line.reliable_points, 200u);

  std::uniform_real_distribution<double> u(0.05, 0.45);
  std::vector<WorldPoint> blob;
  for (int i = 0; i < 200; ++i)
    blob.push_back(make_point(Vec3(u(rng), u(rng), u(rng)), 1e-6 * Mat3::Identity()));
  const auto b = compute_voxel_pca(blob, cfg);
  ASSERT_EQ(b.voxels.size(), 1u);
  EXPECT_EQ(b.voxels[0].cls, VoxelClass::kUnreliable);
  EXPECT_EQ(b.unreliable_points, 200u);
  EXPECT_EQ(b.reliable_points, 0u);
  for (const auto& p : b.points)
    EXPECT_EQ(p.m, 0);
}

TEST(VoxelPca, RotationIsProperAndMatchesEigenvectors) {
  std::mt19937 rng(5);
  const auto r = compute_voxel_pca(tilted_plane(rng, 100, 0.001, 0.002), single_voxel_config());
  const VoxelRecord& v = r.voxels.at(0);
  for (const auto& p : r.points) {
    const Eigen::Quaterniond q(p.rotation_wxyz(0), p.rotation_wxyz(1), p.rotation_wxyz(2),
                               p.rotation_wxyz(3));
    EXPECT_NEAR(p.rotation_wxyz.norm(), 1.0, 1e-12);
    const Mat3 R = q.toRotationMatrix();
    EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
    for (int i = 0; i < 3; ++i) {
      // Column i is an eigenvector of C with eigenvalue λ_i (ascending).
      EXPECT_LT((v.cov * R.col(i) - v.eigenvalues(i) * R.col(i)).norm(), 1e-9);
      EXPECT_NEAR(std::abs(R.col(i).dot(v.eigenvectors.col(i))), 1.0, 1e-9);
    }
    EXPECT_LT(v.eigenvalues(0), v.eigenvalues(1));
    EXPECT_LT(v.eigenvalues(1), v.eigenvalues(2));
  }
}

TEST(VoxelPca, LogScalesAreLogSqrtEigenvaluesWithFloor) {
  // Noise-free axis-aligned square grid on z = 0.25: λ = (var x, var y, 0) exactly known.
  std::vector<WorldPoint> pts;
  const int k = 10;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j)
      pts.push_back(
          make_point(Vec3(0.05 + 0.04 * i, 0.05 + 0.02 * j, 0.25), 1e-6 * Mat3::Identity()));
  VoxelPcaConfig cfg = single_voxel_config();
  cfg.eigen_floor_m2 = 1e-8;
  const auto r = compute_voxel_pca(pts, cfg);
  const VoxelRecord& v = r.voxels.at(0);
  double var_x = 0, var_y = 0;
  for (int i = 0; i < k; ++i) {
    const double dx = 0.04 * (i - 4.5), dy = 0.02 * (i - 4.5);
    var_x += dx * dx / k;
    var_y += dy * dy / k;
  }
  EXPECT_NEAR(v.eigenvalues(1), var_y, 1e-12);
  EXPECT_NEAR(v.eigenvalues(2), var_x, 1e-12);
  for (const auto& p : r.points) {
    EXPECT_DOUBLE_EQ(p.log_scale(0), 0.5 * std::log(1e-8));  // λ_min = 0: the floor
    EXPECT_NEAR(p.log_scale(1), std::log(std::sqrt(var_y)), 1e-9);
    EXPECT_NEAR(p.log_scale(2), std::log(std::sqrt(var_x)), 1e-9);
  }
}

TEST(VoxelPca, ReliabilityFlipsWithPointNoise) {
  std::mt19937 rng(6);
  auto pts = tilted_plane(rng, 100, 0.001, 0.001);
  const VoxelPcaConfig cfg = single_voxel_config();
  for (auto& w : pts)
    w.cov = 1e-6 * Mat3::Identity();  // 1 mm
  const auto quiet = compute_voxel_pca(pts, cfg);
  EXPECT_TRUE(quiet.voxels.at(0).reliable);
  EXPECT_LT(quiet.voxels[0].direction_trace, cfg.reliability_max_trace);
  EXPECT_EQ(quiet.reliable_points, 100u);
  for (auto& w : pts)
    w.cov = 0.04 * Mat3::Identity();  // 20 cm, same points
  const auto noisy = compute_voxel_pca(pts, cfg);
  EXPECT_EQ(noisy.voxels.at(0).cls, VoxelClass::kPlanar);
  EXPECT_FALSE(noisy.voxels[0].reliable);
  EXPECT_GT(noisy.voxels[0].direction_trace, cfg.reliability_max_trace);
  // Σg is linear in the point covariances.
  EXPECT_NEAR(noisy.voxels[0].direction_trace / quiet.voxels[0].direction_trace, 0.04 / 1e-6,
              1e-3 * 4e4);
  EXPECT_EQ(noisy.reliable_points, 0u);
  for (const auto& p : noisy.points)
    EXPECT_EQ(p.m, 0);
}

// Two parallel planes z = 0.1 and z = 0.4 in the root voxel [0, 0.5)³.
std::vector<WorldPoint> two_planes() {
  std::vector<WorldPoint> pts;
  for (double z : {0.1, 0.4})
    for (int i = 0; i < 12; ++i)
      for (int j = 0; j < 12; ++j)
        pts.push_back(
            make_point(Vec3(0.02 + 0.04 * i, 0.02 + 0.04 * j, z), 1e-6 * Mat3::Identity()));
  return pts;
}

TEST(VoxelPca, OctreeSplitsAVoxelHoldingTwoPlanes) {
  const auto pts = two_planes();
  VoxelPcaConfig cfg;
  cfg.max_depth = 0;
  const auto flat = compute_voxel_pca(pts, cfg);
  ASSERT_EQ(flat.voxels.size(), 1u);
  EXPECT_EQ(flat.voxels[0].cls, VoxelClass::kUnreliable);

  cfg.max_depth = 2;
  const auto r = compute_voxel_pca(pts, cfg);
  ASSERT_EQ(r.voxels.size(), 8u);  // one child per (x, y) quadrant and plane
  for (const auto& v : r.voxels) {
    EXPECT_EQ(v.depth, 1);
    EXPECT_DOUBLE_EQ(v.size_m, 0.25);
    EXPECT_EQ(v.cls, VoxelClass::kPlanar);
    EXPECT_TRUE(v.reliable);
    EXPECT_NEAR(std::abs(v.g(2)), 1.0, 1e-9);
    EXPECT_EQ(v.num_points, 36);
  }
  EXPECT_EQ(r.planar_points, pts.size());
  EXPECT_EQ(r.reliable_points, pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const VoxelRecord& v = r.voxels.at(r.points[i].voxel);
    EXPECT_NEAR(v.mu.z(), pts[i].p.z(), 1e-12);  // each point's voxel holds only its plane
    EXPECT_LE((pts[i].p - v.centre).cwiseAbs().maxCoeff(), 0.5 * v.size_m);
  }
}

TEST(VoxelPca, PreservesInputOrderAndColour) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<WorldPoint> pts;
  for (int i = 0; i < 3000; ++i) {
    WorldPoint w = make_point(Vec3(u(rng), u(rng), 0.01 * u(rng)), 1e-6 * Mat3::Identity());
    w.rgb = {uint8_t(i % 251), uint8_t(i % 13), uint8_t(i % 7)};
    w.colored = i % 3 != 0;
    pts.push_back(w);
  }
  pts[17].p.x() = std::numeric_limits<double>::quiet_NaN();
  const auto r = compute_voxel_pca(pts, VoxelPcaConfig{});
  ASSERT_EQ(r.points.size(), pts.size());
  std::size_t in_voxels = 0;
  for (const auto& v : r.voxels)
    in_voxels += std::size_t(v.num_points);
  EXPECT_EQ(in_voxels, pts.size() - 1);
  EXPECT_EQ(r.planar_points + r.linear_points + r.unreliable_points, pts.size() - 1);
  EXPECT_EQ(r.points[17].voxel, -1);
  EXPECT_EQ(r.points[17].m, 0);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i == 17) continue;
    EXPECT_EQ(r.points[i].p, pts[i].p);
    EXPECT_EQ(r.points[i].rgb, pts[i].rgb);
    EXPECT_EQ(r.points[i].colored, pts[i].colored);
    const VoxelRecord& v = r.voxels.at(r.points[i].voxel);
    EXPECT_LE((pts[i].p - v.centre).cwiseAbs().maxCoeff(), 0.5 * v.size_m + 1e-12);
    EXPECT_EQ(r.points[i].m, v.reliable ? 1 : 0);
  }
  EXPECT_GT(r.reliable_points, pts.size() / 2);  // a 1 cm thick floor is mostly planar
}

TEST(VoxelPca, EmptyInput) {
  const auto r = compute_voxel_pca({}, VoxelPcaConfig{});
  EXPECT_TRUE(r.points.empty());
  EXPECT_TRUE(r.voxels.empty());
  EXPECT_EQ(r.planar_voxels + r.linear_voxels + r.unreliable_voxels, 0);
  EXPECT_EQ(r.reliable_points, 0u);
}

TEST(VoxelPca, ParsesConfigAndRejectsUnknownKeys) {
  const auto node = core::ConfigNode::from_string(
      "voxel_size_m: 0.25\nmax_depth: 3\nmin_points: 8\ntau_p_m2: 0.001\ntau_l: 20\n"
      "reliability_max_trace: 0.02\neigen_floor_m2: 1e-8\n",
      "<test>");
  const VoxelPcaConfig c = parse_voxel_pca_config(node);
  EXPECT_DOUBLE_EQ(c.voxel_size_m, 0.25);
  EXPECT_EQ(c.max_depth, 3);
  EXPECT_EQ(c.min_points, 8);
  EXPECT_DOUBLE_EQ(c.tau_p_m2, 0.001);
  EXPECT_DOUBLE_EQ(c.tau_l, 20);
  EXPECT_DOUBLE_EQ(c.reliability_max_trace, 0.02);
  EXPECT_DOUBLE_EQ(c.eigen_floor_m2, 1e-8);
  EXPECT_THROW(parse_voxel_pca_config(core::ConfigNode::from_string("tau_q: 1\n", "<test>")),
               core::ConfigError);
  EXPECT_THROW(parse_voxel_pca_config(core::ConfigNode::from_string("min_points: 2\n", "<test>")),
               core::ConfigError);
}

TEST(VoxelPca, HundredThousandPointsTiming) {
  // A floor, two walls and some clutter, 2 cm noise, over a 20 m × 20 m area.
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(0.0, 20.0), h(0.0, 3.0);
  std::normal_distribution<double> n(0.0, 0.02);
  std::vector<WorldPoint> pts;
  const Mat3 cov = 4e-4 * Mat3::Identity();
  for (int i = 0; i < 100000; ++i) {
    const int kind = i % 4;
    Vec3 p;
    if (kind <= 1)
      p = Vec3(u(rng), u(rng), n(rng));
    else if (kind == 2)
      p = Vec3(u(rng), 20.0 + n(rng), h(rng));
    else
      p = Vec3(u(rng), u(rng), h(rng));
    pts.push_back(make_point(p, cov));
  }
  using Clock = std::chrono::steady_clock;
  const auto ms_since = [](Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  };
  auto t0 = Clock::now();
  VoxelPcaResult r = compute_voxel_pca(pts, VoxelPcaConfig{});
  const double cold_ms = ms_since(t0);
  t0 = Clock::now();
  compute_voxel_pca(pts, VoxelPcaConfig{}, &r);  // buffers reused, as a mapping loop would
  const double ms = ms_since(t0);
  std::printf(
      "100k points: %.1f ms cold, %.1f ms warm; %zu voxels (%d planar, %d linear, %d "
      "unreliable), %zu reliable points\n",
      cold_ms, ms, r.voxels.size(), r.planar_voxels, r.linear_voxels, r.unreliable_voxels,
      r.reliable_points);
  EXPECT_EQ(r.points.size(), pts.size());
  EXPECT_GT(r.planar_voxels, 0);
  EXPECT_EQ(r.planar_points + r.linear_points + r.unreliable_points, pts.size());
  // Time is printed, not asserted: speed is judged by benchmarks (machines here are shared).
}

}  // namespace
}  // namespace rmgs::mapping
