// SSIM with the exact backward (losses.hpp). Per channel, five filtered moments
//   μx = G*x, μy = G*y, Exx = G*x², Eyy = G*y², Exy = G*xy   (G: 11x11 Gaussian, zero pad)
// give σx² = Exx − μx², σy² = Eyy − μy², σxy = Exy − μx μy and the SSIM map S. The loss
// 1 − mean S depends on x only through μx, Exx and Exy, so with per-pixel coefficients
//   a = dL/dμx, b = dL/dExx, c = dL/dExy   (zero outside the mask)
// the gradient is dL/dx = Gᵀ*a + 2 x (Gᵀ*b) + y (Gᵀ*c), and Gᵀ = G (symmetric window,
// zero padding). Both passes are separable (vertical into a padded row, then horizontal)
// and run row-parallel; the forward computes S and a, b, c in the same row sweep.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <mutex>

#include "render/losses.hpp"

namespace rmgs::render {

namespace {

constexpr int kTaps = 2 * kSsimRadius + 1;
constexpr int R = kSsimRadius;

template <class T>
std::array<T, kTaps> make_window() {
  std::array<T, kTaps> w{};
  double sum = 0;
  for (int k = 0; k < kTaps; ++k)
    sum += std::exp(-double((k - R) * (k - R)) / (2.0 * 1.5 * 1.5));
  for (int k = 0; k < kTaps; ++k)
    w[k] = T(std::exp(-double((k - R) * (k - R)) / (2.0 * 1.5 * 1.5)) / sum);
  return w;
}

// The kernels below take __restrict pointers and copy the taps into locals so that the
// compiler vectorizes them over u (the taps could otherwise alias the outputs).

// out[u] = Σ_k w[k] in[u + k] for u < width, where `in` is a row padded by R zeros on both
// sides (so in[u + R] is pixel u). Taps k and 2R − k share a weight (symmetric window).
template <class T>
void horizontal(const T* w_, const T* __restrict in, T* __restrict out, int width) {
  T w[kTaps];
  std::copy_n(w_, kTaps, w);
  for (int u = 0; u < width; ++u) {
    T s = w[R] * in[u + R];
    for (int k = 0; k < R; ++k)
      s += w[k] * (in[u + k] + in[u + 2 * R - k]);
    out[u] = s;
  }
}

// Vertical pass of the five moments for one output row: x, y point at the padded row
// v − R (rows v − R .. v + R are valid memory), stride W. Writes out[q][u], q = x, y, xx,
// yy, xy.
template <class T>
void vertical5(const T* w_, const T* __restrict x, const T* __restrict y, int W, T* __restrict ox,
               T* __restrict oy, T* __restrict oxx, T* __restrict oyy, T* __restrict oxy) {
  T w[kTaps];
  std::copy_n(w_, kTaps, w);
  const std::size_t s = std::size_t(W);
  for (int u = 0; u < W; ++u) {
    const T a5 = x[R * s + u], b5 = y[R * s + u];
    T sx = w[R] * a5, sy = w[R] * b5, sxx = w[R] * a5 * a5, syy = w[R] * b5 * b5;
    T sxy = w[R] * a5 * b5;
    for (int k = 0; k < R; ++k) {
      const T a0 = x[k * s + u], a1 = x[(2 * R - k) * s + u];
      const T b0 = y[k * s + u], b1 = y[(2 * R - k) * s + u];
      sx += w[k] * (a0 + a1);
      sy += w[k] * (b0 + b1);
      sxx += w[k] * (a0 * a0 + a1 * a1);
      syy += w[k] * (b0 * b0 + b1 * b1);
      sxy += w[k] * (a0 * b0 + a1 * b1);
    }
    ox[u] = sx, oy[u] = sy, oxx[u] = sxx, oyy[u] = syy, oxy[u] = sxy;
  }
}

// Vertical pass of one plane (backward), same conventions.
template <class T>
void vertical1(const T* w_, const T* __restrict a, int W, T* __restrict out) {
  T w[kTaps];
  std::copy_n(w_, kTaps, w);
  const std::size_t s = std::size_t(W);
  for (int u = 0; u < W; ++u) {
    T acc = w[R] * a[R * s + u];
    for (int k = 0; k < R; ++k)
      acc += w[k] * (a[k * s + u] + a[(2 * R - k) * s + u]);
    out[u] = acc;
  }
}

// SSIM map of one row from its moments (mom: 5 rows of W), times the mask (m = 0 or 1),
// into srow; with kGrad also the backward coefficients (zero outside the mask).
template <bool kGrad, class T>
void ssim_row(const T* __restrict mom, const std::uint8_t* __restrict mrow, int W, T dS,
              T* __restrict srow, T* __restrict A, T* __restrict B, T* __restrict Cc) {
  const T C1 = T(0.01 * 0.01), C2 = T(0.03 * 0.03);
  const T* __restrict mx = mom;
  const T* __restrict my = mom + W;
  const T* __restrict exx = mom + 2 * W;
  const T* __restrict eyy = mom + 3 * W;
  const T* __restrict exy = mom + 4 * W;
  for (int u = 0; u < W; ++u) {
    const T m = mrow ? T(mrow[u] != 0) : T(1);
    const T sxx = exx[u] - mx[u] * mx[u];
    const T syy = eyy[u] - my[u] * my[u];
    const T sxy = exy[u] - mx[u] * my[u];
    const T a1 = T(2) * mx[u] * my[u] + C1, a2 = T(2) * sxy + C2;
    const T ib1 = T(1) / (mx[u] * mx[u] + my[u] * my[u] + C1), ib2 = T(1) / (sxx + syy + C2);
    const T s = a1 * a2 * ib1 * ib2;
    srow[u] = m * s;
    if constexpr (kGrad) {
      // dS/dμx (direct and through σx², σxy), dS/dExx, dS/dExy; dS carries −weight / N.
      const T g = m * dS;
      A[u] = g * T(2) * (my[u] * (a2 - a1) * ib1 * ib2 - mx[u] * s * (ib1 - ib2));
      B[u] = -g * s * ib2;
      Cc[u] = g * T(2) * a1 * ib1 * ib2;
    }
  }
}

// Sum of a row in a fixed order (4 partial sums), in double.
template <class T>
double row_total(const T* s, int W) {
  double p[4] = {0, 0, 0, 0};
  int u = 0;
  for (; u + 4 <= W; u += 4)
    for (int j = 0; j < 4; ++j)
      p[j] += double(s[u + j]);
  for (; u < W; ++u)
    p[0] += double(s[u]);
  return (p[0] + p[1]) + (p[2] + p[3]);
}

// Full-image planes, kept between calls: allocating and zeroing ~20 MB per call (page
// faults, memset) cost more than the filtering itself. A small locked pool instead of
// thread_local storage, because a TBB worker may start a second ssim() while it waits
// inside the first one.
template <class T>
struct Workspace {
  std::vector<T> x, y, a, b, c;
};

template <class T>
class WorkspacePool {
 public:
  std::unique_ptr<Workspace<T>> acquire() {
    std::lock_guard<std::mutex> lock(mu_);
    if (free_.empty()) return std::make_unique<Workspace<T>>();
    auto w = std::move(free_.back());
    free_.pop_back();
    return w;
  }
  void release(std::unique_ptr<Workspace<T>> w) {
    std::lock_guard<std::mutex> lock(mu_);
    if (free_.size() < 4) free_.push_back(std::move(w));
  }

