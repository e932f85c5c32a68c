// L1 and depth-L1 losses, the combined loss, and the shared input check (losses.hpp).
#include <cmath>

#include "render/losses.hpp"

namespace rmgs::render {

namespace detail {
void check_loss_inputs(const char* what, int pw, int ph, int pc, int tw, int th, int tc,
                       const MaskView& mask) {
  const auto dims = [](int w, int h, int c) {
    return std::to_string(w) + "x" + std::to_string(h) + "x" + std::to_string(c);
  };
  if (pw < 0 || ph < 0 || pc < 1)
    throw std::invalid_argument(std::string(what) + ": bad prediction size " + dims(pw, ph, pc));
  if (pw != tw || ph != th || pc != tc)
    throw std::invalid_argument(std::string(what) + ": prediction " + dims(pw, ph, pc) +
                                " vs target " + dims(tw, th, tc));
  if (!mask.empty() && (mask.width != pw || mask.height != ph))
    throw std::invalid_argument(std::string(what) + ": mask " + std::to_string(mask.width) + "x" +
                                std::to_string(mask.height) + " vs image " + dims(pw, ph, pc));
}
}  // namespace detail

namespace {

// Shared body of both L1 losses: `valid(pixel)` adds the depth "has a measurement" test.
template <class T, class Valid>
T masked_l1(const ImageViewT<T>& pred, const ImageViewT<T>& target, const MaskView& mask, T* grad,
            T grad_weight, Valid valid) {
  const std::size_t n = pred.pixels();
  const int c = pred.channels;
  // Count first so the gradient can be written in one pass with its final scale.
  std::size_t count = 0;
  for (std::size_t p = 0; p < n; ++p)
    count += (mask.inside(p) && valid(p)) ? 1 : 0;
  if (count == 0) return T(0);
  const T inv = T(1) / T(count * std::size_t(c));
  double sum = 0;  // double: float sums over ~1e6 terms lose digits
  for (std::size_t p = 0; p < n; ++p) {
    if (!mask.inside(p) || !valid(p)) continue;
    for (int k = 0; k < c; ++k) {
      const std::size_t i = p * c + k;
      const T d = pred.data[i] - target.data[i];
      sum += double(std::abs(d));
      if (grad) grad[i] += grad_weight * inv * T((d > T(0)) - (d < T(0)));
    }
  }
  return T(sum) * inv;
}

}  // namespace

template <class T>
T l1_loss(const ImageViewT<T>& pred, const ImageViewT<T>& target, const MaskView& mask, T* grad,
          T grad_weight) {
  detail::check_loss_inputs("l1_loss", pred.width, pred.height, pred.channels, target.width,
                            target.height, target.channels, mask);
  return masked_l1(pred, target, mask, grad, grad_weight, [](std::size_t) { return true; });
}

template <class T>
T depth_l1_loss(const ImageViewT<T>& pred, const ImageViewT<T>& target, const MaskView& mask,
                T* grad, T grad_weight) {
  detail::check_loss_inputs("depth_l1_loss", pred.width, pred.height, pred.channels, target.width,
                            target.height, target.channels, mask);
  if (pred.channels != 1)
    throw std::invalid_argument("depth_l1_loss: depth must have 1 channel, got " +
                                std::to_string(pred.channels));
  // !(x > 0) also rejects NaN.
  return masked_l1(pred, target, mask, grad, grad_weight,
                   [&](std::size_t p) { return target.data[p] > T(0); });
}

template <class T>
LossTermsT<T> combined_loss(const ImageViewT<T>& pred_rgb, const ImageViewT<T>& target_rgb,
                            const ImageViewT<T>& pred_depth, const ImageViewT<T>& target_depth,
                            const MaskView& mask, const LossWeights& w, T* grad_rgb, T* grad_depth,
                            T grad_weight) {
  LossTermsT<T> out;
  const T wr = T(w.rgb), ws = T(w.ssim), wd = T(w.depth);
  if (wr != T(0)) {
    out.l1 = l1_loss(pred_rgb, target_rgb, mask, grad_rgb, grad_weight * wr);
    out.total += wr * out.l1;
  }
  if (ws != T(0)) {
    out.ssim = ssim(pred_rgb, target_rgb, mask, grad_rgb, grad_weight * ws);
    out.total += ws * (T(1) - out.ssim);
  }
  if (wd != T(0) && !pred_depth.empty() && !target_depth.empty()) {
    out.depth_l1 = depth_l1_loss(pred_depth, target_depth, mask, grad_depth, grad_weight * wd);
    out.total += wd * out.depth_l1;
  }
  return out;
}

#define RMGS_INSTANTIATE(T)                                                                        \
  template T l1_loss<T>(const ImageViewT<T>&, const ImageViewT<T>&, const MaskView&, T*, T);       \
  template T depth_l1_loss<T>(const ImageViewT<T>&, const ImageViewT<T>&, const MaskView&, T*, T); \
  template LossTermsT<T> combined_loss<T>(const ImageViewT<T>&, const ImageViewT<T>&,              \
                                          const ImageViewT<T>&, const ImageViewT<T>&,              \
                                          const MaskView&, const LossWeights&, T*, T*, T);
RMGS_INSTANTIATE(float)
RMGS_INSTANTIATE(double)
#undef RMGS_INSTANTIATE

}  // namespace rmgs::render
