// ATE and RPE on synthetic trajectories with known answers.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/error.hpp"
#include "eval/ate.hpp"
#include "eval/error_stats.hpp"
#include "eval/rpe.hpp"
#include "eval_test_util.hpp"

using namespace rmgs::eval;
using namespace rmgs_eval_test;
using rmgs::core::InputError;

namespace {

const SE3 kMotion(SO3::exp(Vec3(0.2, -0.1, 1.3)), Vec3(5.0, -3.0, 2.0));

AteOptions with(AlignmentMode mode) {
  AteOptions o;
  o.alignment = mode;
  return o;
}

TEST(ErrorStats, KnownValues) {
  const ErrorStats s = compute_error_stats({4, 3, 0, 1});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.0);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(26.0 / 4));
  EXPECT_DOUBLE_EQ(s.median, 2.0);
  EXPECT_EQ(s.max, 4.0);
  EXPECT_EQ(s.min, 0.0);
  EXPECT_DOUBLE_EQ(compute_error_stats({5, 1, 2}).median, 2.0);
  EXPECT_EQ(compute_error_stats({}).count, 0u);
}

TEST(Ate, RigidlyMovedCopyIsZeroAfterSE3AndNotWithNone) {
  const TumTrajectory gt = sample(200, 20);
  const TumTrajectory est = transformed(sample(10, 19, 0.5), kMotion);
  const AteResult se3 = compute_ate(gt, est, with(AlignmentMode::kSE3));
  EXPECT_EQ(se3.pairs.size(), est.size());
  EXPECT_LT(se3.translation_m.rmse, 1e-4);  // interpolation of 200 Hz gt only
  EXPECT_LT(se3.translation_m.max, 2e-4);
  EXPECT_LT(se3.rotation_deg.rmse, 1e-3);
  // The fitted transform is the inverse of the motion applied.
  const SE3 inv = kMotion.inverse();
  EXPECT_LT(se3.alignment.S_gt_est.rotation.boxminus(inv.rotation()).norm(), 1e-5);
  EXPECT_LT((se3.alignment.S_gt_est.translation - inv.translation()).norm(), 1e-4);
  EXPECT_NEAR(se3.duration_s(), 19.0, 1e-9);

  const AteResult none = compute_ate(gt, est, with(AlignmentMode::kNone));
  EXPECT_GT(none.translation_m.rmse, 1.0);
  EXPECT_GT(none.rotation_deg.rmse, 10.0);
  EXPECT_GE(none.translation_m.max, none.translation_m.median);
}

TEST(Ate, NoiseLevelIsMeasured) {
  const TumTrajectory gt = sample(200, 60);
  const double sigma = 0.03;
  const TumTrajectory est = transformed(sample(10, 59, 0.5), kMotion, 1.0, sigma, 9);
  const AteResult r = compute_ate(gt, est);
  // Isotropic noise: RMSE of the 3-D error is sigma * sqrt(3), a bit less after the fit.
  EXPECT_NEAR(r.translation_m.rmse, sigma * std::sqrt(3.0), 0.1 * sigma * std::sqrt(3.0));
  EXPECT_LE(r.translation_m.median, r.translation_m.max);
  EXPECT_LT(r.rotation_deg.rmse, 0.1);  // noise on positions only: alignment error alone
}

TEST(Ate, Sim3RemovesScale) {
  const TumTrajectory gt = sample(200, 20);
  const TumTrajectory est = transformed(sample(10, 19, 0.5), kMotion, 0.5);
  const AteResult sim3 = compute_ate(gt, est, with(AlignmentMode::kSim3));
  EXPECT_NEAR(sim3.alignment.S_gt_est.scale, 2.0, 1e-4);
  EXPECT_LT(sim3.translation_m.rmse, 2e-4);
  const AteResult se3 = compute_ate(gt, est, with(AlignmentMode::kSE3));
  EXPECT_GT(se3.translation_m.rmse, 1.0);  // half-size trajectory, metres off
}

