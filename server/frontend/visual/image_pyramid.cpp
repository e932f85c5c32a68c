#include "frontend/visual/image_pyramid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rmgs::frontend {

void ImagePyramid::build(const cv::Mat& image, int levels) {
  if (image.empty() || image.channels() != 1)
    throw std::invalid_argument("ImagePyramid: need a non-empty single-channel image");
  if (image.depth() != CV_8U && image.depth() != CV_32F)
    throw std::invalid_argument("ImagePyramid: image depth must be CV_8U or CV_32F");
  if (levels < 1) throw std::invalid_argument("ImagePyramid: levels < 1");
  int n = 1;
  for (int w = image.cols / 2, h = image.rows / 2; n < levels; w /= 2, h /= 2, ++n)
    if (w < 2 * kPatchSize || h < 2 * kPatchSize) break;
  levels_.resize(static_cast<std::size_t>(n));
  image.convertTo(levels_[0], CV_32F);
  for (int l = 1; l < n; ++l) {
    const cv::Mat& src = levels_[static_cast<std::size_t>(l - 1)];
    cv::Mat& dst = levels_[static_cast<std::size_t>(l)];
    dst.create(src.rows / 2, src.cols / 2, CV_32F);
    for (int y = 0; y < dst.rows; ++y) {
      const float* a = src.ptr<float>(2 * y);
      const float* b = src.ptr<float>(2 * y + 1);
      float* o = dst.ptr<float>(y);
      for (int x = 0; x < dst.cols; ++x)
        o[x] = 0.25f * (a[2 * x] + a[2 * x + 1] + b[2 * x] + b[2 * x + 1]);
    }
  }
}

namespace {

// Origin (integer corner and fraction) of the (kPatchSize+2)² block of bilinear samples that
// covers the patch and its gradient ring: block sample (a, b) is at (x0 + a, y0 + b) with
// x0 = x − 3.5 − 1.
struct BlockOrigin {
  int ix, iy;
  float fx, fy;
};
constexpr int kBlock = kPatchSize + 2;

bool block_origin(const cv::Mat& img, double x, double y, BlockOrigin* o) {
  const double x0 = x - 0.5 * (kPatchSize - 1) - 1.0;
  const double y0 = y - 0.5 * (kPatchSize - 1) - 1.0;
  if (!(x0 >= 0.0 && y0 >= 0.0)) return false;  // also rejects NaN
  const double fx0 = std::floor(x0), fy0 = std::floor(y0);
  // Samples up to x0 + kBlock − 1 read column floor(x0) + kBlock.
  if (fx0 + kBlock > img.cols - 1 || fy0 + kBlock > img.rows - 1) return false;
  o->ix = static_cast<int>(fx0);
  o->iy = static_cast<int>(fy0);
  o->fx = static_cast<float>(x0 - fx0);
  o->fy = static_cast<float>(y0 - fy0);
  return true;
}

// Bilinear samples of rows [first_b, first_b + nb) and columns [first_a, first_a + na) of the
// block into out (row stride na).
void sample_block(const cv::Mat& img, const BlockOrigin& o, int first_a, int na, int first_b,
                  int nb, float* out) {
  const float w00 = (1 - o.fx) * (1 - o.fy), w10 = o.fx * (1 - o.fy);
  const float w01 = (1 - o.fx) * o.fy, w11 = o.fx * o.fy;
  for (int b = 0; b < nb; ++b) {
    const float* r0 = img.ptr<float>(o.iy + first_b + b) + o.ix + first_a;
    const float* r1 = img.ptr<float>(o.iy + first_b + b + 1) + o.ix + first_a;
    float* dst = out + b * na;
    for (int a = 0; a < na; ++a)
      dst[a] = w00 * r0[a] + w10 * r0[a + 1] + w01 * r1[a] + w11 * r1[a + 1];
  }
}

}  // namespace

bool patch_fits(const cv::Mat& img, double x, double y) {
  BlockOrigin o;
  return block_origin(img, x, y, &o);
}

bool sample_patch(const cv::Mat& img, double x, double y, float* out) {
  BlockOrigin o;
  if (!block_origin(img, x, y, &o)) return false;
  sample_block(img, o, 1, kPatchSize, 1, kPatchSize, out);
  return true;
}

