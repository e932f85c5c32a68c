// LiDAR point covariance (range/bearing model) and its world transport, against Monte-Carlo.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <random>
#include <vector>

#include "frontend/lidar/point_covariance.hpp"

using namespace rmgs;
using namespace rmgs::frontend;
using core::Mat3;
using core::Mat6;
using core::Vec3;

namespace {

// An orthonormal basis of the plane orthogonal to the unit vector d.
void tangent_basis(const Vec3& d, Vec3* b1, Vec3* b2) {
  const Vec3 a = std::abs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  *b1 = d.cross(a).normalized();
  *b2 = d.cross(*b1);
}

// One noisy return of the true point p_L: range + N(0, σ_r²), bearing rotated by an angle
// vector drawn from N(0, σ_b² I₂) in the tangent plane (exact rotation, not linearized).
Vec3 sample_return(const Vec3& p_lidar, const LidarNoise& n, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  const double r = p_lidar.norm();
  const Vec3 d = p_lidar / r;
  Vec3 b1, b2;
  tangent_basis(d, &b1, &b2);
  const double sb = n.bearing_std_deg * M_PI / 180.0;
  const Vec3 omega = sb * (g(rng) * b1 + g(rng) * b2);
  return (r + n.range_std_m * g(rng)) * (core::SO3::exp(omega) * d);
}

Mat3 empirical_cov(const std::vector<Vec3>& xs) {
  Vec3 mean = Vec3::Zero();
  for (const auto& x : xs)
    mean += x;
  mean /= static_cast<double>(xs.size());
  Mat3 C = Mat3::Zero();
  for (const auto& x : xs)
    C += (x - mean) * (x - mean).transpose();
  return C / static_cast<double>(xs.size() - 1);
}

double rel_err(const Mat3& a, const Mat3& b) {
  return (a - b).norm() / b.norm();
}

}  // namespace

TEST(PointCovariance, RangeAndBearingVariancesAtAviaNoise) {
  const LidarNoise noise;  // 0.02 m, 0.05 deg
  const Vec3 p(8.0, -3.0, 2.0);
  const Mat3 S = lidar_point_covariance(p, noise);
  const Vec3 d = p.normalized();
  Vec3 b1, b2;
  tangent_basis(d, &b1, &b2);
  const double sb = 0.05 * M_PI / 180.0;
  EXPECT_NEAR(d.dot(S * d), 0.02 * 0.02, 1e-15);
  EXPECT_NEAR(b1.dot(S * b1), p.squaredNorm() * sb * sb, 1e-15);
  EXPECT_NEAR(b2.dot(S * b2), p.squaredNorm() * sb * sb, 1e-15);
  EXPECT_NEAR(b1.dot(S * d), 0.0, 1e-15);
  EXPECT_NEAR(b1.dot(S * b2), 0.0, 1e-15);
  // At the origin there is no bearing: isotropic range variance.
  EXPECT_LT((lidar_point_covariance(Vec3::Zero(), noise) - 4e-4 * Mat3::Identity()).norm(), 1e-18);
}

TEST(PointCovariance, MatchesMonteCarloInLidarAndImuFrames) {
  std::mt19937_64 rng(7);
  // A larger bearing noise so both terms matter at 6 m: 2 cm range, 0.3 deg → 3.1 cm.
  LidarNoise noise;
  noise.bearing_std_deg = 0.3;
  const Vec3 p_lidar(3.0, 4.0, -3.0);
  const core::SE3 T_imu_lidar(core::SO3::exp(Vec3(0.2, -0.5, 1.0)), Vec3(0.05, -0.02, 0.1));
  const Vec3 p_imu = T_imu_lidar * p_lidar;
  constexpr int kSamples = 20000;
  std::vector<Vec3> xs_l, xs_i;
  for (int i = 0; i < kSamples; ++i) {
    const Vec3 s = sample_return(p_lidar, noise, rng);
    xs_l.push_back(s);
    xs_i.push_back(T_imu_lidar * s);
  }
  const Mat3 emp_l = empirical_cov(xs_l);
  const Mat3 an_l = lidar_point_covariance(p_lidar, noise);
  EXPECT_LT(rel_err(emp_l, an_l), 0.04) << emp_l << "\nvs\n" << an_l;
  const Vec3 d = p_lidar.normalized();
  EXPECT_NEAR(d.dot(emp_l * d) / d.dot(an_l * d), 1.0, 0.04);
  const Mat3 emp_i = empirical_cov(xs_i);
  const Mat3 an_i = imu_point_covariance(p_imu, T_imu_lidar, noise);
  EXPECT_LT(rel_err(emp_i, an_i), 0.04) << emp_i << "\nvs\n" << an_i;
  EXPECT_LT(rel_err(an_i, T_imu_lidar.rotation().matrix() * an_l *
                              T_imu_lidar.rotation().matrix().transpose()),
            1e-12);
}

