// Gaussian-GICP on a real LiDAR pair (small_gicp's test data, in ../shared/data): the
// reference transform from identity, on points and on Gaussians; PCL's GICP beside it.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "gicp_test_util.hpp"
#include "loop/gaussian_gicp.hpp"
#include "loop/pcl_gicp.hpp"
#include "loop/registration_io.hpp"
#include "storage/gaussian_ply.hpp"

namespace rmgs::loop {
namespace {

// 0.1 m voxels and 10 neighbours: ~16k points a scan, a registration in ~0.3 s. On this
// pair GICP's optimum moves with both (ours and PCL's alike: 0.001° to 0.7° from the
// reference over 0.05-0.25 m and 5-20 neighbours, see rmgs-bench-register); with these
// the reference is reproduced: 0.0012° / 0.014 cm measured, bounded at about 4×.
constexpr double kVoxel = 0.1;
constexpr int kNeighbors = 10;
constexpr double kMaxDeg = 0.005, kMaxM = 0.0005;

// LiDAR scans at 0.1 m: a correct alignment measures ~0.2 m RMSE (see AcceptanceConfig).
AcceptanceConfig scan_acceptance() {
  AcceptanceConfig a;
  a.max_rmse_m = 0.3;
  return a;
}

CovarianceOptions covariances(bool regularize = true) {
  CovarianceOptions o;
  o.k_neighbors = kNeighbors;
  o.regularize = regularize;
  return o;
}

class RealPairTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!test::load_real_pair(pair_)) GTEST_SKIP() << "no " << test::real_pair_dir();
    source_pts_ = voxel_downsample(pair_.source, kVoxel);
    target_pts_ = voxel_downsample(pair_.target, kVoxel);
  }
  void expect_close(const GicpResult& r, double max_deg, double max_m) const {
    const double deg = rotation_error_deg(pair_.T_target_source, r.T_target_source);
    const double m = translation_error_m(pair_.T_target_source, r.T_target_source);
    EXPECT_LE(deg, max_deg);
    EXPECT_LE(m, max_m);
    std::printf("  error %.4f deg %.3f cm, %d iterations, rmse %.3f m, inliers %.2f, %.1f ms\n",
                deg, 100 * m, r.iterations, r.rmse_m, r.inlier_ratio, 1e3 * r.seconds);
  }
  test::RealPair pair_;
  std::vector<Eigen::Vector3d> source_pts_, target_pts_;
};

TEST_F(RealPairTest, PointsFromIdentity) {
  const GicpResult r = register_gaussian_gicp(cloud_from_points(source_pts_, covariances()),
                                              cloud_from_points(target_pts_, covariances()));
  EXPECT_TRUE(r.converged);
  expect_close(r, kMaxDeg, kMaxM);
  EXPECT_TRUE(is_accepted(r, scan_acceptance()))
      << "rmse " << r.rmse_m << " inliers " << r.inlier_ratio;
}

TEST_F(RealPairTest, GaussiansFromIdentity) {
  // The points' own covariances as Gaussians (what a map built from these scans holds),
  // through a 3DGS PLY and back, then registered with the regularization.
  const CovarianceOptions raw = covariances(false);
  const auto dir = std::filesystem::temp_directory_path() / "rmgs_test_gicp_real";
  std::filesystem::create_directories(dir);
  const std::string src_ply = (dir / "source.ply").string(),
                    tgt_ply = (dir / "target.ply").string();
  storage::write_gaussian_ply(src_ply,
                              test::gaussians_from_cloud(cloud_from_points(source_pts_, raw)));
  storage::write_gaussian_ply(tgt_ply,
                              test::gaussians_from_cloud(cloud_from_points(target_pts_, raw)));
  const GicpResult r =
      register_gaussian_gicp(cloud_from_gaussians(storage::read_gaussian_ply(src_ply)),
                             cloud_from_gaussians(storage::read_gaussian_ply(tgt_ply)));
  std::filesystem::remove_all(dir);
  EXPECT_TRUE(r.converged);
  expect_close(r, kMaxDeg, kMaxM);
  EXPECT_TRUE(is_accepted(r, scan_acceptance()));
}

TEST_F(RealPairTest, FarApartIsNotAccepted) {
  const GicpResult r = register_gaussian_gicp(
      cloud_from_points(test::transformed(test::pose(0, 0, 25, 0, 0, 0), source_pts_),
                        covariances()),
      cloud_from_points(target_pts_, covariances()));
  EXPECT_FALSE(is_accepted(r, scan_acceptance()))
      << "rmse " << r.rmse_m << " inliers " << r.inlier_ratio;
}

TEST_F(RealPairTest, AgreesWithPclGicp) {
  // Same points, same neighbour count, same regularization model: the two implementations
  // land on the same optimum (0.0004° / 0.04 cm apart, bounded at ~4×), here at 0.25 m
  // voxels and 20 neighbours, where that optimum is 0.68° / 0.93 cm from the reference.
  const auto src = voxel_downsample(pair_.source, 0.25);
  const auto tgt = voxel_downsample(pair_.target, 0.25);
  CovarianceOptions k20;
  k20.k_neighbors = 20;
  const GicpResult ours =
      register_gaussian_gicp(cloud_from_points(src, k20), cloud_from_points(tgt, k20));
  const GicpResult pcl = register_pcl_gicp(src, tgt, core::SE3(), GicpConfig{}, 20);
  EXPECT_TRUE(ours.converged);
  EXPECT_TRUE(pcl.converged);
  const double deg = rotation_error_deg(ours.T_target_source, pcl.T_target_source);
  const double m = translation_error_m(ours.T_target_source, pcl.T_target_source);
  std::printf("  ours - PCL: %.4f deg %.3f cm\n", deg, 100 * m);
  EXPECT_LE(deg, 0.002);
  EXPECT_LE(m, 0.0015);
  expect_close(ours, 0.75, 0.012);
}

}  // namespace
}  // namespace rmgs::loop
