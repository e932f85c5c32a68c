#include "sim/camera_effects.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"

namespace rmgs::sim {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw core::InputError("camera realism: " + what);
}

double cos4(double radius_px, double focal_px) {
  const double c = std::cos(std::atan(radius_px / focal_px));
  return c * c * c * c;
}

}  // namespace

bool any_camera_effect(const CameraEffects& e) {
  return e.rolling_shutter_readout_ms != 0 || e.exposure_time_ms != 0 ||
         e.auto_exposure_step_db != 0 || e.vignetting_corner_falloff != 0 || e.jpeg_quality != 0 ||
         e.sky_gain != 0;
}

void validate_camera_effects(const CameraEffects& e, double frame_period_s) {
  const double period_ms = frame_period_s * 1e3;
  const auto in = [](double v, double lo, double hi) {
    return std::isfinite(v) && v >= lo && v <= hi;
  };
  require(in(e.rolling_shutter_readout_ms, 0, period_ms),
          "rolling_shutter_readout_ms must be in [0, the frame period " +
              std::to_string(period_ms) + " ms]");
  require(in(e.exposure_time_ms, 0, period_ms),
          "exposure_time_ms must be in [0, the frame period " + std::to_string(period_ms) + " ms]");
  require(in(e.auto_exposure_step_db, 0, 20), "auto_exposure_step_db must be in [0, 20] dB");
  require(std::isfinite(e.vignetting_corner_falloff) && e.vignetting_corner_falloff >= 0 &&
              e.vignetting_corner_falloff < 1,
          "vignetting_corner_falloff must be in [0, 1)");
  require(in(e.jpeg_quality, 0, 100) && e.jpeg_quality == std::round(e.jpeg_quality),
          "jpeg_quality must be an integer in [0, 100] (0: the preset's)");
  require(in(e.sky_gain, 0, 1e3), "sky_gain must be in [0, 1000] (0: 1)");
}

int motion_blur_sub_exposures(double motion_px) {
  if (!(motion_px > 1)) return 1;  // also NaN: a sharp frame
  return static_cast<int>(std::min<double>(kMaxSubExposures, std::ceil(motion_px)));
}

cv::Mat vignetting_factors(const sensors::CameraIntrinsics& K, double corner_falloff) {
  const int W = static_cast<int>(K.width), H = static_cast<int>(K.height);
  const double f = std::sqrt(K.fx * K.fy);
  double corner = 0;
  for (const double x : {-0.5, W - 0.5})
    for (const double y : {-0.5, H - 0.5})
      corner = std::max(corner, std::hypot(x - K.cx, y - K.cy));
  const double loss_corner = 1 - cos4(corner, f);
  cv::Mat factors(H, W, CV_32FC1);
  for (int row = 0; row < H; ++row) {
    float* out = factors.ptr<float>(row);
    for (int col = 0; col < W; ++col) {
      const double loss = 1 - cos4(std::hypot(col - K.cx, row - K.cy), f);
      out[col] = static_cast<float>(1 - corner_falloff * loss / loss_corner);
    }
  }
  return factors;
}

double AutoExposure::update(double mean_luminance) {
  if (!(mean_luminance > 0)) return gain_db();  // a black frame: nothing to meter
  if (reference_ == 0) reference_ = mean_luminance;
  const double target_db = 20 * std::log10(reference_ / mean_luminance);
  const double off = target_db - gain_db();
  if (std::abs(off) > 0.75 * step_db_) steps_ += off > 0 ? 1 : -1;
  return gain_db();
}

double metered_luminance(const cv::Mat& linear) {
  CV_Assert(linear.type() == CV_32FC3);
  double sum = 0;
  for (int row = 0; row < linear.rows; ++row) {
    const cv::Vec3f* p = linear.ptr<cv::Vec3f>(row);
    for (int col = 0; col < linear.cols; ++col) {
      const auto c = [&](int ch) { return std::min(1.0f, std::max(0.0f, p[col][ch])); };
      sum += 0.2126 * c(0) + 0.7152 * c(1) + 0.0722 * c(2);
    }
  }
  return linear.total() ? sum / static_cast<double>(linear.total()) : 0.0;
}

}  // namespace rmgs::sim