 private:
  std::mutex mu_;
  std::vector<std::unique_ptr<Workspace<T>>> free_;
};

template <class T>
struct PooledWorkspace {
  static WorkspacePool<T>& pool() {
    static WorkspacePool<T> p;
    return p;
  }
  std::unique_ptr<Workspace<T>> ws = pool().acquire();
  ~PooledWorkspace() { pool().release(std::move(ws)); }
};

// Sizes `v` to n without touching the values (they are all written before use) and zeroes
// the R padding rows at both ends of every channel plane.
template <class T>
T* prepare(std::vector<T>& v, std::size_t planes, std::size_t plane, std::size_t pad) {
  if (v.size() < planes * plane) v.resize(planes * plane);
  for (std::size_t c = 0; c < planes; ++c) {
    std::fill_n(v.data() + c * plane, pad, T(0));
    std::fill_n(v.data() + (c + 1) * plane - pad, pad, T(0));
  }
  return v.data();
}

}  // namespace

template <class T>
const T* ssim_window() {
  static const std::array<T, kTaps> w = make_window<T>();
  return w.data();
}

template <class T>
T ssim(const ImageViewT<T>& pred, const ImageViewT<T>& target, const MaskView& mask, T* grad,
       T grad_weight) {
  detail::check_loss_inputs("ssim", pred.width, pred.height, pred.channels, target.width,
                            target.height, target.channels, mask);
  const int W = pred.width, H = pred.height, C = pred.channels;
  const std::size_t n = pred.pixels();
  std::size_t inside = 0;
  for (std::size_t p = 0; p < n; ++p)
    inside += mask.inside(p) ? 1 : 0;
  if (inside == 0) return T(1);
  const T* w = ssim_window<T>();
  // dL/dS at a masked pixel, folded with the caller's weight: L = 1 − Σ S / N.
  const T dS = -grad_weight / T(inside * std::size_t(C));

  // Planar copies with R zero rows above and below (the vertical zero padding, so the
  // vertical taps need no bounds test); pixel (u, v) of channel c at plane(c)[(v+R)*W + u].
  // Outside the mask the images are 0, like the padding (losses.hpp).
  const std::size_t plane = std::size_t(H + 2 * R) * W, off = std::size_t(R) * W;
  PooledWorkspace<T> pooled;
  Workspace<T>& ws = *pooled.ws;
  T* X = prepare(ws.x, C, plane, off);
  T* Y = prepare(ws.y, C, plane, off);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& r) {
    for (std::size_t p = r.begin(); p < r.end(); ++p) {
      const bool in = mask.inside(p);
      for (int c = 0; c < C; ++c) {
        X[c * plane + off + p] = in ? pred.data[p * C + c] : T(0);
        Y[c * plane + off + p] = in ? target.data[p * C + c] : T(0);
      }
    }
  });
  // The backward coefficients a, b, c (same padded layout), written for every pixel.
  T* A = grad ? prepare(ws.a, C, plane, off) : nullptr;
  T* B = grad ? prepare(ws.b, C, plane, off) : nullptr;
  T* Cc = grad ? prepare(ws.c, C, plane, off) : nullptr;

  const std::size_t padded = std::size_t(W) + 2 * R;
  std::vector<double> row_sum(std::size_t(H) * C, 0.0);  // summed in order: deterministic
  tbb::parallel_for(tbb::blocked_range<int>(0, H, 4), [&](const tbb::blocked_range<int>& rows) {
    // Five vertically filtered rows, zero padded for the horizontal pass.
    std::vector<T> vbuf(5 * padded, T(0));
    std::vector<T> mom(5 * std::size_t(W)), srow(W);
    for (int c = 0; c < C; ++c) {
      for (int v = rows.begin(); v < rows.end(); ++v) {
        T* vrow = vbuf.data() + R;
        vertical5(w, X + c * plane + std::size_t(v) * W, Y + c * plane + std::size_t(v) * W, W,
                  vrow, vrow + padded, vrow + 2 * padded, vrow + 3 * padded, vrow + 4 * padded);
        for (int q = 0; q < 5; ++q)
          horizontal(w, vbuf.data() + q * padded, mom.data() + q * W, W);
        const std::size_t row = std::size_t(v) * W;
        const std::uint8_t* mrow = mask.empty() ? nullptr : mask.data + row;
        const std::size_t i = c * plane + off + row;
        if (grad)
          ssim_row<true>(mom.data(), mrow, W, dS, srow.data(), A + i, B + i, Cc + i);
        else
          ssim_row<false>(mom.data(), mrow, W, dS, srow.data(), A, B, Cc);
        const double acc = row_total(srow.data(), W);
        row_sum[std::size_t(c) * H + v] = acc;
      }
    }
  });

  if (grad) {
    tbb::parallel_for(tbb::blocked_range<int>(0, H, 4), [&](const tbb::blocked_range<int>& rows) {
      std::vector<T> vbuf(3 * padded, T(0));
      std::vector<T> conv(3 * std::size_t(W));
      for (int c = 0; c < C; ++c) {
        for (int v = rows.begin(); v < rows.end(); ++v) {
          const std::size_t o = c * plane + std::size_t(v) * W;  // padded row v − R
          vertical1(w, A + o, W, vbuf.data() + R);
          vertical1(w, B + o, W, vbuf.data() + R + padded);
          vertical1(w, Cc + o, W, vbuf.data() + R + 2 * padded);
          for (int q = 0; q < 3; ++q)
            horizontal(w, vbuf.data() + q * padded, conv.data() + q * W, W);
          const std::size_t row = std::size_t(v) * W;
          const T* x = X + c * plane + off + row;
          const T* y = Y + c * plane + off + row;
          for (int u = 0; u < W; ++u) {
            if (!mask.inside(row + u)) continue;  // outside: x was a constant 0
            grad[(row + u) * C + c] += conv[u] + T(2) * x[u] * conv[W + u] + y[u] * conv[2 * W + u];
          }
        }
      }
    });
  }
  double sum = 0;
  for (double r : row_sum)
    sum += r;
  return T(sum / double(inside * std::size_t(C)));
}

template const float* ssim_window<float>();
template const double* ssim_window<double>();
template float ssim<float>(const ImageViewT<float>&, const ImageViewT<float>&, const MaskView&,
                           float*, float);
template double ssim<double>(const ImageViewT<double>&, const ImageViewT<double>&, const MaskView&,
                             double*, double);

}  // namespace rmgs::render
