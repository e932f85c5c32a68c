#include "sim/camera_model.hpp"

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace rmgs::sim {

CameraModel::CameraModel(const RayCaster& caster, const CameraParams& params,
                         const core::SE3& T_imu_camera)
    : params_(params),
      T_imu_camera_(T_imu_camera),
      renderer_(std::make_unique<CameraRenderer>(caster, params.intrinsics)) {}

CameraModel::~CameraModel() = default;

sensors::TimeNs CameraModel::period_ns() const {
  return static_cast<sensors::TimeNs>(std::llround(1e9 / params_.rate_hz));
}

double CameraModel::exposure(double t) const {
  const double A = params_.exposure_amplitude, P = params_.exposure_period_s;
  return 1.0 + A * std::sin(2 * M_PI * t / P) + (A / 3) * std::sin(2 * M_PI * t / (0.37 * P));
}

sensors::CameraImage CameraModel::capture(const Trajectory& trajectory, sensors::TimeNs start_stamp,
                                          std::int64_t index) const {
  const sensors::TimeNs stamp = start_stamp + index * period_ns();
  const double t = core::to_seconds(stamp - start_stamp);
  ShadingParams shading = params_.shading;
  shading.exposure = static_cast<float>(exposure(t));
  const cv::Mat rgb = renderer_->render(trajectory.pose_scene(t) * T_imu_camera_, shading);
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  sensors::CameraImage img;
  img.stamp = stamp;
  img.encoding = sensors::ImageEncoding::kJpeg;
  img.width = static_cast<std::uint32_t>(rgb.cols);
  img.height = static_cast<std::uint32_t>(rgb.rows);
  img.held_out = held_out(index);
  // Baseline JPEG with fixed settings: the encoder is deterministic for the same pixels.
  const std::vector<int> opts{cv::IMWRITE_JPEG_QUALITY, params_.jpeg_quality,
                              cv::IMWRITE_JPEG_OPTIMIZE, 0};
  if (!cv::imencode(".jpg", bgr, img.data, opts))
    throw std::runtime_error("camera: JPEG encoding failed");
  return img;
}

}  // namespace rmgs::sim
