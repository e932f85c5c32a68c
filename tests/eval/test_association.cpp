// Time association: interpolation between bracketing gt samples, nearest matching, the
// max-dt tolerance and streams at different rates.
#include <gtest/gtest.h>

#include "eval/association.hpp"
#include "eval_test_util.hpp"

using namespace rmgs::eval;
using namespace rmgs_eval_test;

namespace {

constexpr std::int64_t kMs = 1'000'000;

double pose_distance(const SE3& a, const SE3& b) {
  return (a.translation() - b.translation()).norm() + a.rotation().boxminus(b.rotation()).norm();
}

TEST(Association, InterpolatesDenseGtAtEstimateStamps) {
  const TumTrajectory gt = sample(200, 10);                 // 5 ms period
  const TumTrajectory est = sample(10, 9.0, 0.0025 + 0.5);  // 2.5 ms off the gt grid
  const std::vector<PosePair> pairs = associate(gt, est);
  ASSERT_EQ(pairs.size(), est.size());
  double worst = 0;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_EQ(pairs[i].stamp, est[i].stamp);
    EXPECT_LT(pose_distance(pairs[i].T_world_est, est[i].T_world_body), 1e-12);
    worst = std::max(worst, pose_distance(pairs[i].T_world_gt, est[i].T_world_body));
  }
  // Interpolating 5 ms samples of a ~3 m/s curve: error well under a millimetre.
  EXPECT_LT(worst, 1e-3);
  // Nearest matching keeps the 2.5 ms offset: several mm at ~3 m/s.
  AssociationOptions nearest;
  nearest.method = AssociationMethod::kNearest;
  const std::vector<PosePair> np = associate(gt, est, nearest);
  ASSERT_EQ(np.size(), est.size());
  double nearest_worst = 0;
  for (std::size_t i = 0; i < np.size(); ++i)
    nearest_worst = std::max(nearest_worst, pose_distance(np[i].T_world_gt, est[i].T_world_body));
  EXPECT_GT(nearest_worst, 5e-3);
}

TEST(Association, InterpolationIsLinearAndSlerp) {
  const SE3 A(SO3::exp(Vec3(0, 0, 0.2)), Vec3(0, 0, 0));
  const SE3 B(SO3::exp(Vec3(0, 0, 1.0)), Vec3(2, 4, -2));
  const SE3 M = interpolate_pose(A, B, 0.25);
  EXPECT_LT((M.translation() - Vec3(0.5, 1, -0.5)).norm(), 1e-12);
  EXPECT_NEAR(M.rotation().log().z(), 0.4, 1e-12);  // a quarter of the way from 0.2 to 1.0
  EXPECT_LT(pose_distance(interpolate_pose(A, B, 0), A), 1e-12);
  EXPECT_LT(pose_distance(interpolate_pose(A, B, 1), B), 1e-12);
}

TEST(Association, ExactStampsAndRangeEnds) {
  const TumTrajectory gt = {{kT0, SE3()}, {kT0 + 10 * kMs, SE3(SO3(), Vec3(1, 0, 0))}};
  const TumTrajectory est = {{kT0 - 1, SE3()},              // before the gt
                             {kT0, SE3()},                  // exact first
                             {kT0 + 4 * kMs, SE3()},        // inside
                             {kT0 + 10 * kMs, SE3()},       // exact last
                             {kT0 + 10 * kMs + 1, SE3()}};  // after
  const std::vector<PosePair> p = associate(gt, est);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p[0].stamp, kT0);
  EXPECT_NEAR(p[1].T_world_gt.translation().x(), 0.4, 1e-12);
  EXPECT_EQ(p[2].T_world_gt.translation().x(), 1.0);

  AssociationOptions nearest;
  nearest.method = AssociationMethod::kNearest;
  const std::vector<PosePair> n = associate(gt, est, nearest);
  ASSERT_EQ(n.size(), 5u);  // 1 ns outside the range is still within max-dt
  EXPECT_EQ(n[0].T_world_gt.translation().x(), 0.0);
  EXPECT_EQ(n[2].T_world_gt.translation().x(), 0.0);  // 4 ms is nearer 0 than 10 ms
  EXPECT_EQ(n[4].T_world_gt.translation().x(), 1.0);
}

TEST(Association, MaxDtIsEnforced) {
  // A gt gap of 100 ms: with max-dt 20 ms an estimate in the middle of it has no pair.
  const TumTrajectory gt = {{kT0, SE3()}, {kT0 + 100 * kMs, SE3()}, {kT0 + 105 * kMs, SE3()}};
  const TumTrajectory est = {{kT0 + 15 * kMs, SE3()},
                             {kT0 + 50 * kMs, SE3()},
                             {kT0 + 90 * kMs, SE3()},
                             {kT0 + 102 * kMs, SE3()}};
  EXPECT_EQ(associate(gt, est).size(), 1u);  // only 102 ms (bracketed by 100 and 105)
  AssociationOptions nearest;
  nearest.method = AssociationMethod::kNearest;
  const std::vector<PosePair> n = associate(gt, est, nearest);
  ASSERT_EQ(n.size(), 3u);  // 15 (to 0), 90 (to 100), 102 (to 100)
  EXPECT_EQ(n[0].stamp, kT0 + 15 * kMs);
  AssociationOptions wide;
  wide.max_dt = 90 * kMs;
  EXPECT_EQ(associate(gt, est, wide).size(), 4u);
}

TEST(Association, DenserEstimateThanGt) {
  const TumTrajectory gt = sample(20, 5);    // 50 ms
  const TumTrajectory est = sample(100, 5);  // 10 ms
  // Interpolation needs both bracketing samples within max-dt: with 50 ms gt and 20 ms
  // max-dt only estimates at gt stamps qualify (every fifth).
  EXPECT_EQ(associate(gt, est).size(), gt.size());
  AssociationOptions wide;
  wide.max_dt = 50 * kMs;
  EXPECT_EQ(associate(gt, est, wide).size(), est.size());
  AssociationOptions nearest;
  nearest.method = AssociationMethod::kNearest;
  EXPECT_EQ(associate(gt, est, nearest).size(), est.size());  // all within 20 ms of a gt
}

TEST(Association, EmptyInputs) {
  EXPECT_TRUE(associate({}, sample(10, 1)).empty());
  EXPECT_TRUE(associate(sample(10, 1), {}).empty());
}

}  // namespace
