// Masked training losses (PAPER.md "Optimization": every loss inside M_int):
//   L = λrgb · L1(rgb) + λssim · (1 − SSIM(rgb)) + λdepth · L1(depth).
//
// Conventions shared by every function here:
// - Images are ImageViewT (image_view.hpp): RGB interleaved float in [0, 1] (linear), depth
//   in metres, one channel. Prediction and target must have the same dimensions, the mask
//   (if not empty) the same width and height; otherwise std::invalid_argument.
// - The mask selects the pixels that count; an empty mask means all pixels.
// - Gradients ACCUMULATE: when `grad` is not null it must hold pred.size() values and
//   receives grad[i] += grad_weight * dL/dpred[i]. Several terms can so share one buffer,
//   each with its own weight. Pixels outside the mask receive exactly 0.
// - A loss with nothing to average (empty mask, no valid depth) is 0 with zero gradient.
// - Instantiated for float (training) and double (gradient checks).
#pragma once

#include "render/image_view.hpp"

namespace rmgs::render {

namespace detail {
// Throws std::invalid_argument unless pred, target and mask agree in size (what names the
// loss in the message).
void check_loss_inputs(const char* what, int pw, int ph, int pc, int tw, int th, int tc,
                       const MaskView& mask);
}  // namespace detail

// Mean of |pred − target| over masked pixels × channels. d|x|/dx at x = 0 is taken as 0
// (torch's sign(0)).
template <class T>
T l1_loss(const ImageViewT<T>& pred, const ImageViewT<T>& target, const MaskView& mask,
          T* grad = nullptr, T grad_weight = T(1));

// L1 on one-channel depth, averaged over the masked pixels whose target depth is a valid
// measurement: target > 0 (0 = no measurement; negative or NaN targets are ignored too).
template <class T>
T depth_l1_loss(const ImageViewT<T>& pred, const ImageViewT<T>& target, const MaskView& mask,
                T* grad = nullptr, T grad_weight = T(1));

// SSIM as in the reference 3DGS (utils/loss_utils.py): per channel, 11-tap Gaussian window
// (σ = 1.5, normalized to sum 1), moments by a 'same' convolution with ZERO padding (torch
// conv2d padding = 5), C1 = 0.01², C2 = 0.03²:
//   S = (2 μx μy + C1)(2 σxy + C2) / ((μx² + μy² + C1)(σx² + σy² + C2)).
// Returns the mean of S over masked pixels × channels (x = pred, y = target); the loss is
// 1 − ssim() (1 when no pixel is inside the mask). Pixels outside the mask are treated exactly like
// the padding beyond the image border: both images are taken as 0 there before filtering, so they
// neither change the value nor receive gradient; with an empty mask this is exactly the reference.
// With `grad`, accumulates grad_weight * d(1 − SSIM)/dpred (the exact backward: through
// the filtered moments, then the transposed convolution). Requires channels >= 1.
// Separable and multi-threaded (TBB) over rows; thread-safe. Keeps up to 4 scratch
// workspaces between calls (5 planes per channel: ~20 MB at 640x512x3 float).
template <class T>
T ssim(const ImageViewT<T>& pred, const ImageViewT<T>& target, const MaskView& mask,
       T* grad = nullptr, T grad_weight = T(1));

// The 11 window taps (σ = 1.5, sum 1), exposed for tests.
template <class T>
const T* ssim_window();
constexpr int kSsimRadius = 5;

struct LossWeights {
  double rgb = 0.8;    // λrgb: 3DGS uses (1 − λ_dssim) L1 with λ_dssim = 0.2
  double ssim = 0.2;   // λssim: 3DGS lambda_dssim
  double depth = 0.1;  // λdepth: ours (not given in the paper); depth in metres
};

template <class T>
struct LossTermsT {
  T l1 = 0;        // L1(rgb)
  T ssim = 1;      // mean SSIM (the term is 1 − ssim)
  T depth_l1 = 0;  // L1(depth); 0 when no depth was given
  T total = 0;     // λrgb · l1 + λssim · (1 − ssim) + λdepth · depth_l1
};

// The combined loss. A term whose weight is 0 is not computed (its field keeps its
// default); the depth term is skipped too when pred_depth or target_depth is empty.
// grad_rgb (pred_rgb.size()) and grad_depth (pred_depth.size()) may be null; they
// accumulate grad_weight * dtotal/dpred.
template <class T>
LossTermsT<T> combined_loss(const ImageViewT<T>& pred_rgb, const ImageViewT<T>& target_rgb,
                            const ImageViewT<T>& pred_depth, const ImageViewT<T>& target_depth,
                            const MaskView& mask, const LossWeights& weights, T* grad_rgb = nullptr,
                            T* grad_depth = nullptr, T grad_weight = T(1));

using LossTerms = LossTermsT<float>;

}  // namespace rmgs::render
