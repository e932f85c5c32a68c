#include "frontend/camera_image.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "core/error.hpp"

namespace rmgs::frontend {

ImageUndistorter::ImageUndistorter(const sensors::CameraIntrinsics& K) : K_(K) {
  bool any = false;
  for (double d : K.distortion)
    any = any || d != 0;
  if (!any) return;
  const cv::Matx33d Kc(K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1);
  const cv::Mat dist = (cv::Mat_<double>(1, 5) << K.distortion[0], K.distortion[1], K.distortion[2],
                        K.distortion[3], K.distortion[4]);
  // The same K on both sides: undistorted images keep the calibration's pinhole model.
  cv::initUndistortRectifyMap(Kc, dist, cv::noArray(), Kc, cv::Size(int(K.width), int(K.height)),
                              CV_32FC1, map_x_, map_y_);
}

cv::Mat ImageUndistorter::rgb(const sensors::CameraImage& im) const {
  cv::Mat out;
  using E = sensors::ImageEncoding;
  switch (im.encoding) {
    case E::kJpeg:
    case E::kPng: {
      const cv::Mat buf(1, int(im.data.size()), CV_8UC1, const_cast<std::uint8_t*>(im.data.data()));
      const cv::Mat bgr = cv::imdecode(buf, cv::IMREAD_COLOR);
      if (bgr.empty())
        throw core::InputError(std::string("camera image: cannot decode ") +
                               to_string(im.encoding));
      cv::cvtColor(bgr, out, cv::COLOR_BGR2RGB);
      break;
    }
    case E::kRgb8:
    case E::kBgr8:
    case E::kMono8: {
      const int ch = im.encoding == E::kMono8 ? 1 : 3;
      if (im.data.size() != std::size_t(im.width) * im.height * ch)
        throw core::InputError("camera image: " + std::to_string(im.data.size()) + " bytes for " +
                               std::to_string(im.width) + "x" + std::to_string(im.height) + " " +
                               to_string(im.encoding));
      const cv::Mat raw(int(im.height), int(im.width), ch == 1 ? CV_8UC1 : CV_8UC3,
                        const_cast<std::uint8_t*>(im.data.data()));
      if (im.encoding == E::kRgb8) out = raw.clone();
      if (im.encoding == E::kBgr8) cv::cvtColor(raw, out, cv::COLOR_BGR2RGB);
      if (im.encoding == E::kMono8) cv::cvtColor(raw, out, cv::COLOR_GRAY2RGB);
      break;
    }
  }
  if (out.cols != int(K_.width) || out.rows != int(K_.height))
    throw core::InputError("camera image: " + std::to_string(out.cols) + "x" +
                           std::to_string(out.rows) + " but the sensor config says " +
                           std::to_string(K_.width) + "x" + std::to_string(K_.height));
  if (identity()) return out;
  cv::Mat und;
  cv::remap(out, und, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return und;
}

bool project_pinhole(const sensors::CameraIntrinsics& K, const core::Vec3& p, double near_m,
                     double* u, double* v) {
  if (!(p.z() > near_m)) return false;
  *u = K.fx * p.x() / p.z() + K.cx;
  *v = K.fy * p.y() / p.z() + K.cy;
  return *u >= 0 && *v >= 0 && *u <= double(K.width) - 1 && *v <= double(K.height) - 1;
}

std::vector<float> depth_image(const sensors::CameraIntrinsics& K, const core::SE3& T_cw,
                               const std::vector<core::Vec3>& pts) {
  std::vector<float> depth(std::size_t(K.width) * K.height, 0.f);
  for (const core::Vec3& pw : pts) {
    const core::Vec3 pc = T_cw * pw;
    double u, v;
    if (!project_pinhole(K, pc, 0.05, &u, &v)) continue;
    float& d = depth[std::size_t(std::lround(v)) * K.width + std::size_t(std::lround(u))];
    if (d == 0.f || pc.z() < d) d = float(pc.z());
  }
  return depth;
}

void color_points(const cv::Mat& rgb, const sensors::CameraIntrinsics& K, const core::SE3& T_cw,
                  const std::vector<core::Vec3>& pts, const std::vector<float>& depth,
                  double occlusion_m, std::vector<std::array<std::uint8_t, 3>>* colors,
                  std::vector<std::uint8_t>* colored) {
  colors->assign(pts.size(), {0, 0, 0});
  colored->assign(pts.size(), 0);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const core::Vec3 pc = T_cw * pts[i];
    double u, v;
    if (!project_pinhole(K, pc, 0.05, &u, &v)) continue;
    const std::size_t pix = std::size_t(std::lround(v)) * K.width + std::size_t(std::lround(u));
    if (!depth.empty() && depth[pix] > 0 && pc.z() > depth[pix] + occlusion_m) continue;
    const int x0 = std::min(int(u), int(K.width) - 2), y0 = std::min(int(v), int(K.height) - 2);
    const double fx = u - x0, fy = v - y0;
    for (int c = 0; c < 3; ++c) {
      const double a = rgb.at<cv::Vec3b>(y0, x0)[c], b = rgb.at<cv::Vec3b>(y0, x0 + 1)[c];
      const double e = rgb.at<cv::Vec3b>(y0 + 1, x0)[c], f = rgb.at<cv::Vec3b>(y0 + 1, x0 + 1)[c];
      const double val = (1 - fy) * ((1 - fx) * a + fx * b) + fy * ((1 - fx) * e + fx * f);
      (*colors)[i][c] = static_cast<std::uint8_t>(std::lround(std::clamp(val, 0.0, 255.0)));
    }
    (*colored)[i] = 1;
  }
}

}  // namespace rmgs::frontend
