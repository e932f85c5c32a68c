// A Livox Avia-like non-repetitive rosette scan pattern.
//
// Each of the 6 lasers (Avia's "lines") is deflected by two counter-rotating prisms, so in
// normalized angle space it traces p(t) = ½(e^{i2πf₁t} + e^{i2πf₂t+φ}), a rosette whose
// petals all pass through the centre; an incommensurate f₁/f₂ keeps the pattern from
// repeating, so coverage grows with integration time as on the real sensor. The lasers
// fire in turn (point n is laser n mod 6) and each laser's rosette is rotated by its own
// angle, which interleaves their petals. Normalized (h, v) in the unit disc map to
// ±fov_h/2 horizontally and ±fov_v/2 vertically (Avia: 70.4° × 77.2°, elliptical).
//
// LiDAR frame (Livox): x forward, y left, z up.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace rmgs::sim {

struct LivoxPatternParams {
  double fov_h_deg = 70.4;        // Avia spec: 70.4° horizontal
  double fov_v_deg = 77.2;        // Avia spec: 77.2° vertical
  double point_rate_hz = 240000;  // Avia spec: 240k points/s (first return)
  int lines = 6;                  // Avia: 6 lasers
  double prism1_hz = 97.3;        // incommensurate prism rates (not Livox's, which are
  double prism2_hz = -71.9;       // unpublished): ~17 petals per laser per 100 ms
};

class LivoxPattern {
 public:
  explicit LivoxPattern(const LivoxPatternParams& params = {});

  // Unit direction (LiDAR frame) of point n of the stream, counted from the sensor start;
  // it fires at n / point_rate_hz seconds.
  Eigen::Vector3d direction(std::uint64_t n) const;
  // The laser (line) that fires point n.
  std::uint8_t line(std::uint64_t n) const {
    return static_cast<std::uint8_t>(n % static_cast<std::uint64_t>(params_.lines));
  }
  // Normalized angle-space position in the unit disc (for coverage checks).
  Eigen::Vector2d normalized(std::uint64_t n) const;
  double point_period_s() const { return 1.0 / params_.point_rate_hz; }
  const LivoxPatternParams& params() const { return params_; }

 private:
  LivoxPatternParams params_;
};

}  // namespace rmgs::sim