TEST(PointCovariance, WorldTransportWithRightPerturbedPoseMatchesMonteCarlo) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  const core::SO3 R = core::SO3::exp(Vec3(0.4, 0.9, -1.3));
  const Vec3 t(5.0, -2.0, 1.0);
  const Vec3 p_imu(6.0, -2.0, 1.5);
  const Mat3 cov_imu = lidar_point_covariance(p_imu, LidarNoise{0.02, 0.2});
  // Anisotropic rotation uncertainty with rotation/position correlation: a left-perturbation
  // or a dropped cross term would disagree.
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  A.diagonal() << 0.02, 0.004, 0.01, 0.03, 0.05, 0.02;
  A(3, 0) = 0.02;
  A(5, 2) = -0.01;
  const Mat6 P_pose = A * A.transpose();
  const Eigen::Matrix<double, 6, 6> Lp = P_pose.llt().matrixL();
  const Mat3 Lm = cov_imu.llt().matrixL();
  std::vector<Vec3> xs;
  for (int i = 0; i < 40000; ++i) {
    Eigen::Matrix<double, 6, 1> z;
    for (int k = 0; k < 6; ++k)
      z(k) = g(rng);
    const Eigen::Matrix<double, 6, 1> delta = Lp * z;
    const Vec3 m = Lm * Vec3(g(rng), g(rng), g(rng));
    const core::SO3 Rp = R.boxplus(delta.head<3>());  // R Exp(δθ), state.hpp
    xs.push_back(Rp * (p_imu + m) + t + delta.tail<3>());
  }
  const Mat3 emp = empirical_cov(xs);
  const Mat3 an = world_point_covariance(p_imu, cov_imu, R, P_pose);
  EXPECT_LT(rel_err(emp, an), 0.04) << emp << "\nvs\n" << an;
  // Without the cross terms the prediction is off by far more than the sampling error.
  Mat6 P_nocross = P_pose;
  P_nocross.topRightCorner<3, 3>().setZero();
  P_nocross.bottomLeftCorner<3, 3>().setZero();
  EXPECT_GT(rel_err(world_point_covariance(p_imu, cov_imu, R, P_nocross), an), 0.1);
  // A left-perturbation transport (Exp(δθ) R, J = −[R p_I]×) disagrees: the convention matters.
  const Mat3 Al = -core::hat(R * p_imu);
  const Mat3 Al_tp = Al * P_pose.topRightCorner<3, 3>();
  const Mat3 left = R.matrix() * cov_imu * R.matrix().transpose() +
                    Al * P_pose.topLeftCorner<3, 3>() * Al.transpose() +
                    P_pose.bottomRightCorner<3, 3>() + Al_tp + Al_tp.transpose();
  EXPECT_GT(rel_err(left, emp), 0.1);
  // The Jacobian form agrees with the closed form.
  const Mat36 J = world_point_pose_jacobian(p_imu, R);
  const Mat3 via_j = R.matrix() * cov_imu * R.matrix().transpose() + J * P_pose * J.transpose();
  EXPECT_LT(rel_err(via_j, an), 1e-12);
}

TEST(PointCovariance, BeliefOverloadUsesThePoseBlocks) {
  Belief b;
  b.x.R_world_imu = core::SO3::exp(Vec3(0.1, -0.2, 0.3));
  b.x.p_world_imu = Vec3(1, 2, 3);
  b.P.setIdentity();
  b.P *= 1e-4;
  b.P(kRot, kPos + 1) = b.P(kPos + 1, kRot) = 3e-5;
  b.P(kVel, kVel) = 100.0;  // must not leak in
  const core::SE3 T_il(core::SO3::exp(Vec3(0, 0.1, 0)), Vec3(0.1, 0, 0));
  const LidarNoise noise;
  const Vec3 p_imu(4, 1, -1);
  const Mat3 expected = world_point_covariance(p_imu, imu_point_covariance(p_imu, T_il, noise),
                                               b.x.R_world_imu, b.P.topLeftCorner<6, 6>());
  EXPECT_LT((world_point_covariance(p_imu, T_il, noise, b) - expected).norm(), 1e-18);
}

TEST(PointCovariance, ParsesNoiseSectionAndRejectsUnknownKeys) {
  const auto ok = core::ConfigNode::from_string("range_std_m: 0.03\nbearing_std_deg: 0.1\n", "t");
  const LidarNoise n = parse_lidar_noise(ok);
  EXPECT_DOUBLE_EQ(n.range_std_m, 0.03);
  EXPECT_DOUBLE_EQ(n.bearing_std_deg, 0.1);
  const auto bad = core::ConfigNode::from_string("range_std: 0.03\n", "t");
  EXPECT_THROW(parse_lidar_noise(bad), core::ConfigError);
  const auto neg = core::ConfigNode::from_string("range_std_m: -1\n", "t");
  EXPECT_THROW(parse_lidar_noise(neg), core::ConfigError);
}
