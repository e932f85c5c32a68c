#include "frontend/visual/visual_update.hpp"

#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace rmgs::frontend {

VisualUpdate::VisualUpdate(const VisualConfig& config, const sensors::CameraIntrinsics& intrinsics,
                           const core::SE3& T_imu_camera, double readout_s)
    : readout_s_(readout_s),
      config_(config),
      camera_(intrinsics, T_imu_camera),
      map_(config),
      photometric_(config) {
  if (!(readout_s >= 0 && readout_s <= 1))
    throw std::invalid_argument("VisualUpdate: rolling-shutter readout must be in [0, 1] s");
}

bool VisualUpdate::prepare(const cv::Mat& image) {
  const bool gray = image.type() == CV_8UC1 || image.type() == CV_32FC1;
  if (image.empty() || !(gray || image.type() == CV_8UC3) || image.cols != camera_.width() ||
      image.rows != camera_.height()) {
    pyr_data_ = nullptr;
    return false;
  }
  if (image.data == pyr_data_ && image.size() == pyr_size_ && !pyr_.empty()) return true;
  if (gray) {
    pyr_.build(image, config_.pyramid_levels);
  } else {
    cv::cvtColor(image, gray_, cv::COLOR_RGB2GRAY);
    pyr_.build(gray_, config_.pyramid_levels);
  }
  pyr_data_ = image.data;
  pyr_size_ = image.size();
  return true;
}

VisualUpdateStats VisualUpdate::update(const cv::Mat& image, Belief& belief, const cv::Mat& depth,
                                       const core::Vec3& omega_imu,
                                       double scheduled_time_correction_s,
                                       bool estimate_calibration) {
  if (!prepare(image)) {
    VisualUpdateStats st;
    st.map_points = static_cast<int>(map_.size());
    return st;
  }
  return photometric_.update(pyr_, camera_, map_, belief, depth,
                             RowMotion{readout_s_, omega_imu, scheduled_time_correction_s},
                             estimate_calibration);
}

VisualMapAddStats VisualUpdate::add_frame(const cv::Mat& image, const NavState& x,
                                          const std::vector<core::Vec3>& world_points,
                                          const core::Vec3& omega_imu,
                                          double scheduled_time_correction_s) {
  if (!prepare(image)) {
    map_.add_frame(ImagePyramid(), camera_, x, nullptr, 0);  // still ends the frame
    return {};
  }
  VisualMapAddStats st =
      map_.add_frame(pyr_, camera_, x, world_points.data(), world_points.size(),
                     RowMotion{readout_s_, omega_imu, scheduled_time_correction_s});
  pyr_data_ = nullptr;  // the caller may reuse the buffer for the next frame
  return st;
}

}  // namespace rmgs::frontend
