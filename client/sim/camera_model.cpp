#include "sim/camera_model.hpp"

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace rmgs::sim {

namespace {
// blur_px: the translation's image motion is taken against a scene this far away. The ground
// at the image bottom is >= 3.8 m from a camera 1.5 m up (half field of view 21.6°), and
// forward motion moves it by less than f · v / d there: nearer objects get up to 2 px steps.
constexpr double kNearestSceneM = 4.0;
}  // namespace

CameraModel::CameraModel(const RayCaster& caster, const CameraParams& params,
                         const core::SE3& T_imu_camera)
    : params_(params),
      T_imu_camera_(T_imu_camera),
      renderer_(std::make_unique<CameraRenderer>(caster, params.intrinsics)),
      auto_exposure_(params.effects.auto_exposure_step_db) {
  validate_camera_effects(params_.effects, 1.0 / params_.rate_hz);
  if (params_.effects.vignetting_corner_falloff > 0) {
    const cv::Mat f =
        vignetting_factors(params_.intrinsics, params_.effects.vignetting_corner_falloff);
    cv::merge(std::vector<cv::Mat>{f, f, f}, vignetting_);
  }
}

CameraModel::~CameraModel() = default;

sensors::TimeNs CameraModel::period_ns() const {
  return static_cast<sensors::TimeNs>(std::llround(1e9 / params_.rate_hz));
}

double CameraModel::exposure(double t) const {
  const double A = params_.exposure_amplitude, P = params_.exposure_period_s;
  return 1.0 + A * std::sin(2 * M_PI * t / P) + (A / 3) * std::sin(2 * M_PI * t / (0.37 * P));
}

int CameraModel::jpeg_quality() const {
  const double q = params_.effects.jpeg_quality;
  return q > 0 ? static_cast<int>(std::lround(q)) : params_.jpeg_quality;
}

std::vector<core::SE3> CameraModel::row_poses(const Trajectory& trajectory, double t,
                                              std::vector<double>& times) const {
  const double readout_s = params_.effects.rolling_shutter_readout_ms * 1e-3;
  times.clear();
  if (!(readout_s > 0)) {
    times.push_back(t);
    return {trajectory.pose_scene(t) * T_imu_camera_};
  }
  const int H = static_cast<int>(params_.intrinsics.height);
  std::vector<core::SE3> poses;
  poses.reserve(H);
  for (int row = 0; row < H; ++row) {
    times.push_back(t + readout_s * row / H);
    poses.push_back(trajectory.pose_scene(times.back()) * T_imu_camera_);
  }
  return poses;
}

double CameraModel::blur_px(const Trajectory& trajectory, double t) const {
  const TrajectoryState s = trajectory.state(t);
  const double f = std::sqrt(params_.intrinsics.fx * params_.intrinsics.fy);
  const double rate = s.angular_velocity.norm() + s.velocity.norm() / kNearestSceneM;  // rad/s
  return f * rate * params_.effects.exposure_time_ms * 1e-3;
}

cv::Mat CameraModel::develop(const Trajectory& trajectory, double t) {
  const CameraEffects& e = params_.effects;
  ShadingParams shading = params_.shading;
  shading.exposure = static_cast<float>(exposure(t));
  if (e.sky_gain > 0) shading.sky_brightness *= static_cast<float>(e.sky_gain);
  // Motion blur: sub-exposures spread evenly over the exposure, centred on each row's time.
  const double exposure_s = e.exposure_time_ms * 1e-3;
  sub_exposures_ = exposure_s > 0 ? motion_blur_sub_exposures(blur_px(trajectory, t)) : 1;
  cv::Mat linear;
  std::vector<double> times;
  for (int j = 0; j < sub_exposures_; ++j) {
    const double offset = ((j + 0.5) / sub_exposures_ - 0.5) * exposure_s;
    const std::vector<core::SE3> poses = row_poses(trajectory, t + offset, times);
    const cv::Mat L = renderer_->render_linear(poses, shading, times);
    if (linear.empty())
      linear = L;
    else
      linear += L;
  }
  if (sub_exposures_ > 1) linear /= static_cast<double>(sub_exposures_);
  if (!vignetting_.empty()) linear = linear.mul(vignetting_);
  if (e.auto_exposure_step_db > 0) {
    const double gain_db = auto_exposure_.update(metered_luminance(linear));
    linear *= std::pow(10.0, gain_db / 20);
  }
  return CameraRenderer::tone_map(linear);
}

sensors::CameraImage CameraModel::capture(const Trajectory& trajectory, sensors::TimeNs start_stamp,
                                          std::int64_t index) {
  const sensors::TimeNs stamp = start_stamp + index * period_ns();
  const double t = core::to_seconds(stamp - start_stamp);
  cv::Mat rgb;
  if (any_camera_effect(params_.effects)) {
    rgb = develop(trajectory, t);
  } else {  // the ideal camera, exactly as before the effects
    ShadingParams shading = params_.shading;
    shading.exposure = static_cast<float>(exposure(t));
    rgb = renderer_->render(trajectory.pose_scene(t) * T_imu_camera_, shading, nullptr, t);
  }
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  sensors::CameraImage img;
  img.stamp = stamp;
  img.encoding = sensors::ImageEncoding::kJpeg;
  img.width = static_cast<std::uint32_t>(rgb.cols);
  img.height = static_cast<std::uint32_t>(rgb.rows);
  img.held_out = held_out(index);
  // Baseline JPEG with fixed settings: the encoder is deterministic for the same pixels.
  const std::vector<int> opts{cv::IMWRITE_JPEG_QUALITY, jpeg_quality(), cv::IMWRITE_JPEG_OPTIMIZE,
                              0};
  if (!cv::imencode(".jpg", bgr, img.data, opts))
    throw std::runtime_error("camera: JPEG encoding failed");
  return img;
}

}  // namespace rmgs::sim
