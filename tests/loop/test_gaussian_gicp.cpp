// Gaussian-GICP on synthetic clouds with a known transform: recovery, the information
// matrix, acceptance of a non-overlapping pair, and input validation.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <limits>
#include <stdexcept>
#include <string>

#include "gicp_test_util.hpp"
#include "loop/gaussian_gicp.hpp"
#include "loop/registration_io.hpp"

namespace rmgs::loop {
namespace {

using test::pose;
using test::room_scene;
using test::transformed;

GicpConfig tight() {
  GicpConfig c;
  c.rotation_eps_rad = 1e-7;
  c.translation_eps_m = 1e-7;
  return c;
}

TEST(GaussianGicp, RecoversAKnownTransformFromPoints) {
  const auto target_pts = room_scene(6000);
  const core::SE3 truth = pose(0.25, -0.3, 0.1, 3, -2, 6);  // T_target_source
  const auto source_pts = transformed(truth.inverse(), target_pts);
  const RegistrationCloud source = cloud_from_points(source_pts);
  const RegistrationCloud target = cloud_from_points(target_pts);

  const GicpResult r = register_gaussian_gicp(source, target, core::SE3(), tight());
  EXPECT_TRUE(r.converged);
  EXPECT_LT(rotation_error_deg(truth, r.T_target_source), 1e-4 * 180 / M_PI);
  EXPECT_LT(translation_error_m(truth, r.T_target_source), 1e-4);
  EXPECT_GT(r.inlier_ratio, 0.95);
  EXPECT_LT(r.rmse_m, 1e-4);
  EXPECT_GT(r.iterations, 1);
  EXPECT_TRUE(is_accepted(r));

  // The information matrix: symmetric, positive definite (all six directions observed).
  EXPECT_TRUE(r.information.isApprox(r.information.transpose(), 1e-9));
  const Eigen::SelfAdjointEigenSolver<core::Mat6> es(r.information);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
}

TEST(GaussianGicp, RecoversAKnownTransformFromGaussians) {
  // Splats of random orientation and size around the room's points: source Gaussians are
  // the target's moved rigidly (means and rotations), as two views of one map would be.
  const auto pts = room_scene(4000, 11);
  std::mt19937 rng(3);
  std::normal_distribution<float> n(0.0f, 1.0f);
  map::Gaussians target_g, source_g;
  const core::SE3 truth = pose(-0.4, 0.2, -0.15, -4, 1.5, -5);
  const Eigen::Quaterniond q_inv = truth.inverse().rotation().quaternion();
  for (const auto& p : pts) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
    const Eigen::Vector3f log_scale(std::log(0.05f) + 0.3f * n(rng),
                                    std::log(0.05f) + 0.3f * n(rng), std::log(0.005f));
    target_g.push_back(p.cast<float>(), log_scale,
                       Eigen::Vector4f(static_cast<float>(q.w()), static_cast<float>(q.x()),
                                       static_cast<float>(q.y()), static_cast<float>(q.z())),
                       0.0f);
    const Eigen::Quaterniond qs = q_inv * q;
    source_g.push_back((truth.inverse() * p).cast<float>(), log_scale,
                       Eigen::Vector4f(static_cast<float>(qs.w()), static_cast<float>(qs.x()),
                                       static_cast<float>(qs.y()), static_cast<float>(qs.z())),
                       0.0f);
  }
  for (const bool regularize : {true, false}) {
    CovarianceOptions opt;
    opt.regularize = regularize;
    const GicpResult r =
        register_gaussian_gicp(cloud_from_gaussians(source_g, opt),
                               cloud_from_gaussians(target_g, opt), core::SE3(), tight());
    EXPECT_TRUE(r.converged) << regularize;
    // The means are float: 1e-4 is the bound, not the floor of what is reachable.
    EXPECT_LT(rotation_error_deg(truth, r.T_target_source), 1e-4 * 180 / M_PI) << regularize;
    EXPECT_LT(translation_error_m(truth, r.T_target_source), 1e-4) << regularize;
  }
}

TEST(GaussianGicp, ReusableTargetAndRobustKernelGiveTheSameAnswer) {
  const auto target_pts = room_scene(3000, 5);
  const core::SE3 truth = pose(0.1, 0.1, -0.05, 1, 1, -2);
  const RegistrationCloud source = cloud_from_points(transformed(truth.inverse(), target_pts));
  const GicpTarget target(cloud_from_points(target_pts));
  GicpConfig robust = tight();
  robust.huber_delta = 1.0;
  for (const GicpConfig& c : {tight(), robust}) {
    const GicpResult r = register_gaussian_gicp(source, target, core::SE3(), c);
    EXPECT_TRUE(r.converged);
    EXPECT_LT(translation_error_m(truth, r.T_target_source), 1e-4);
  }
  // Deterministic: the same input gives bit-identical output.
  const GicpResult a = register_gaussian_gicp(source, target, core::SE3(), tight());
  const GicpResult b = register_gaussian_gicp(source, target, core::SE3(), tight());
  EXPECT_EQ(a.T_target_source.matrix(), b.T_target_source.matrix());
  EXPECT_EQ(a.cost, b.cost);
  // evaluate_alignment scores a given T: at the truth, the residuals vanish.
  const GicpResult e = evaluate_alignment(source, target, truth);
  EXPECT_EQ(e.iterations, 0);
  EXPECT_FALSE(e.converged);
  EXPECT_LT(e.rmse_m, 1e-6);
  EXPECT_GT(e.inlier_ratio, 0.99);
}

TEST(GaussianGicp, NonOverlappingPairsAreNotAccepted) {
  const auto target_pts = room_scene(3000, 1);
  const RegistrationCloud target = cloud_from_points(target_pts);
  // 1. Far away: no correspondence at all.
  const RegistrationCloud far = cloud_from_points(transformed(pose(30, 0, 0, 0, 0, 0), target_pts));
  const GicpResult r1 = register_gaussian_gicp(far, target);
  EXPECT_FALSE(r1.converged);
  EXPECT_EQ(r1.inliers, 0u);
  EXPECT_FALSE(is_accepted(r1));
  // 2. Within reach but unrelated: random points filling the room's volume.
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> noise;
  for (int i = 0; i < 3000; ++i)
    noise.emplace_back(10 * u(rng), 8 * u(rng), 3 * u(rng));
  const GicpResult r2 = register_gaussian_gicp(cloud_from_points(noise), target);
  EXPECT_FALSE(is_accepted(r2)) << "rmse " << r2.rmse_m << " inliers " << r2.inlier_ratio;
  // 3. Half the source outside the target: the ratio bound rejects it.
  AcceptanceConfig strict;
  strict.min_inlier_ratio = 0.9;
  std::vector<Eigen::Vector3d> half = target_pts;
  for (int i = 0; i < 3000; ++i)
    half.emplace_back(40 + u(rng), u(rng), u(rng));
  const GicpResult r3 = register_gaussian_gicp(cloud_from_points(half), target);
  EXPECT_TRUE(r3.converged);
  EXPECT_NEAR(r3.inlier_ratio, 0.5, 0.01);
  EXPECT_FALSE(is_accepted(r3, strict));
}

TEST(GaussianGicp, ValidatesInputsAndConfig) {
  const RegistrationCloud good = cloud_from_points(room_scene(200));
  RegistrationCloud empty;
  EXPECT_THROW(register_gaussian_gicp(empty, good), std::invalid_argument);
  EXPECT_THROW(register_gaussian_gicp(good, empty), std::invalid_argument);
  EXPECT_THROW(GicpTarget{empty}, std::invalid_argument);
  RegistrationCloud nan = good;
  nan.covariances[5](1, 1) = std::numeric_limits<double>::quiet_NaN();
  try {
    register_gaussian_gicp(nan, good);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("source: element 5"), std::string::npos) << e.what();
  }
  RegistrationCloud mismatched = good;
  mismatched.covariances.pop_back();
  EXPECT_THROW(register_gaussian_gicp(mismatched, good), std::invalid_argument);

  const auto expect_field = [&](GicpConfig c, const char* field) {
    try {
      register_gaussian_gicp(good, good, core::SE3(), c);
      ADD_FAILURE() << "no exception for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  GicpConfig c;
  c.max_correspondence_m = 0;
  expect_field(c, "max_correspondence_m");
  c = {};
  c.max_iterations = 0;
  expect_field(c, "max_iterations");
  c = {};
  c.rotation_eps_rad = std::numeric_limits<double>::quiet_NaN();
  expect_field(c, "rotation_eps_rad");
  c = {};
  c.huber_delta = -1;
  expect_field(c, "huber_delta");

  core::Mat4 bad = core::Mat4::Identity();
  bad(0, 3) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(register_gaussian_gicp(good, good, core::SE3(core::SO3(), bad.col(3).head<3>())),
               std::invalid_argument);
  AcceptanceConfig a;
  a.min_inlier_ratio = 1.5;
  EXPECT_THROW(is_accepted(GicpResult{}, a), std::invalid_argument);
}

}  // namespace
}  // namespace rmgs::loop
