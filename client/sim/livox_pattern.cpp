#include "sim/livox_pattern.hpp"

#include <cmath>

namespace rmgs::sim {
namespace {
constexpr double kTwoPi = 2.0 * M_PI;
}

LivoxPattern::LivoxPattern(const LivoxPatternParams& params) : params_(params) {}

Eigen::Vector2d LivoxPattern::normalized(std::uint64_t n) const {
  // Prism phases in turns; double keeps them exact to ~1e-11 turn over hours of stream.
  const double t = static_cast<double>(n) / params_.point_rate_hz;
  const auto phase = [&](double f) { return kTwoPi * std::fmod(f * t, 1.0); };
  const int laser = line(n);
  const double a1 = phase(params_.prism1_hz);
  const double a2 = phase(params_.prism2_hz) + 0.9 * laser;  // per-laser prism offset
  const double rot = laser * (kTwoPi / params_.lines) + 0.37 * laser;
  const double x = 0.5 * (std::cos(a1) + std::cos(a2));
  const double y = 0.5 * (std::sin(a1) + std::sin(a2));
  const double c = std::cos(rot), s = std::sin(rot);
  return {c * x - s * y, s * x + c * y};
}

Eigen::Vector3d LivoxPattern::direction(std::uint64_t n) const {
  const Eigen::Vector2d p = normalized(n);
  const double h = p.x() * 0.5 * params_.fov_h_deg * M_PI / 180.0;  // left positive
  const double v = p.y() * 0.5 * params_.fov_v_deg * M_PI / 180.0;  // up positive
  return {std::cos(v) * std::cos(h), std::cos(v) * std::sin(h), std::sin(v)};
}

}  // namespace rmgs::sim
