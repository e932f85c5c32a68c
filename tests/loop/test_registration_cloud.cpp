// Registration clouds: covariances from Gaussians and from neighbours, the plane
// regularization, voxel thinning, and the transform file format.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/error.hpp"
#include "gicp_test_util.hpp"
#include "loop/registration_cloud.hpp"
#include "loop/registration_io.hpp"

namespace rmgs::loop {
namespace {

Eigen::Vector3d sorted_eigenvalues(const Eigen::Matrix3d& m) {
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(m).eigenvalues();
}

TEST(RegistrationCloud, RegularizationKeepsThePlaneAndSetsTheEigenvalues) {
  const Eigen::Matrix3d R = core::SO3::exp(Eigen::Vector3d(0.3, -0.2, 0.7)).matrix();
  const Eigen::Matrix3d cov = R * Eigen::Vector3d(0.04, 0.0001, 0.5).asDiagonal() * R.transpose();
  const Eigen::Matrix3d reg = regularize_plane(cov);
  EXPECT_TRUE(sorted_eigenvalues(reg).isApprox(Eigen::Vector3d(1e-3, 1, 1), 1e-12));
  // The normal (axis of the smallest eigenvalue, R's second column) keeps 1e-3.
  const Eigen::Vector3d normal = R.col(1);
  EXPECT_NEAR(normal.dot(reg * normal), 1e-3, 1e-12);
  const Eigen::Matrix3d floored = floor_eigenvalues(cov, 0.01);
  EXPECT_TRUE(sorted_eigenvalues(floored).isApprox(Eigen::Vector3d(0.01, 0.04, 0.5), 1e-12));
}

TEST(RegistrationCloud, FromGaussiansFollowsTheActivations) {
  map::Gaussians g;
  const Eigen::Quaterniond q(core::SO3::exp(Eigen::Vector3d(0.1, 0.5, -0.4)).quaternion());
  // An unnormalized quaternion on purpose: it is normalized when used.
  g.push_back({1, 2, 3}, {std::log(0.2f), std::log(0.05f), std::log(0.01f)},
              Eigen::Vector4f(2 * q.w(), 2 * q.x(), 2 * q.y(), 2 * q.z()), 0.0f);
  g.push_back({-1, 0, 4}, {0, 0, 0}, {1, 0, 0, 0}, 0.0f);
  g.push_back({5, 5, 5}, {0, 0, 0}, {1, 0, 0, 0}, 0.0f);

  CovarianceOptions raw;
  raw.regularize = false;
  const RegistrationCloud c = cloud_from_gaussians(g, raw);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_TRUE(c.means[0].isApprox(Eigen::Vector3d(1, 2, 3)));
  const Eigen::Matrix3d R = q.toRotationMatrix();
  const Eigen::Matrix3d expected =
      R * Eigen::Vector3d(0.04, 0.0025, 0.0001).asDiagonal() * R.transpose();
  EXPECT_TRUE(c.covariances[0].isApprox(expected, 1e-5));

  const RegistrationCloud reg = cloud_from_gaussians(g);  // regularized by default
  const Eigen::Vector3d normal = R.col(2);                // the smallest scale's axis
  EXPECT_NEAR(normal.dot(reg.covariances[0] * normal), kNormalEigenvalue, 1e-6);
  EXPECT_NEAR(R.col(0).dot(reg.covariances[0] * R.col(0)), kPlaneEigenvalue, 1e-6);

  const RegistrationCloud subset = cloud_from_gaussians(g, std::vector<std::size_t>{2, 0}, raw);
  ASSERT_EQ(subset.size(), 2u);
  EXPECT_TRUE(subset.means[0].isApprox(Eigen::Vector3d(5, 5, 5)));
  EXPECT_TRUE(subset.covariances[1].isApprox(expected, 1e-5));
}

TEST(RegistrationCloud, FromPointsEstimatesPlanes) {
  // Points on the plane z = 0.5 x: every covariance's normal is (−0.5, 0, 1) / |.|.
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j)
      pts.emplace_back(0.1 * i, 0.1 * j, 0.05 * i);
  const RegistrationCloud c = cloud_from_points(pts);
  ASSERT_EQ(c.size(), pts.size());
  const Eigen::Vector3d normal = Eigen::Vector3d(-0.5, 0, 1).normalized();
  for (std::size_t i = 0; i < c.size(); i += 37) {
    EXPECT_NEAR(normal.dot(c.covariances[i] * normal), kNormalEigenvalue, 1e-9) << i;
    EXPECT_TRUE(sorted_eigenvalues(c.covariances[i]).isApprox(Eigen::Vector3d(1e-3, 1, 1), 1e-9));
  }
  // Unregularized: the sample covariance, floored; the normal variance is ~0.
  CovarianceOptions raw;
  raw.regularize = false;
  raw.k_neighbors = 10;
  const RegistrationCloud r = cloud_from_points(pts, raw);
  EXPECT_NEAR(normal.dot(r.covariances[400] * normal), raw.min_eigenvalue_m2, 1e-9);
  EXPECT_GT(sorted_eigenvalues(r.covariances[400])[2], 1e-3);
}

TEST(RegistrationCloud, RejectsBadInput) {
  const std::vector<Eigen::Vector3d> two{{0, 0, 0}, {1, 0, 0}};
  EXPECT_THROW(cloud_from_points(two), std::invalid_argument);
  std::vector<Eigen::Vector3d> nan{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  nan[2].y() = std::numeric_limits<double>::quiet_NaN();
  try {
    cloud_from_points(nan);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("point 2"), std::string::npos) << e.what();
  }
  CovarianceOptions bad;
  bad.k_neighbors = 2;
  try {
    cloud_from_points(test::room_scene(100), bad);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("k_neighbors"), std::string::npos) << e.what();
  }
  map::Gaussians g;
  EXPECT_THROW(cloud_from_gaussians(g), std::invalid_argument);
  g.push_back({0, 0, 0}, {0, 0, 0}, {0, 0, 0, 0}, 0.0f);  // zero quaternion
  EXPECT_THROW(cloud_from_gaussians(g), std::invalid_argument);
  g.rotations[0] = {1, 0, 0, 0};
  EXPECT_NO_THROW(cloud_from_gaussians(g));
  EXPECT_THROW(cloud_from_gaussians(g, std::vector<std::size_t>{1}), std::invalid_argument);
  EXPECT_THROW(cloud_from_gaussians(g, std::vector<std::size_t>{}), std::invalid_argument);
  g.means[0].x() = std::numeric_limits<float>::infinity();
  EXPECT_THROW(cloud_from_gaussians(g), std::invalid_argument);
  EXPECT_THROW(voxel_downsample(two, 0.0), std::invalid_argument);
}

