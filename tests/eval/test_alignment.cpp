// Umeyama alignment recovers known SE3 and Sim3 transforms and refuses degenerate input.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "core/error.hpp"
#include "eval/alignment.hpp"
#include "eval_test_util.hpp"

using namespace rmgs::eval;
using namespace rmgs_eval_test;
using rmgs::core::InputError;

namespace {

struct Cloud {
  std::vector<Vec3> gt, est;
};

// est: a random 3-D trajectory-like point set; gt = S * est + noise.
Cloud make_cloud(const Sim3& S, double sigma_m, unsigned seed, std::size_t n = 300) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Cloud c;
  Vec3 p(0, 0, 0);
  for (std::size_t i = 0; i < n; ++i) {
    p += Vec3(0.5 * g(rng), 0.5 * g(rng), 0.1 * g(rng));  // a random walk, flat-ish
    c.est.push_back(p);
    c.gt.push_back(S * p + sigma_m * Vec3(g(rng), g(rng), g(rng)));
  }
  return c;
}

Sim3 known(double scale) {
  Sim3 S;
  S.rotation = SO3::exp(Vec3(0.3, -1.1, 2.0));
  S.translation = Vec3(12.0, -4.0, 0.7);
  S.scale = scale;
  return S;
}

TEST(Umeyama, RecoversExactSE3) {
  const Sim3 S = known(1.0);
  const Cloud c = make_cloud(S, 0.0, 1);
  const AlignmentResult r = umeyama_alignment(c.gt, c.est, AlignmentMode::kSE3);
  EXPECT_LT(r.S_gt_est.rotation.boxminus(S.rotation).norm(), 1e-9);
  EXPECT_LT((r.S_gt_est.translation - S.translation).norm(), 1e-9);
  EXPECT_EQ(r.S_gt_est.scale, 1.0);
  EXPECT_FALSE(r.rotation_ambiguous);
}

TEST(Umeyama, RecoversSE3UnderNoise) {
  const Sim3 S = known(1.0);
  const Cloud c = make_cloud(S, 0.02, 2);
  const AlignmentResult r = umeyama_alignment(c.gt, c.est, AlignmentMode::kSE3);
  // 300 points spread over metres with 2 cm noise: the fit is good to a few mm and mrad.
  EXPECT_LT(r.S_gt_est.rotation.boxminus(S.rotation).norm(), 2e-3);
  EXPECT_LT((r.S_gt_est.translation - S.translation).norm(), 0.02);
  // ... and no worse than the true transform on the data (it is the least-squares optimum).
  double fit = 0, truth = 0;
  for (std::size_t i = 0; i < c.gt.size(); ++i) {
    fit += (c.gt[i] - r.S_gt_est * c.est[i]).squaredNorm();
    truth += (c.gt[i] - S * c.est[i]).squaredNorm();
  }
  EXPECT_LE(fit, truth + 1e-9);
}

TEST(Umeyama, RecoversSim3Scale) {
  const Sim3 S = known(2.5);
  const Cloud exact = make_cloud(S, 0.0, 3);
  const AlignmentResult r = umeyama_alignment(exact.gt, exact.est, AlignmentMode::kSim3);
  EXPECT_NEAR(r.S_gt_est.scale, 2.5, 1e-9);
  EXPECT_LT(r.S_gt_est.rotation.boxminus(S.rotation).norm(), 1e-9);
  EXPECT_LT((r.S_gt_est.translation - S.translation).norm(), 1e-8);

  const Cloud noisy = make_cloud(S, 0.02, 4);
  const AlignmentResult rn = umeyama_alignment(noisy.gt, noisy.est, AlignmentMode::kSim3);
  EXPECT_NEAR(rn.S_gt_est.scale, 2.5, 2.5e-3);
  EXPECT_LT(rn.S_gt_est.rotation.boxminus(S.rotation).norm(), 2e-3);
  // se3 alone cannot absorb the scale.
  const AlignmentResult se3 = umeyama_alignment(noisy.gt, noisy.est, AlignmentMode::kSE3);
  EXPECT_EQ(se3.S_gt_est.scale, 1.0);
}

TEST(Umeyama, PlanarPointsGiveARotationNotAMirror) {
  Sim3 S;
  S.rotation = SO3::exp(Vec3(0, 0, 0.8));
  S.translation = Vec3(1, 2, 0);
  Cloud c;
  for (int i = 0; i < 50; ++i) {
    const Vec3 p(std::cos(0.3 * i) * (1 + 0.1 * i), std::sin(0.3 * i), 0);  // z = 0
    c.est.push_back(p);
    c.gt.push_back(S * p);
  }
  const AlignmentResult r = umeyama_alignment(c.gt, c.est, AlignmentMode::kSE3);
  EXPECT_NEAR(r.S_gt_est.rotation.matrix().determinant(), 1.0, 1e-12);
  EXPECT_LT(r.S_gt_est.rotation.boxminus(S.rotation).norm(), 1e-9);
}

TEST(Umeyama, NoneIsIdentity) {
  const Cloud c = make_cloud(known(1.0), 0.0, 5);
  const AlignmentResult r = umeyama_alignment(c.gt, c.est, AlignmentMode::kNone);
  EXPECT_LT(r.S_gt_est.rotation.log().norm(), 1e-15);
  EXPECT_EQ(r.S_gt_est.translation, Vec3::Zero());
  EXPECT_EQ(r.S_gt_est.scale, 1.0);
}

TEST(Umeyama, DegenerateInputIsRefused) {
  const std::vector<Vec3> two = {Vec3(0, 0, 0), Vec3(1, 0, 0)};
  try {
    umeyama_alignment(two, two, AlignmentMode::kSE3);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("2 pose pairs"), std::string::npos) << e.what();
  }
  const std::vector<Vec3> one_point(10, Vec3(3, 3, 3));
  try {
    umeyama_alignment(one_point, one_point, AlignmentMode::kSim3);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("one point"), std::string::npos) << e.what();
  }
  EXPECT_THROW(umeyama_alignment(two, one_point, AlignmentMode::kSE3), std::invalid_argument);
  // A ground truth collapsed to one point leaves sim3 no positive scale.
  std::vector<Vec3> line, collapsed;
  for (int i = 0; i < 10; ++i) {
    line.push_back(Vec3(i, 0, 0));
    collapsed.push_back(Vec3(0, 0, 0));
  }
  EXPECT_THROW(umeyama_alignment(collapsed, line, AlignmentMode::kSim3), InputError);
}

TEST(Umeyama, CollinearEstimateIsFlaggedButPositionsAlign) {
  Sim3 S = known(1.0);
  std::vector<Vec3> est, gt;
  for (int i = 0; i < 20; ++i) {
    est.push_back(Vec3(0.5 * i, 0, 0));
    gt.push_back(S * est.back());
  }
  const AlignmentResult r = umeyama_alignment(gt, est, AlignmentMode::kSE3);
  EXPECT_TRUE(r.rotation_ambiguous);
  for (std::size_t i = 0; i < est.size(); ++i)
    EXPECT_LT((gt[i] - r.S_gt_est * est[i]).norm(), 1e-9);
}

TEST(Umeyama, ModeNames) {
  for (AlignmentMode m : {AlignmentMode::kNone, AlignmentMode::kSE3, AlignmentMode::kSim3})
    EXPECT_EQ(parse_alignment_mode(to_string(m)), m);
  EXPECT_THROW(parse_alignment_mode("SE3x"), std::invalid_argument);
}

}  // namespace
