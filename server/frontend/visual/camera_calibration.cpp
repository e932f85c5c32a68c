#include "frontend/visual/camera_calibration.hpp"

#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "core/error.hpp"

namespace rmgs::frontend {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Calls f(key, field, lo, hi) for every numeric field, so that validate() and the parser
// cannot disagree.
template <class Config, class F>
void for_each_numeric(Config& c, F&& f) {
  f("prior_rotation_deg", c.prior_rotation_deg, 1e-4, 30.0);
  f("prior_translation_m", c.prior_translation_m, 1e-5, 1.0);
  f("prior_time_offset_ms", c.prior_time_offset_ms, 1e-3, 500.0);
  f("trace_period_s", c.trace_period_s, 0.0, 3600.0);
  f("settle_s", c.settle_s, 0.0, 3600.0);
}

core::Vec3 sigmas(const StateCov& P, int at, double unit) {
  return P.block<3, 3>(at, at).diagonal().cwiseMax(0.0).cwiseSqrt() / unit;
}

}  // namespace

void validate(const CameraCalibrationConfig& config) {
  for_each_numeric(config, [](const char* key, const auto& v, auto lo, auto hi) {
    if (!(v >= lo && v <= hi))
      throw std::invalid_argument(std::string("CameraCalibrationConfig: ") + key + " not in [" +
                                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
  });
}

CameraCalibrationConfig parse_camera_calibration_config(const core::ConfigNode& s) {
  CameraCalibrationConfig c;
  c.estimate_rotation = s.get_or<bool>("estimate_rotation", c.estimate_rotation);
  c.estimate_translation = s.get_or<bool>("estimate_translation", c.estimate_translation);
  c.estimate_time_offset = s.get_or<bool>("estimate_time_offset", c.estimate_time_offset);
  c.hold_after_reset = s.get_or<bool>("hold_after_reset", c.hold_after_reset);
  for_each_numeric(c, [&](const char* key, auto& v, auto lo, auto hi) {
    using T = std::decay_t<decltype(v)>;
    v = s.get_in_range<T>(key, v, static_cast<T>(lo), static_cast<T>(hi));
  });
  s.check_no_unknown_keys();
  return c;
}

void set_calibration_prior(const CameraCalibrationConfig& c, Belief* belief) {
  NavState& x = belief->x;
  x.camera_rot_correction = core::SO3();
  x.camera_pos_correction.setZero();
  x.camera_time_correction_s = 0;
  const double rot = c.prior_rotation_deg * kDeg, pos = c.prior_translation_m;
  const double dt = c.prior_time_offset_ms * 1e-3;
  Eigen::Matrix<double, kCamDim, 1> var;
  var.head<3>().setConstant(c.estimate_rotation ? rot * rot : kFixedCalibrationVariance);
  var.segment<3>(3).setConstant(c.estimate_translation ? pos * pos : kFixedCalibrationVariance);
  var(6) = c.estimate_time_offset ? dt * dt : kFixedCalibrationVariance;
  set_prior_block<kCamDim>(kCamRot, Eigen::Matrix<double, kCamDim, kCamDim>(var.asDiagonal()),
                           &belief->P);
}

CameraCalibrationSample calibration_sample(const Belief& b, const core::SE3& nominal_T_imu_camera,
                                           core::TimeNs nominal_time_offset_ns) {
  CameraCalibrationSample s;
  s.t = b.x.stamp;
  s.T_imu_camera = nominal_T_imu_camera * b.x.camera_correction();
  s.rotation_deg = b.x.camera_rot_correction.log() / kDeg;
  s.translation_m = b.x.camera_pos_correction;
  s.time_offset_ms = double(nominal_time_offset_ns) * 1e-6 + b.x.camera_time_correction_s * 1e3;
  s.sigma_rotation_deg = sigmas(b.P, kCamRot, kDeg);
  s.sigma_translation_m = sigmas(b.P, kCamPos, 1.0);
  s.sigma_time_offset_ms = std::sqrt(std::max(0.0, b.P(kCamTime, kCamTime))) * 1e3;
  return s;
}

void CameraCalibrationTrace::add(const CameraCalibrationSample& s) {
  latest_ = s;
  if (samples_.empty() || double(s.t - samples_.back().t) * 1e-9 >= period_s_)
    samples_.push_back(s);
}

void write_calibration_csv(const std::string& path, const CameraCalibrationTrace& trace) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "w"), &std::fclose);
  if (!f) throw core::InputError("cannot write the calibration trace " + path);
  std::fprintf(f.get(),
               "t_s,tx,ty,tz,qx,qy,qz,qw,rot_x_deg,rot_y_deg,rot_z_deg,trans_x_m,trans_y_m,"
               "trans_z_m,time_offset_ms,sigma_rot_x_deg,sigma_rot_y_deg,sigma_rot_z_deg,"
               "sigma_trans_x_m,sigma_trans_y_m,sigma_trans_z_m,sigma_time_offset_ms\n");
  std::vector<CameraCalibrationSample> rows = trace.samples();
  if (!trace.empty() && rows.back().t != trace.latest().t) rows.push_back(trace.latest());
  for (const CameraCalibrationSample& s : rows) {
    const core::Vec3 t = s.T_imu_camera.translation();
    const core::Quat q = s.T_imu_camera.rotation().quaternion();
    std::fprintf(f.get(),
                 "%.9f,%.6f,%.6f,%.6f,%.9f,%.9f,%.9f,%.9f,%.5f,%.5f,%.5f,%.6f,%.6f,%.6f,%.4f,"
                 "%.5f,%.5f,%.5f,%.6f,%.6f,%.6f,%.4f\n",
                 double(s.t) * 1e-9, t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w(),
                 s.rotation_deg.x(), s.rotation_deg.y(), s.rotation_deg.z(), s.translation_m.x(),
                 s.translation_m.y(), s.translation_m.z(), s.time_offset_ms,
                 s.sigma_rotation_deg.x(), s.sigma_rotation_deg.y(), s.sigma_rotation_deg.z(),
                 s.sigma_translation_m.x(), s.sigma_translation_m.y(), s.sigma_translation_m.z(),
                 s.sigma_time_offset_ms);
  }
  if (std::ferror(f.get())) throw core::InputError("cannot write the calibration trace " + path);
}

}  // namespace rmgs::frontend