TEST(Ate, TooFewPairsSaysWhy) {
  const TumTrajectory gt = sample(200, 10);
  TumTrajectory est = sample(10, 5);
  for (StampedPose& p : est)
    p.stamp -= kT0;  // est stamped from 0, gt from the epoch
  try {
    compute_ate(gt, est);
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    for (const char* part : {"only 0 of 51 estimated poses", "max-dt 0.020 s", "at least 3",
                             "gt: 2001 poses, t = 1700000000.000 .. 1700000010.000 s",
                             "est: 51 poses, t = 0.000 .. 5.000 s", "do not overlap"})
      EXPECT_NE(m.find(part), std::string::npos) << part << " not in: " << m;
  }
  // Two pairs are not enough either, and an empty estimate is reported as such.
  const TumTrajectory two(gt.begin(), gt.begin() + 2);
  EXPECT_THROW(compute_ate(gt, two), InputError);
  try {
    compute_ate(gt, {});
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("est has no poses"), std::string::npos) << e.what();
  }
}

TEST(Ate, DegenerateAlignmentIsReported) {
  TumTrajectory gt, est;
  for (int i = 0; i < 20; ++i) {
    gt.push_back({kT0 + i * 10'000'000, SE3(SO3(), Vec3(i * 0.1, 0, 0))});
    est.push_back({kT0 + i * 10'000'000, SE3()});  // a stationary estimate
  }
  EXPECT_THROW(compute_ate(gt, est), InputError);
  // Without alignment the same input is fine.
  EXPECT_NO_THROW(compute_ate(gt, est, with(AlignmentMode::kNone)));
}

TEST(Rpe, ZeroForRigidCopyAndScaleDriftInPercent) {
  // A straight line along x, 0.125 m per pose (exact in binary), constant heading.
  TumTrajectory gt, est;
  for (int i = 0; i <= 240; ++i) {
    const std::int64_t t = kT0 + i * 100'000'000LL;
    gt.push_back({t, SE3(SO3::exp(Vec3(0, 0, 0.3)), Vec3(0.125 * i, 0, 0))});
    est.push_back({t, SE3(SO3::exp(Vec3(0, 0, 0.3)), Vec3(0.12625 * i, 0, 0))});  // 1% long
  }
  const AteResult exact = compute_ate(gt, transformed(gt, kMotion), with(AlignmentMode::kSE3));
  const RpeResult r0 = compute_rpe(exact.pairs, 5.0);
  EXPECT_EQ(r0.translation_pct.count, 241u - 40u);  // 5 m = 40 steps
  EXPECT_LT(r0.translation_pct.max, 1e-6);
  EXPECT_LT(r0.rotation_deg_per_m.max, 1e-6);

  const AteResult drift = compute_ate(gt, est, with(AlignmentMode::kNone));
  const RpeResult r1 = compute_rpe(drift.pairs, 5.0);
  EXPECT_NEAR(r1.translation_pct.mean, 1.0, 1e-6);
  EXPECT_NEAR(r1.translation_pct.max, 1.0, 1e-6);
  EXPECT_LT(r1.rotation_deg_per_m.max, 1e-9);
  EXPECT_EQ(compute_rpe(drift.pairs, 100.0).translation_pct.count, 0u);  // 30 m path
  EXPECT_THROW(compute_rpe(drift.pairs, 0.0), std::invalid_argument);
}

TEST(Rpe, HeadingDriftInDegreesPerMetre) {
  TumTrajectory gt, est;
  for (int i = 0; i <= 200; ++i) {
    const std::int64_t t = kT0 + i * 100'000'000LL;
    const Vec3 p(0.1 * i, 0, 0);
    gt.push_back({t, SE3(SO3(), p)});
    est.push_back({t, SE3(SO3::exp(Vec3(0, 0, 0.001 * i)), p)});  // 0.01 rad/m of yaw drift
  }
  const RpeResult r = compute_rpe(compute_ate(gt, est, with(AlignmentMode::kNone)).pairs, 2.0);
  EXPECT_NEAR(r.rotation_deg_per_m.mean, 0.01 * 180 / M_PI, 1e-9);
}

}  // namespace
