#include "sim/loop_curve.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rmgs::sim {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;

// cos(kθ), sin(kθ) for k = 1..K by angle addition (one sincos per evaluation).
void harmonics_at(double u, int K, std::vector<double>& c, std::vector<double>& s) {
  c.resize(K + 1);
  s.resize(K + 1);
  const double c1 = std::cos(kTwoPi * u), s1 = std::sin(kTwoPi * u);
  c[0] = 1;
  s[0] = 0;
  for (int k = 1; k <= K; ++k) {
    c[k] = c[k - 1] * c1 - s[k - 1] * s1;
    s[k] = s[k - 1] * c1 + c[k - 1] * s1;
  }
}

}  // namespace

LoopCurve LoopCurve::fit(const std::vector<Eigen::Vector2d>& waypoints, int harmonics) {
  const int M = static_cast<int>(waypoints.size());
  if (M < 3) throw std::invalid_argument("LoopCurve: need at least 3 waypoints");
  // Chord-length parameters make the speed |c'(u)| roughly uniform along the loop.
  std::vector<double> s(M + 1, 0.0);
  for (int j = 0; j < M; ++j)
    s[j + 1] = s[j] + (waypoints[(j + 1) % M] - waypoints[j]).norm();
  const double total = s[M];
  if (!(total > 0)) throw std::invalid_argument("LoopCurve: degenerate waypoints");

  const int K = harmonics > 0 ? harmonics : std::max(12, M);
  if (2 * K + 1 < M) throw std::invalid_argument("LoopCurve: too few harmonics for the waypoints");
  const int n = 2 * K + 1;
  Eigen::MatrixXd A(M, n);
  Eigen::MatrixXd P(M, 2);
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& w : waypoints)
    mean += w / M;
  std::vector<double> c, sn;
  for (int j = 0; j < M; ++j) {
    harmonics_at(s[j] / total, K, c, sn);
    A(j, 0) = 1;
    for (int k = 1; k <= K; ++k) {
      A(j, 2 * k - 1) = c[k];
      A(j, 2 * k) = sn[k];
    }
    P.row(j) = (waypoints[j] - mean).transpose();
  }
  // Minimum-norm interpolation under the weight (2πk)^6 (the ∫|c'''|² energy); the constant
  // term gets a unit weight so the system stays definite.
  Eigen::VectorXd w_inv(n);
  w_inv(0) = 1.0;
  for (int k = 1; k <= K; ++k)
    w_inv(2 * k - 1) = w_inv(2 * k) = std::pow(kTwoPi * k, -6.0);
  const Eigen::MatrixXd AW = A * w_inv.asDiagonal();
  const Eigen::MatrixXd G = AW * A.transpose();
  const Eigen::MatrixXd lambda = G.colPivHouseholderQr().solve(P);
  Eigen::MatrixXd coeffT = AW.transpose() * lambda;  // n x 2
  coeffT(0, 0) += mean.x();
  coeffT(0, 1) += mean.y();

  LoopCurve curve;
  curve.harmonics_ = K;
  curve.coeff_ = coeffT.transpose();
  // Move so the start is at the origin heading +x (a rigid motion of the coefficients).
  std::array<Eigen::Vector2d, 4> d;
  curve.eval(0.0, d);
  const double heading = std::atan2(d[1].y(), d[1].x());
  Eigen::Matrix2d Rt;
  Rt << std::cos(heading), std::sin(heading), -std::sin(heading), std::cos(heading);
  curve.coeff_.col(0) -= d[0];
  curve.coeff_ = Rt * curve.coeff_;
  curve.waypoint_rotation_ = Rt;
  curve.waypoint_origin_ = d[0];

  // Arc length by the trapezoid rule on |c'| (smooth and periodic: converges very fast).
  const int N = 4096;
  double len = 0;
  for (int i = 0; i < N; ++i) {
    curve.eval(static_cast<double>(i) / N, d);
    len += d[1].norm() / N;
  }
  curve.length_ = len;
  return curve;
}

void LoopCurve::eval(double u, std::array<Eigen::Vector2d, 4>& d) const {
  thread_local std::vector<double> c, s;
  harmonics_at(u, harmonics_, c, s);
  d[0] = coeff_.col(0);
  d[1].setZero();
  d[2].setZero();
  d[3].setZero();
  for (int k = 1; k <= harmonics_; ++k) {
    const double w = kTwoPi * k;
    const Eigen::Vector2d a = coeff_.col(2 * k - 1), b = coeff_.col(2 * k);
    // d/du of (a cos + b sin): w(-a sin + b cos), -w²(a cos + b sin), w³(a sin - b cos).
    const Eigen::Vector2d v0 = a * c[k] + b * s[k];
    const Eigen::Vector2d v1 = b * c[k] - a * s[k];
    d[0] += v0;
    d[1] += w * v1;
    d[2] -= (w * w) * v0;
    d[3] -= (w * w * w) * v1;
  }
}

Eigen::Vector2d LoopCurve::point(double u) const {
  std::array<Eigen::Vector2d, 4> d;
  eval(u, d);
  return d[0];
}

std::vector<Eigen::Vector2d> LoopCurve::sample(double spacing) const {
  const int n = std::max(8, static_cast<int>(std::ceil(length_ / spacing)));
  std::vector<Eigen::Vector2d> out;
  out.reserve(n);
  for (int i = 0; i < n; ++i)
    out.push_back(point(static_cast<double>(i) / n));
  return out;
}

double LoopCurve::max_curvature() const {
  std::array<Eigen::Vector2d, 4> d;
  double kmax = 0;
  for (int i = 0; i < 2048; ++i) {
    eval(i / 2048.0, d);
    const double cross = d[1].x() * d[2].y() - d[1].y() * d[2].x();
    kmax = std::max(kmax, std::abs(cross) / std::pow(d[1].norm(), 3));
  }
  return kmax;
}

}  // namespace rmgs::sim
