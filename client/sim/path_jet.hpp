// A value with its first two derivatives along a path parameter u (a truncated Taylor jet).
// The trajectory needs the ground height and the road's attitude under the vehicle, and
// their first two u-derivatives, exactly (the simulated IMU is derived from them): writing
// the height field once over jets gives all three without differentiating it by hand.
#pragma once

#include <cmath>

namespace rmgs::sim {

struct PathJet {
  double v = 0;   // value
  double d1 = 0;  // d/du
  double d2 = 0;  // d²/du²
};

inline PathJet operator+(const PathJet& a, const PathJet& b) {
  return {a.v + b.v, a.d1 + b.d1, a.d2 + b.d2};
}
inline PathJet operator-(const PathJet& a, const PathJet& b) {
  return {a.v - b.v, a.d1 - b.d1, a.d2 - b.d2};
}
inline PathJet operator-(const PathJet& a) {
  return {-a.v, -a.d1, -a.d2};
}
inline PathJet operator*(const PathJet& a, const PathJet& b) {  // Leibniz
  return {a.v * b.v, a.d1 * b.v + a.v * b.d1, a.d2 * b.v + 2 * a.d1 * b.d1 + a.v * b.d2};
}
inline PathJet operator*(double s, const PathJet& a) {
  return {s * a.v, s * a.d1, s * a.d2};
}
inline PathJet operator+(const PathJet& a, double s) {
  return {a.v + s, a.d1, a.d2};
}

// f(g(u)) from f, f', f'' at g's value (chain rule to second order).
inline PathJet compose(const PathJet& g, double f, double f1, double f2) {
  return {f, f1 * g.d1, f2 * g.d1 * g.d1 + f1 * g.d2};
}

// Found by argument-dependent lookup, so templates written for double work on jets.
inline PathJet sin(const PathJet& g) {
  const double s = std::sin(g.v), c = std::cos(g.v);
  return compose(g, s, c, -s);
}
inline PathJet cos(const PathJet& g) {
  const double s = std::sin(g.v), c = std::cos(g.v);
  return compose(g, c, -s, -c);
}
inline PathJet exp(const PathJet& g) {
  const double e = std::exp(g.v);
  return compose(g, e, e, e);
}
inline PathJet atan(const PathJet& g) {
  const double q = 1.0 / (1.0 + g.v * g.v);
  return compose(g, std::atan(g.v), q, -2.0 * g.v * q * q);
}
// 1/√g, for g > 0.
inline PathJet rsqrt(const PathJet& g) {
  const double r = 1.0 / std::sqrt(g.v);
  return compose(g, r, -0.5 * r / g.v, 0.75 * r / (g.v * g.v));
}

}  // namespace rmgs::sim