TEST(RegistrationCloud, VoxelDownsampleAveragesEachVoxel) {
  const std::vector<Eigen::Vector3d> pts{{0.1, 0.1, 0.1},
                                         {0.3, 0.3, 0.3},
                                         {1.2, 0.1, 0.1},
                                         {-0.1, 0.1, 0.1},
                                         {std::numeric_limits<double>::quiet_NaN(), 0, 0}};
  const auto out = voxel_downsample(pts, 1.0);
  ASSERT_EQ(out.size(), 3u);  // the NaN point is dropped, x = −0.1 is its own voxel
  EXPECT_TRUE(out[0].isApprox(Eigen::Vector3d(0.2, 0.2, 0.2)));
  EXPECT_TRUE(out[1].isApprox(Eigen::Vector3d(1.2, 0.1, 0.1)));
  EXPECT_TRUE(out[2].isApprox(Eigen::Vector3d(-0.1, 0.1, 0.1)));
}

TEST(RegistrationIo, TransformText) {
  const core::SE3 T = test::pose(1, -2, 3, 10, 20, -30);
  const core::SE3 back = parse_transform(format_transform_row_major(T), "text");
  EXPECT_LT(rotation_error_deg(T, back), 1e-6);
  EXPECT_LT(translation_error_m(T, back), 1e-8);
  // 3x4 with commas and a comment.
  const core::SE3 I = parse_transform("# identity\n1,0,0,5\n0,1,0,0\n0,0,1,0\n", "text");
  EXPECT_TRUE(I.translation().isApprox(Eigen::Vector3d(5, 0, 0)));
  EXPECT_THROW(parse_transform("1 0 0 0 1 0 0 0 1", "text"), core::InputError);
  EXPECT_THROW(parse_transform("1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 2", "text"), core::InputError);
  EXPECT_THROW(parse_transform("2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1", "text"), core::InputError);
  EXPECT_THROW(parse_transform("1 0 0 0 0 1 0 0 0 0 1 x 0 0 0 1", "text"), core::InputError);
  EXPECT_THROW(read_transform("/nonexistent/T.txt"), core::InputError);
  EXPECT_THROW(read_point_cloud("/nonexistent/cloud.ply"), core::InputError);
}

}  // namespace
}  // namespace rmgs::loop
