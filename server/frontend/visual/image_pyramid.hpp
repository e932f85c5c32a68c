// Grayscale image pyramids and 8×8 patch sampling for the photometric update. Level 0 is the
// input image as float (intensities 0–255); level l+1 is the 2×2 box average of level l, so a
// level-0 pixel position u (pixel centres at integers) is at (u + 0.5) / 2^l − 0.5 on level l.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "frontend/visual/visual_config.hpp"

namespace rmgs::frontend {

class ImagePyramid {
 public:
  // Builds `levels` (≥ 1) levels from a single-channel CV_8U or CV_32F image on the 0–255
  // scale; a level is made only while both sides stay ≥ 2 × kPatchSize. Reuses the buffers
  // of a previous build of the same size. Throws std::invalid_argument on an empty or
  // multi-channel image or another depth.
  void build(const cv::Mat& image, int levels);

  int levels() const { return static_cast<int>(levels_.size()); }
  bool empty() const { return levels_.empty(); }
  // CV_32FC1, continuous.
  const cv::Mat& level(int l) const { return levels_[static_cast<std::size_t>(l)]; }
  int width() const { return empty() ? 0 : levels_[0].cols; }
  int height() const { return empty() ? 0 : levels_[0].rows; }

 private:
  std::vector<cv::Mat> levels_;
};

// Level-0 pixel position to level-l position (see the file comment).
inline Eigen::Vector2d to_level(const Eigen::Vector2d& u0, int level) {
  const double s = 1.0 / double(1 << level);
  return Eigen::Vector2d((u0.x() + 0.5) * s - 0.5, (u0.y() + 0.5) * s - 0.5);
}

// The 8×8 patch centred on (x, y) samples positions (x + i − 3.5, y + j − 3.5), i, j in
// 0..7 (row-major, j the row). True when the bilinear samples of the patch and a one-pixel
// ring around it (for central-difference gradients) lie inside `img`.
bool patch_fits(const cv::Mat& img, double x, double y);

// Bilinear samples of the patch into out[kPatchArea]. False (out untouched) unless it fits.
bool sample_patch(const cv::Mat& img, double x, double y, float* out);

// The patch and its central-difference gradients (intensity per level pixel) into
// I, gx, gy[kPatchArea]. False (outputs untouched) unless it fits. No allocation.
bool sample_patch_gradients(const cv::Mat& img, double x, double y, float* I, float* gx, float* gy);

// The kRefSide² window centred on (x, y): bilinear samples at (x + i − (kRefSide − 1)/2, …),
// row-major, into out[kRefArea]. False (out untouched) unless all samples lie inside `img`.
bool sample_window(const cv::Mat& img, double x, double y, float* out);
bool window_fits(const cv::Mat& img, double x, double y);

// Bilinear value of a stored window at window coordinates (wx, wy) ∈ [0, kRefSide − 1]²
// (within 1e-6, clamped). False outside.
bool window_value(const float* window, double wx, double wy, float* out);

// Shi-Tomasi score at integer pixel (x, y) of a CV_32F image: the smaller eigenvalue of the
// mean structure tensor of central-difference gradients over the 5×5 window, intensity²/px².
// 0 when the window (plus its gradient ring) leaves the image.
double shi_tomasi_score(const cv::Mat& img, int x, int y);

}  // namespace rmgs::frontend
