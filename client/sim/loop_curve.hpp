// A smooth closed planar curve c(u) = (x(u), y(u)), u periodic with period 1, as a truncated
// Fourier series. Every derivative is analytic, which is what the trajectory needs to give
// exact IMU readings.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

namespace rmgs::sim {

class LoopCurve {
 public:
  // Passes exactly through the closed waypoint polygon (metres; the last point connects
  // to the first) at chord-length parameters, with the least ∫|c'''|² du among curves of
  // `harmonics` harmonics (0: chosen from the waypoint count), so corners are rounded
  // smoothly. The result is moved rigidly so that c(0) = (0, 0) and c'(0) points along +x:
  // the vehicle starts at the origin heading +x.
  static LoopCurve fit(const std::vector<Eigen::Vector2d>& waypoints, int harmonics = 0);

  // d[k] = k-th derivative of c with respect to u at u (k = 0..3), metres per u^k.
  void eval(double u, std::array<Eigen::Vector2d, 4>& d) const;
  Eigen::Vector2d point(double u) const;
  // A point given in the waypoints' frame, moved by the same rigid motion as the curve.
  Eigen::Vector2d from_waypoint_frame(const Eigen::Vector2d& p) const {
    return waypoint_rotation_ * (p - waypoint_origin_);
  }

  // Arc length of one loop (metres), by dense quadrature.
  double length() const { return length_; }
  // Points along the curve about `spacing` metres apart (one loop, not repeating the first).
  std::vector<Eigen::Vector2d> sample(double spacing) const;
  // Largest curvature (1/m) over the loop, for checking a preset is drivable.
  double max_curvature() const;
  int harmonics() const { return harmonics_; }

 private:
  int harmonics_ = 0;
  // Column 0: constant term; column 2k-1: cos(2πku) coefficient; column 2k: sin(2πku).
  Eigen::Matrix<double, 2, Eigen::Dynamic> coeff_;
  double length_ = 0;
  // The rigid motion applied by fit(): curve frame = R (waypoint frame - origin).
  Eigen::Matrix2d waypoint_rotation_ = Eigen::Matrix2d::Identity();
  Eigen::Vector2d waypoint_origin_ = Eigen::Vector2d::Zero();
};

}  // namespace rmgs::sim
