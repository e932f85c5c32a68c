#include "sim/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "sim/terrain.hpp"

namespace rmgs::sim {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;
constexpr double kDeg = M_PI / 180.0;

// Whole cycles per loop nearest to a wavelength, so every channel is periodic in u.
double cycles_per_loop(double loop_length, double wavelength) {
  return std::max(1.0, std::round(loop_length / wavelength));
}

// A sin(2πku) and its first three u-derivatives.
void sine(double A, double k, double u, double f[4]) {
  const double w = kTwoPi * k;
  const double s = std::sin(w * u), c = std::cos(w * u);
  f[0] = A * s;
  f[1] = A * w * c;
  f[2] = -A * w * w * s;
  f[3] = -A * w * w * w * c;
}

// f += A sin(2πku), all four entries.
void add_sine(double A, double k, double u, double f[4]) {
  double s[4];
  sine(A, k, u, s);
  for (int i = 0; i < 4; ++i)
    f[i] += s[i];
}

// sin²(πku) = (1 - cos 2πku) / 2 and its first three u-derivatives: a smooth envelope that
// is 0 at every whole cycle and 1 half-way.
void burst_envelope(double k, double u, double h[4]) {
  const double w = kTwoPi * k;
  const double s = std::sin(w * u), c = std::cos(w * u);
  h[0] = 0.5 - 0.5 * c;
  h[1] = 0.5 * w * s;
  h[2] = 0.5 * w * w * c;
  h[3] = -0.5 * w * w * w * s;
}

// f = g h up to the third derivative (Leibniz rule).
void product(const double g[4], const double h[4], double f[4]) {
  f[0] = g[0] * h[0];
  f[1] = g[1] * h[0] + g[0] * h[1];
  f[2] = g[2] * h[0] + 2 * g[1] * h[1] + g[0] * h[2];
  f[3] = g[3] * h[0] + 3 * g[2] * h[1] + 3 * g[1] * h[2] + g[0] * h[3];
}

// Chain rule: time derivatives of f(u(t)) up to second order.
void to_time(const double f[4], double du, double ddu, double out[3]) {
  out[0] = f[0];
  out[1] = f[1] * du;
  out[2] = f[2] * du * du + f[1] * ddu;
}

}  // namespace

struct Trajectory::Channels {
  // [value, d/du, d²/du², d³/du³] of x, y, z, yaw, pitch, roll.
  double x[4], y[4], z[4], yaw[4], pitch[4], roll[4];
};

Trajectory::Trajectory(const TrajectoryParams& params)
    : params_(params), curve_(LoopCurve::fit(params.waypoints, params.harmonics)) {
  const double moving = params.nominal_duration - params.static_duration -
                        0.5 * params.ramp_duration;  // the ramp covers half its duration
  if (!(moving > 0) || !(params.loops > 0) || params.ramp_duration <= 0)
    throw std::invalid_argument("Trajectory: nominal duration too short for static + ramp");
  speed_ = params.loops * curve_.length() / moving;
  const double L = curve_.length();
  k_height_ = cycles_per_loop(L, params.height_wavelength);
  k_bounce_ = cycles_per_loop(L, params.bounce_wavelength);
  k_pitch_ = cycles_per_loop(L, params.pitch_wavelength);
  k_roll_ = cycles_per_loop(L, params.roll_wavelength);
  if (!(params.yaw_wavelength > 0) || !(params.shake_wavelength > 0) ||
      params.yaw_burst_wavelength < 0)
    throw std::invalid_argument("Trajectory: yaw and shake wavelengths must be positive");
  k_yaw_ = cycles_per_loop(L, params.yaw_wavelength);
  k_yaw_burst_ =
      params.yaw_burst_wavelength > 0 ? cycles_per_loop(L, params.yaw_burst_wavelength) : 0;
  k_shake_ = cycles_per_loop(L, params.shake_wavelength);
  if (!(params.ground_slope.cwiseAbs().maxCoeff() <= 0.15))
    throw std::invalid_argument("Trajectory: ground_slope must be within [-0.15, 0.15]");
  if (params.terrain && !params.ground_slope.isZero())
    throw std::invalid_argument("Trajectory: hills and a ground slope do not combine");
  T_scene_world_ = core::SE3(core::SO3(), Eigen::Vector3d(0, 0, params.height));
}

void Trajectory::path_parameter(double t, double& u, double& du, double& ddu, double& dddu) const {
  const double rate = speed_ / curve_.length();  // loops per second at cruise
  const double T = params_.ramp_duration;
  const double tau = (t - params_.static_duration) / T;
  if (tau <= 0) {
    u = du = ddu = dddu = 0;
  } else if (tau < 1) {
    // Speed factor σ(τ) = 10τ³ - 15τ⁴ + 6τ⁵ (smoothstep); u is its integral.
    const double t2 = tau * tau, t3 = t2 * tau, t4 = t3 * tau;
    u = rate * T * (2.5 * t4 - 3.0 * t4 * tau + t4 * t2);
    du = rate * (10 * t3 - 15 * t4 + 6 * t4 * tau);
    ddu = rate / T * (30 * t2 - 60 * t3 + 30 * t4);
    dddu = rate / (T * T) * (60 * tau - 180 * t2 + 120 * t3);
  } else {
    u = rate * (0.5 * T + (t - params_.static_duration - T));
    du = rate;
    ddu = dddu = 0;
  }
}

