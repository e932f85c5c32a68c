// judge_loop: each gate of the loop closer on a registration result made up to sit just
// inside or just outside it; loop_cloud's two covariance sources; the config key.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>

#include "core/config_node.hpp"
#include "core/error.hpp"
#include "loop/loop_registration.hpp"

namespace rmgs::loop {
namespace {

// A converged registration that passes every fit gate, moving the loopframe by (dx, 0, 0)
// and yaw_deg about z.
GicpResult fit(double dx, double yaw_deg = 0) {
  GicpResult r;
  r.converged = true;
  r.inliers = 1000;
  r.inlier_ratio = 0.8;
  r.rmse_m = 0.1;
  r.T_target_source =
      core::SE3(core::SO3::exp(core::Vec3(0, 0, yaw_deg * M_PI / 180)), core::Vec3(dx, 0, 0));
  return r;
}

const core::SE3 kAtOrigin;

LoopVerdict verdict(const GicpResult& r, double path_m = 0, bool cross = false) {
  return judge_loop(r, kAtOrigin, path_m, cross, LoopClosureConfig{}).verdict;
}

TEST(JudgeLoop, EachFitGate) {
  const LoopClosureConfig c;
  GicpResult r = fit(0.2);
  EXPECT_EQ(verdict(r), LoopVerdict::kAccepted);
  r.inliers = c.gicp.min_inliers - 1;
  EXPECT_EQ(verdict(r), LoopVerdict::kNoOverlap);
  r = fit(0.2);
  r.converged = false;
  EXPECT_EQ(verdict(r), LoopVerdict::kNotConverged);
  r = fit(0.2);
  r.inlier_ratio = c.acceptance.min_inlier_ratio - 0.01;
  EXPECT_EQ(verdict(r), LoopVerdict::kTooLittleOverlap);
  r = fit(0.2);
  r.rmse_m = c.acceptance.max_rmse_m + 0.01;
  EXPECT_EQ(verdict(r), LoopVerdict::kResidualTooLarge);
  EXPECT_STREQ(rejection_reason(LoopVerdict::kResidualTooLarge), "residual too large");
  EXPECT_STREQ(rejection_reason(LoopVerdict::kAccepted), "");
}

TEST(JudgeLoop, CorrectionGateGrowsWithThePath) {
  const LoopClosureConfig c;
  const double over = c.max_correction_m + 0.1;
  EXPECT_EQ(verdict(fit(over)), LoopVerdict::kCorrectionTooLarge);
  // 20 m more path allows 0.2 m more (1 %).
  EXPECT_EQ(verdict(fit(over), 20.0), LoopVerdict::kAccepted);
  EXPECT_EQ(verdict(fit(0.2, c.max_correction_deg + 0.5)), LoopVerdict::kCorrectionTooLarge);
  // Against a stored map not yet aligned: metres and any angle are allowed.
  EXPECT_EQ(verdict(fit(3.0, 20.0), 0.0, true), LoopVerdict::kAccepted);
}

TEST(JudgeLoop, SmallCorrectionsAreConsistentWithinTheSessionOnly) {
  const LoopClosureConfig c;
  const GicpResult small = fit(0.5 * c.min_loop_correction_m, 0.5 * c.min_loop_correction_deg);
  const LoopJudgement j = judge_loop(small, kAtOrigin, 0, false, c);
  EXPECT_EQ(j.verdict, LoopVerdict::kConsistent);
  EXPECT_NEAR(j.correction_m, 0.5 * c.min_loop_correction_m, 1e-12);
  EXPECT_NEAR(j.correction_deg, 0.5 * c.min_loop_correction_deg, 1e-9);
  EXPECT_EQ(verdict(small, 0, true), LoopVerdict::kAccepted);
  // Either part above its threshold applies it.
  EXPECT_EQ(verdict(fit(0.5 * c.min_loop_correction_m, 2 * c.min_loop_correction_deg)),
            LoopVerdict::kAccepted);
}

TEST(JudgeLoop, TheCorrectionIsMeasuredAtTheLoopframe) {
  // A pure yaw about the world origin moves a loopframe 10 m out by 10 m × the angle.
  const core::SE3 far(core::SO3(), core::Vec3(10, 0, 0));
  const LoopJudgement j = judge_loop(fit(0, 1.0), far, 0, false, LoopClosureConfig{});
  EXPECT_NEAR(j.correction_m, 2 * 10 * std::sin(0.5 * M_PI / 180), 1e-12);
  EXPECT_NEAR(j.correction_deg, 1.0, 1e-9);
}

TEST(LoopCloud, CovariancesFromTheGaussiansOrFromNeighbours) {
  // A tilted disc Gaussian on a flat grid: its own covariance has the tilted normal, the
  // neighbours' (the grid) the grid's normal z.
  map::Gaussians g(0);
  const Eigen::Quaternionf tilt(Eigen::AngleAxisf(0.5f, Eigen::Vector3f::UnitX()));
  for (int i = 0; i < 25; ++i)
    g.push_back({0.2f * float(i % 5), 0.2f * float(i / 5), 0}, {-2, -2, -6},
                {tilt.w(), tilt.x(), tilt.y(), tilt.z()}, 0.f);
  const std::vector<std::size_t> all{0, 6, 12, 18, 24, 4, 20, 2, 10, 14, 22};
  LoopClosureConfig c;
  const auto normal = [](const Eigen::Matrix3d& cov) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    return Eigen::Vector3d(es.eigenvectors().col(0));  // smallest eigenvalue first
  };
  c.covariance_neighbors = 0;
  const RegistrationCloud own = loop_cloud(g, all, c);
  EXPECT_NEAR(std::abs(normal(own.covariances[2]).dot(Eigen::Vector3d::UnitZ())), std::cos(0.5),
              1e-5);
  c.covariance_neighbors = 5;
  const RegistrationCloud knn = loop_cloud(g, all, c);
  ASSERT_EQ(knn.size(), all.size());
  EXPECT_EQ(knn.means[3], g.means[18].cast<double>());
  EXPECT_NEAR(std::abs(normal(knn.covariances[2]).z()), 1.0, 1e-9);
}

TEST(LoopClosureConfig, CovarianceNeighboursIsParsedAndChecked) {
  const auto parse = [](const std::string& yaml) {
    return parse_loop_closure_config(core::ConfigNode::from_string(yaml, "loop.yaml"));
  };
  EXPECT_EQ(parse("covariance_neighbors: 0\n").covariance_neighbors, 0);
  EXPECT_EQ(parse("covariance_neighbors: 15\n").covariance_neighbors, 15);
  EXPECT_EQ(parse("voxel_m: 0.2\n").covariance_neighbors, LoopClosureConfig{}.covariance_neighbors);
  EXPECT_THROW(parse("covariance_neighbors: 2\n"), core::ConfigError);
}

}  // namespace
}  // namespace rmgs::loop
