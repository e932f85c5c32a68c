#include "frontend/visual/visual_update.hpp"

#include <opencv2/imgproc.hpp>

namespace rmgs::frontend {

VisualUpdate::VisualUpdate(const VisualConfig& config, const sensors::CameraIntrinsics& intrinsics,
                           const core::SE3& T_imu_camera)
    : config_(config), camera_(intrinsics, T_imu_camera), map_(config), photometric_(config) {}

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

VisualUpdateStats VisualUpdate::update(const cv::Mat& image, Belief& belief, const cv::Mat& depth) {
  if (!prepare(image)) {
    VisualUpdateStats st;
    st.map_points = static_cast<int>(map_.size());
    return st;
  }
  VisualUpdateStats st = photometric_.update(pyr_, camera_, map_, belief, depth);
  return st;
}

VisualMapAddStats VisualUpdate::add_frame(const cv::Mat& image, const NavState& x,
                                          const std::vector<core::Vec3>& world_points) {
  if (!prepare(image)) {
    map_.add_frame(ImagePyramid(), camera_, x, nullptr, 0);  // still ends the frame
    return {};
  }
  VisualMapAddStats st = map_.add_frame(pyr_, camera_, x, world_points.data(), world_points.size());
  pyr_data_ = nullptr;  // the caller may reuse the buffer for the next frame
  return st;
}

}  // namespace rmgs::frontend