void Trajectory::channels(double u, Channels& c) const {
  std::array<Eigen::Vector2d, 4> d;
  curve_.eval(u, d);
  for (int k = 0; k < 4; ++k) {
    c.x[k] = d[k].x();
    c.y[k] = d[k].y();
  }
  double h[4], b[4];
  sine(params_.height_amplitude, k_height_, u, h);
  sine(params_.bounce_amplitude, k_bounce_, u, b);
  for (int k = 0; k < 4; ++k)
    c.z[k] = h[k] + b[k];
  c.z[0] += params_.height;
  if (!params_.ground_slope.isZero()) {  // linear in (x, y): so are its derivatives
    for (int k = 0; k < 4; ++k)
      c.z[k] += params_.ground_slope.x() * c.x[k] + params_.ground_slope.y() * c.y[k];
  }
  sine(params_.pitch_amplitude_deg * kDeg, k_pitch_, u, c.pitch);
  sine(params_.roll_amplitude_deg * kDeg, k_roll_, u, c.roll);
  // Yaw follows the road heading atan2(y', x'); its u-derivatives from the curve's.
  const double N = c.x[1] * c.y[2] - c.y[1] * c.x[2];
  const double D = c.x[1] * c.x[1] + c.y[1] * c.y[1];
  const double dN = c.x[1] * c.y[3] - c.y[1] * c.x[3];
  const double dD = 2 * (c.x[1] * c.x[2] + c.y[1] * c.y[2]);
  c.yaw[0] = std::atan2(c.y[1], c.x[1]);
  c.yaw[1] = N / D;
  c.yaw[2] = (dN * D - N * dD) / (D * D);
  c.yaw[3] = 0;  // not needed: angular acceleration uses yaw up to second order
  add_swing_and_shake(u, c);
  add_terrain(u, c);
}

// The third u-derivatives of z, pitch and roll are not used (state() needs two), so the
// terrain leaves them as they are.
void Trajectory::add_terrain(double u, Channels& c) const {
  const Terrain* t = params_.terrain.get();
  if (!t || (!t->has_hills() && !t->has_bumps())) return;  // flat road: bit-identical
  const Terrain::Road r = t->road(u, c.x, c.y);
  const PathJet* jets[3] = {&r.height, &r.pitch, &r.roll};
  double* channels[3] = {c.z, c.pitch, c.roll};
  for (int i = 0; i < 3; ++i) {
    channels[i][0] += jets[i]->v;
    channels[i][1] += jets[i]->d1;
    channels[i][2] += jets[i]->d2;
  }
}

// Only touches the channels when an amplitude is set, so presets without a swing or shake
// keep bit-identical poses.
void Trajectory::add_swing_and_shake(double u, Channels& c) const {
  if (params_.yaw_amplitude_deg != 0) {
    double swing[4];
    sine(params_.yaw_amplitude_deg * kDeg, k_yaw_, u, swing);
    if (k_yaw_burst_ > 0) {
      double envelope[4], g[4] = {swing[0], swing[1], swing[2], swing[3]};
      burst_envelope(k_yaw_burst_, u, envelope);
      product(g, envelope, swing);
    }
    for (int i = 0; i < 4; ++i)
      c.yaw[i] += swing[i];
  }
  if (params_.shake_amplitude_deg != 0) {
    // A walker's rig sways sideways once per stride, nods once per step, and the hand
    // adds a faster tremor; the weights are only chosen to look like one.
    const double A = params_.shake_amplitude_deg * kDeg, k = k_shake_;
    add_sine(A, k, u, c.roll);
    add_sine(0.3 * A, 3 * k, u, c.roll);
    add_sine(A, 2 * k, u, c.pitch);
    add_sine(0.25 * A, 5 * k, u, c.pitch);
    add_sine(0.6 * A, k, u, c.yaw);
    add_sine(0.3 * A, 4 * k, u, c.yaw);
  }
}

TrajectoryState Trajectory::state(double t) const {
  double u, du, ddu, dddu;
  path_parameter(t, u, du, ddu, dddu);
  Channels c;
  channels(u, c);
  double x[3], y[3], z[3], ps[3], th[3], ph[3];
  to_time(c.x, du, ddu, x);
  to_time(c.y, du, ddu, y);
  to_time(c.z, du, ddu, z);
  to_time(c.yaw, du, ddu, ps);
  to_time(c.pitch, du, ddu, th);
  to_time(c.roll, du, ddu, ph);

  TrajectoryState s;
  s.t = t;
  // R = Rz(yaw) Ry(pitch) Rx(roll).
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(ps[0], Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(th[0], Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(ph[0], Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector3d p_scene(x[0], y[0], z[0]);
  s.T_world_imu = core::SE3(core::SO3::from_matrix(R), p_scene - T_scene_world_.translation());
  s.velocity = Eigen::Vector3d(x[1], y[1], z[1]);
  s.acceleration = Eigen::Vector3d(x[2], y[2], z[2]);
  // Body rates of ZYX Euler angles, and their time derivative.
  const double sp = std::sin(th[0]), cp = std::cos(th[0]);
  const double sr = std::sin(ph[0]), cr = std::cos(ph[0]);
  s.angular_velocity = Eigen::Vector3d(ph[1] - ps[1] * sp, th[1] * cr + ps[1] * cp * sr,
                                       -th[1] * sr + ps[1] * cp * cr);
  s.angular_acceleration = Eigen::Vector3d(ph[2] - ps[2] * sp - ps[1] * cp * th[1],
                                           th[2] * cr - th[1] * sr * ph[1] + ps[2] * cp * sr -
                                               ps[1] * sp * th[1] * sr + ps[1] * cp * cr * ph[1],
                                           -th[2] * sr - th[1] * cr * ph[1] + ps[2] * cp * cr -
                                               ps[1] * sp * th[1] * cr - ps[1] * cp * sr * ph[1]);
  return s;
}

core::SE3 Trajectory::pose_world(double t) const {
  return state(t).T_world_imu;
}

core::SE3 Trajectory::pose_scene(double t) const {
  return T_scene_world_ * state(t).T_world_imu;
}

}  // namespace rmgs::sim
