// GPU losses (cuda/losses.hpp). Reductions accumulate in double (one atomicAdd per warp),
// as the CPU sums in double. Counts are computed on the device first and read by the
// gradient kernels from device memory, so a loss costs one host sync at the end.
//
// SSIM follows render/ssim_loss.cpp: per channel the five moments μx, μy, E[x²], E[y²],
// E[xy] by a separable 'same' convolution with zero padding (vertical, then horizontal),
// the SSIM map S, and the backward coefficients a = dL/dμx, b = dL/dE[x²], c = dL/dE[xy];
// then dL/dx = G*a + 2x (G*b) + y (G*c) (the window is symmetric, so Gᵀ = G).
#include <cuda_runtime.h>

#include <vector>

#include "cuda/device_math.cuh"
#include "cuda/losses.hpp"

namespace rmgs::cuda {
namespace {

using detail::blocks_for;
using detail::kThreads;
constexpr int R = render::kSsimRadius;
constexpr int kTaps = 2 * R + 1;

struct Window {
  float w[kTaps];
};

__device__ inline bool in_mask(const std::uint8_t* mask, std::size_t p) {
  return mask == nullptr || mask[p] != 0;
}

__device__ inline void warp_add(double v, double* dst) {
  for (int off = 16; off > 0; off >>= 1)
    v += __shfl_down_sync(0xffffffffu, v, off);
  if ((threadIdx.x & 31u) == 0 && v != 0.0) atomicAdd(dst, v);
}
__device__ inline void warp_add(unsigned long long v, unsigned long long* dst) {
  for (int off = 16; off > 0; off >>= 1)
    v += __shfl_down_sync(0xffffffffu, v, off);
  if ((threadIdx.x & 31u) == 0 && v != 0) atomicAdd(dst, v);
}

// counts[0]: mask pixels; counts[1]: mask pixels with a valid depth target (> 0, not NaN).
__global__ void count_kernel(std::size_t n, const std::uint8_t* mask, const float* target_depth,
                             unsigned long long* counts) {
  const std::size_t p = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  const bool in = p < n && in_mask(mask, p);
  warp_add((unsigned long long)(in ? 1 : 0), counts);
  if (target_depth) warp_add((unsigned long long)(in && target_depth[p] > 0.f ? 1 : 0), counts + 1);
}

// Masked L1 over `channels` per pixel; with depth_valid, only where target > 0.
__global__ void l1_kernel(std::size_t n, int channels, const float* pred, const float* target,
                          const std::uint8_t* mask, bool depth_valid,
                          const unsigned long long* count, float grad_weight, float* grad,
                          double* sum) {
  const std::size_t p = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  double acc = 0.0;
  const unsigned long long cnt = *count;
  if (p < n && cnt > 0 && in_mask(mask, p) && (!depth_valid || target[p] > 0.f)) {
    const float inv = 1.f / float(cnt * (unsigned long long)channels);
    for (int k = 0; k < channels; ++k) {
      const std::size_t i = p * channels + k;
      const float d = pred[i] - target[i];
      acc += double(fabsf(d));
      if (grad) grad[i] += grad_weight * inv * float((d > 0.f) - (d < 0.f));
    }
  }
  warp_add(acc, sum);
}

// Vertical pass of the five moments: planes (q, c) of W x H, q = x, y, xx, yy, xy.
__global__ void ssim_vertical5(int W, int H, const float* pred, const float* target,
                               const std::uint8_t* mask, Window win, float* out) {
  const std::size_t plane = std::size_t(W) * H;
  const std::size_t t = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (t >= 3 * plane) return;
  const int c = int(t / plane);
  const std::size_t p = t % plane;
  const int u = int(p % W), v = int(p / W);
  float sx = 0.f, sy = 0.f, sxx = 0.f, syy = 0.f, sxy = 0.f;
  for (int k = 0; k < kTaps; ++k) {
    const int vv = v + k - R;
    if (vv < 0 || vv >= H) continue;
    const std::size_t q = std::size_t(vv) * W + u;
    if (!in_mask(mask, q)) continue;  // outside the mask: 0, like the padding
    const float x = pred[3 * q + c], y = target[3 * q + c], w = win.w[k];
    sx += w * x;
    sy += w * y;
    sxx += w * x * x;
    syy += w * y * y;
    sxy += w * x * y;
  }
  const std::size_t o = std::size_t(c) * plane + p;
  out[o] = sx;
  out[3 * plane + o] = sy;
  out[6 * plane + o] = sxx;
  out[9 * plane + o] = syy;
  out[12 * plane + o] = sxy;
}

// Horizontal pass, the SSIM map (summed) and, with coef != null, the coefficients a, b, c.
__global__ void ssim_horizontal_map(int W, int H, const float* vert, const std::uint8_t* mask,
                                    Window win, const unsigned long long* count, float grad_weight,
                                    float* coef, double* sum) {
  const std::size_t plane = std::size_t(W) * H;
  const std::size_t t = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  double acc = 0.0;
  if (t < 3 * plane) {
    const int c = int(t / plane);
    const std::size_t p = t % plane;
    const int u = int(p % W), v = int(p / W);
    float mom[5] = {0.f, 0.f, 0.f, 0.f, 0.f};
    const std::size_t row = std::size_t(c) * plane + std::size_t(v) * W;
    for (int k = 0; k < kTaps; ++k) {
      const int uu = u + k - R;
      if (uu < 0 || uu >= W) continue;
      for (int q = 0; q < 5; ++q)
        mom[q] += win.w[k] * vert[q * 3 * plane + row + uu];
    }
    const float C1 = float(0.01 * 0.01), C2 = float(0.03 * 0.03);  // as the CPU rounds them
    const float mx = mom[0], my = mom[1];
    const float sxx = mom[2] - mx * mx, syy = mom[3] - my * my, sxy = mom[4] - mx * my;
    const float a1 = 2.f * mx * my + C1, a2 = 2.f * sxy + C2;
    const float ib1 = 1.f / (mx * mx + my * my + C1), ib2 = 1.f / (sxx + syy + C2);
    const float s = a1 * a2 * ib1 * ib2;
    const float m = in_mask(mask, p) ? 1.f : 0.f;
    acc = double(m * s);
    if (coef) {
      const unsigned long long cnt = *count;
      // dL/dS at a masked pixel, with the caller's weight: L = 1 − Σ S / N.
      const float dS = cnt > 0 ? -grad_weight / float(cnt * 3ull) : 0.f;
      const float g = m * dS;
      const std::size_t o = std::size_t(c) * plane + p;
      coef[o] = g * 2.f * (my * (a2 - a1) * ib1 * ib2 - mx * s * (ib1 - ib2));
      coef[3 * plane + o] = -g * s * ib2;
      coef[6 * plane + o] = g * 2.f * a1 * ib1 * ib2;
    }
  }
  warp_add(acc, sum);
}

// Vertical pass of the three coefficient planes (3 x 3 channel planes).
__global__ void ssim_vertical3(int W, int H, const float* coef, Window win, float* out) {
  const std::size_t plane = std::size_t(W) * H;
  const std::size_t t = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (t >= 9 * plane) return;
  const std::size_t pl = t / plane, p = t % plane;  // pl = q * 3 + c
  const int u = int(p % W), v = int(p / W);
  const float* src = coef + pl * plane;
  float acc = 0.f;
  for (int k = 0; k < kTaps; ++k) {
    const int vv = v + k - R;
    if (vv >= 0 && vv < H) acc += win.w[k] * src[std::size_t(vv) * W + u];
  }
  out[t] = acc;
}

// Horizontal pass and the gradient dL/dx = G*a + 2x (G*b) + y (G*c), masked pixels only.
__global__ void ssim_horizontal_grad(int W, int H, const float* vert, const float* pred,
                                     const float* target, const std::uint8_t* mask, Window win,
                                     float* grad) {
  const std::size_t plane = std::size_t(W) * H;
  const std::size_t t = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (t >= 3 * plane) return;
  const int c = int(t / plane);
  const std::size_t p = t % plane;
  if (!in_mask(mask, p)) return;  // outside: x was a constant 0
  const int u = int(p % W), v = int(p / W);
  float conv[3] = {0.f, 0.f, 0.f};
  for (int k = 0; k < kTaps; ++k) {
    const int uu = u + k - R;
    if (uu < 0 || uu >= W) continue;
    for (int q = 0; q < 3; ++q)
      conv[q] += win.w[k] * vert[(std::size_t(q) * 3 + c) * plane + std::size_t(v) * W + uu];
  }
  const float x = pred[3 * p + c], y = target[3 * p + c];
  grad[3 * p + c] += conv[0] + 2.f * x * conv[1] + y * conv[2];
}

__global__ void support_kernel(std::size_t n, const float* alpha, const std::uint8_t* view_mask,
                               double threshold, std::uint8_t* out) {
  const std::size_t p = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (p < n) out[p] = double(alpha[p]) > threshold && in_mask(view_mask, p) ? 1 : 0;
}

__global__ void erode_kernel(int W, int H, int r, const std::uint8_t* in, std::uint8_t* out) {
  const std::size_t p = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (p >= std::size_t(W) * H) return;
  const int u = int(p % W), v = int(p / W);
  bool keep = r <= 0 ? in[p] != 0 : (u >= r && u < W - r && v >= r && v < H - r);
  for (int dy = -r; dy <= r && keep; ++dy)
    for (int dx = -r; dx <= r && keep; ++dx)
      if (dx * dx + dy * dy <= r * r) keep = in[std::size_t(v + dy) * W + (u + dx)] != 0;
  out[p] = keep ? 1 : 0;
}

Window window() {
  Window w;
  const float* taps = render::ssim_window<float>();
  for (int k = 0; k < kTaps; ++k)
    w.w[k] = taps[k];
  return w;
}

}  // namespace

void support_mask(const float* alpha, const std::uint8_t* view_mask, double threshold, int width,
                  int height, std::uint8_t* out) {
  const std::size_t n = std::size_t(width) * height;
  if (n == 0) return;
  RMGS_LAUNCH(support_kernel, blocks_for(n), kThreads)(n, alpha, view_mask, threshold, out);
  RMGS_CUDA_CHECK_LAUNCH();
}

void erode_disk(const std::uint8_t* in, int width, int height, int radius, std::uint8_t* out) {
  const std::size_t n = std::size_t(width) * height;
  if (n == 0) return;
  if (radius > 0 && (2 * radius + 1 > width || 2 * radius + 1 > height)) {
    RMGS_CUDA_CHECK(cudaMemset(out, 0, n));  // the disk never fits: nothing survives
    return;
  }
  RMGS_LAUNCH(erode_kernel, blocks_for(n), kThreads)
  (width, height, radius < 0 ? 0 : radius, in, out);
  RMGS_CUDA_CHECK_LAUNCH();
}

render::LossTerms combined_loss(const float* pred_rgb, const float* target_rgb,
                                const float* pred_depth, const float* target_depth,
                                const std::uint8_t* mask, int width, int height,
                                const render::LossWeights& weights, float grad_weight,
                                float* grad_rgb, float* grad_depth, LossScratch& scratch,
                                std::size_t* masked_pixels) {
  render::LossTerms out;
  const std::size_t n = std::size_t(width) * height;
  const float wr = float(weights.rgb), ws = float(weights.ssim), wd = float(weights.depth);
  const bool depth = wd != 0.f && pred_depth && target_depth;
  if (masked_pixels) *masked_pixels = 0;
  if (n == 0) {
    if (wr != 0.f) out.total += wr * out.l1;
    if (ws != 0.f) out.total += ws * (1.f - out.ssim);
    return out;
  }
  scratch.counts.resize(2);
  scratch.counts.zero();
  scratch.sums.resize(3);  // l1, depth l1, ssim
  scratch.sums.zero();
  unsigned long long* counts = scratch.counts.data();
  double* sums = scratch.sums.data();
  RMGS_LAUNCH(count_kernel, blocks_for(n), kThreads)
  (n, mask, depth ? target_depth : nullptr, counts);
  RMGS_CUDA_CHECK_LAUNCH();
  if (wr != 0.f) {
    RMGS_LAUNCH(l1_kernel, blocks_for(n), kThreads)
    (n, 3, pred_rgb, target_rgb, mask, false, counts, grad_weight * wr, grad_rgb, sums);
    RMGS_CUDA_CHECK_LAUNCH();
  }
  if (depth) {
    RMGS_LAUNCH(l1_kernel, blocks_for(n), kThreads)
    (n, 1, pred_depth, target_depth, mask, true, counts + 1, grad_weight * wd, grad_depth,
     sums + 1);
    RMGS_CUDA_CHECK_LAUNCH();
  }
  if (ws != 0.f) {
    const Window win = window();
    const std::size_t plane = n;
    scratch.planes.resize((15 + 9) * plane);
    float* vert = scratch.planes.data();  // 15 planes: 5 moments x 3 channels
    float* coef = vert + 15 * plane;      // 9 planes: a, b, c x 3 channels
    RMGS_LAUNCH(ssim_vertical5, blocks_for(3 * plane), kThreads)
    (width, height, pred_rgb, target_rgb, mask, win, vert);
    RMGS_CUDA_CHECK_LAUNCH();
    RMGS_LAUNCH(ssim_horizontal_map, blocks_for(3 * plane), kThreads)
    (width, height, vert, mask, win, counts, grad_weight * ws, grad_rgb ? coef : nullptr, sums + 2);
    RMGS_CUDA_CHECK_LAUNCH();
    if (grad_rgb) {
      RMGS_LAUNCH(ssim_vertical3, blocks_for(9 * plane), kThreads)(width, height, coef, win, vert);
      RMGS_CUDA_CHECK_LAUNCH();
      RMGS_LAUNCH(ssim_horizontal_grad, blocks_for(3 * plane), kThreads)
      (width, height, vert, pred_rgb, target_rgb, mask, win, grad_rgb);
      RMGS_CUDA_CHECK_LAUNCH();
    }
  }
  const std::vector<unsigned long long> c = scratch.counts.to_host();
  const std::vector<double> s = scratch.sums.to_host();
  if (masked_pixels) *masked_pixels = std::size_t(c[0]);
  if (wr != 0.f) {
    out.l1 = c[0] > 0 ? float(s[0]) * (1.f / float(c[0] * 3)) : 0.f;
    out.total += wr * out.l1;
  }
  if (ws != 0.f) {
    out.ssim = c[0] > 0 ? float(s[2] / double(c[0] * 3)) : 1.f;
    out.total += ws * (1.f - out.ssim);
  }
  if (depth) {
    out.depth_l1 = c[1] > 0 ? float(s[1]) * (1.f / float(c[1])) : 0.f;
    out.total += wd * out.depth_l1;
  }
  return out;
}

}  // namespace rmgs::cuda
