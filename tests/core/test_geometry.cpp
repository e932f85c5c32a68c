#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/angle_between.hpp"
#include "core/se3.hpp"

using namespace rmgs::core;

namespace {

Vec3 random_vec(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

}  // namespace

TEST(SO3, ExpLogRoundTripOverAllAngles) {
  std::mt19937_64 rng(1);
  for (int i = 0; i < 500; ++i) {
    Vec3 phi = random_vec(rng, 1.0);
    phi = phi.normalized() * (3.1 * i / 500.0);  // 0 .. 3.1 rad, including the tiny angles
    const Vec3 back = SO3::exp(phi).log();
    EXPECT_LT((back - phi).norm(), 1e-12 + 1e-12 * phi.norm()) << "angle " << phi.norm();
  }
}

TEST(SO3, ExpMatchesEigenAngleAxis) {
  const Vec3 phi(0.3, -0.7, 1.1);
  const Mat3 expected = Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix();
  EXPECT_LT((SO3::exp(phi).matrix() - expected).norm(), 1e-14);
}

TEST(SO3, WxyzOrderAtTheEdges) {
  // 90 degrees about z: w = cos 45°, z = sin 45°.
  const SO3 R = SO3::exp(Vec3(0, 0, M_PI / 2));
  const auto q = R.wxyz();
  EXPECT_NEAR(q[0], std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(q[3], std::sqrt(0.5), 1e-15);
  const SO3 back = SO3::from_wxyz(q);
  EXPECT_LT((back.matrix() - R.matrix()).norm(), 1e-15);
  EXPECT_LT(((R * Vec3(1, 0, 0)) - Vec3(0, 1, 0)).norm(), 1e-15);
}

TEST(SO3, BoxplusBoxminusInverse) {
  std::mt19937_64 rng(2);
  for (int i = 0; i < 100; ++i) {
    const SO3 R = SO3::exp(random_vec(rng, 2.0));
    const Vec3 d = random_vec(rng, 0.5);
    EXPECT_LT((R.boxplus(d).boxminus(R) - d).norm(), 1e-12);
  }
}

TEST(SO3, RightJacobianMatchesFiniteDifferences) {
  std::mt19937_64 rng(3);
  for (double scale : {1e-6, 0.3, 2.5}) {
    const Vec3 phi = random_vec(rng, scale);
    const Mat3 J = so3_right_jacobian(phi);
    const double h = 1e-7;
    Mat3 numeric;
    for (int k = 0; k < 3; ++k) {
      Vec3 d = Vec3::Zero();
      d[k] = h;
      numeric.col(k) = SO3::exp(phi + d).boxminus(SO3::exp(phi)) / h;
    }
    EXPECT_LT((J - numeric).norm(), 1e-6) << "scale " << scale;
    EXPECT_LT((so3_right_jacobian_inverse(phi) * J - Mat3::Identity()).norm(), 1e-10);
    EXPECT_LT((so3_left_jacobian_inverse(phi) * so3_left_jacobian(phi) - Mat3::Identity()).norm(),
              1e-10);
  }
}

TEST(SO3, FromMatrixProjectsNoisyRotation) {
  Mat3 R = SO3::exp(Vec3(0.2, 0.1, -0.4)).matrix();
  R(0, 1) += 1e-4;
  const SO3 P = SO3::from_matrix(R);
  EXPECT_LT((P.matrix() * P.matrix().transpose() - Mat3::Identity()).norm(), 1e-14);
  EXPECT_LT((P.matrix() - R).norm(), 2e-4);
}

TEST(SO3, AngleBetweenResolvesTinyAngles) {
  // 1e-9 rad: acos((trace - 1) / 2) returns 0 there (its argument rounds to 1).
  const SO3 a = SO3::exp(Vec3(0.3, -1.2, 0.8));
  for (const double angle : {1e-9, 1e-6, 1e-3, 1.0, 3.0}) {
    const SO3 b = a * SO3::exp(Vec3(0.6, 0.0, 0.8) * angle);
    EXPECT_NEAR(angle_between(a, b), angle, 1e-15 + 1e-9 * angle) << angle;
    EXPECT_NEAR(angle_between(b, a), angle, 1e-15 + 1e-9 * angle) << angle;
  }
  EXPECT_EQ(angle_between(a, a), 0.0);
}

TEST(SO3, AngleBetweenAReferencePrintedToSixDigits) {
  // A rotation printed with 6 decimals is not orthonormal (RᵀR = I ± 1e-6): the trace
  // against it is off by up to ~1e-6, as much as a 0.08° rotation changes it, so acos of
  // the trace reads noise. Projected (from_matrix), the 0.002° next to it is measured.
  const SO3 truth = SO3::exp(Vec3(0.0023, -0.0017, -0.0122));
  Mat3 printed = truth.matrix();
  for (int i = 0; i < 9; ++i)
    printed(i / 3, i % 3) = std::round(printed(i / 3, i % 3) * 1e6) / 1e6;
  const SO3 estimate = truth * SO3::exp(Vec3(0, 0, 0.002 * M_PI / 180));
  EXPECT_NEAR(angle_between(SO3::from_matrix(printed), estimate) * 180 / M_PI, 0.002, 1e-4);
}

TEST(SO3, AngleBetweenDirectionsOfAnyLength) {
  const Vec3 u(1, 2, -0.5);
  for (const double angle : {1e-10, 1e-5, 0.5, 3.1}) {
    const Vec3 v = 7.0 * (SO3::exp(u.unitOrthogonal() * angle) * u);
    EXPECT_NEAR(angle_between(u, v), angle, 1e-15 + 1e-9 * angle) << angle;
  }
  EXPECT_NEAR(angle_between(u, -u), M_PI, 1e-15);
}

TEST(SE3, ExpLogRoundTrip) {
  std::mt19937_64 rng(4);
  for (int i = 0; i < 200; ++i) {
    Vec6 xi;
    xi.head<3>() = random_vec(rng, 10.0);
    xi.tail<3>() = random_vec(rng, 1.5);
    EXPECT_LT((SE3::exp(xi).log() - xi).norm(), 1e-10);
  }
}

TEST(SE3, ComposeInverseAndPointMapping) {
  const SE3 T_a_b(SO3::exp(Vec3(0.1, 0.2, 0.3)), Vec3(1, 2, 3));
  const SE3 T_b_c(SO3::exp(Vec3(-0.3, 0.0, 0.5)), Vec3(-1, 0.5, 0));
  const Vec3 p_c(0.4, -0.2, 7.0);
  EXPECT_LT(((T_a_b * T_b_c) * p_c - T_a_b * (T_b_c * p_c)).norm(), 1e-12);
  EXPECT_LT((T_a_b.inverse() * (T_a_b * p_c) - p_c).norm(), 1e-12);
  EXPECT_LT(((T_a_b * T_a_b.inverse()).matrix() - Mat4::Identity()).norm(), 1e-14);
  EXPECT_LT((T_a_b.matrix() * p_c.homogeneous() - (T_a_b * p_c).homogeneous()).norm(), 1e-12);
}

TEST(SE3, AdjointMovesPerturbationsAcross) {
  const SE3 T(SO3::exp(Vec3(0.4, -0.1, 0.9)), Vec3(3, -2, 1));
  Vec6 xi;
  xi << 0.1, -0.2, 0.3, 0.05, 0.02, -0.04;
  const SE3 lhs = T * SE3::exp(xi) * T.inverse();
  const SE3 rhs = SE3::exp(T.adjoint() * xi);
  EXPECT_LT((lhs.matrix() - rhs.matrix()).norm(), 1e-12);
}

TEST(SE3, BoxminusOfBoxplus) {
  const SE3 T(SO3::exp(Vec3(1.0, 0.5, -0.2)), Vec3(10, 0, -3));
  Vec6 xi;
  xi << 0.5, 0.1, -0.2, 0.2, -0.1, 0.3;
  EXPECT_LT((T.boxplus(xi).boxminus(T) - xi).norm(), 1e-12);
}