bool sample_patch_gradients(const cv::Mat& img, double x, double y, float* I, float* gx,
                            float* gy) {
  BlockOrigin o;
  if (!block_origin(img, x, y, &o)) return false;
  float B[kBlock * kBlock];
  sample_block(img, o, 0, kBlock, 0, kBlock, B);
  for (int j = 0; j < kPatchSize; ++j) {
    const float* row = B + (j + 1) * kBlock + 1;
    for (int i = 0; i < kPatchSize; ++i) {
      const int k = j * kPatchSize + i;
      I[k] = row[i];
      gx[k] = 0.5f * (row[i + 1] - row[i - 1]);
      gy[k] = 0.5f * (row[i + kBlock] - row[i - kBlock]);
    }
  }
  return true;
}

namespace {
bool window_origin(const cv::Mat& img, double x, double y, BlockOrigin* o) {
  const double x0 = x - 0.5 * (kRefSide - 1), y0 = y - 0.5 * (kRefSide - 1);
  if (!(x0 >= 0.0 && y0 >= 0.0)) return false;
  const double fx0 = std::floor(x0), fy0 = std::floor(y0);
  // The last sample, at x0 + kRefSide − 1, reads column floor(x0) + kRefSide.
  if (fx0 + kRefSide > img.cols - 1 || fy0 + kRefSide > img.rows - 1) return false;
  *o = {static_cast<int>(fx0), static_cast<int>(fy0), static_cast<float>(x0 - fx0),
        static_cast<float>(y0 - fy0)};
  return true;
}
}  // namespace

bool window_fits(const cv::Mat& img, double x, double y) {
  BlockOrigin o;
  return window_origin(img, x, y, &o);
}

bool sample_window(const cv::Mat& img, double x, double y, float* out) {
  BlockOrigin o;
  if (!window_origin(img, x, y, &o)) return false;
  sample_block(img, o, 0, kRefSide, 0, kRefSide, out);
  return true;
}

bool window_value(const float* w, double wx, double wy, float* out) {
  constexpr double eps = 1e-6, hi = kRefSide - 1;  // rounding at the edges is accepted
  if (!(wx >= -eps && wy >= -eps && wx <= hi + eps && wy <= hi + eps)) return false;
  wx = std::clamp(wx, 0.0, hi);
  wy = std::clamp(wy, 0.0, hi);
  const int ix = std::min(static_cast<int>(wx), kRefSide - 2);
  const int iy = std::min(static_cast<int>(wy), kRefSide - 2);
  const float fx = static_cast<float>(wx - ix), fy = static_cast<float>(wy - iy);
  const float* r0 = w + iy * kRefSide + ix;
  const float* r1 = r0 + kRefSide;
  *out = (1 - fy) * ((1 - fx) * r0[0] + fx * r0[1]) + fy * ((1 - fx) * r1[0] + fx * r1[1]);
  return true;
}

double shi_tomasi_score(const cv::Mat& img, int x, int y) {
  constexpr int r = 2;
  if (x - r - 1 < 0 || y - r - 1 < 0 || x + r + 1 >= img.cols || y + r + 1 >= img.rows) return 0;
  double sxx = 0, sxy = 0, syy = 0;
  for (int v = y - r; v <= y + r; ++v) {
    const float* row = img.ptr<float>(v);
    const float* up = img.ptr<float>(v - 1);
    const float* dn = img.ptr<float>(v + 1);
    for (int u = x - r; u <= x + r; ++u) {
      const double gx = 0.5 * (row[u + 1] - row[u - 1]);
      const double gy = 0.5 * (dn[u] - up[u]);
      sxx += gx * gx;
      sxy += gx * gy;
      syy += gy * gy;
    }
  }
  constexpr double n = (2 * r + 1) * (2 * r + 1);
  sxx /= n, sxy /= n, syy /= n;
  const double tr = 0.5 * (sxx + syy);
  const double det = sxx * syy - sxy * sxy;
  return tr - std::sqrt(std::max(0.0, tr * tr - det));
}

}  // namespace rmgs::frontend
