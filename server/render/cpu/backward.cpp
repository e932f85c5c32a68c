// Backward compositing (per tile, per pixel, back to front from the last Gaussian used),
// then the projection backward pass.
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <memory>
#include <stdexcept>
#include <string>

#include "render/cpu/composite.hpp"
#include "render/cpu/rasterizer.hpp"

namespace rmgs::render::cpu {

using detail::Rules;
using detail::Splat;

namespace {

// Per-entry screen-space gradient, in this order.
enum : int { kMx, kMy, kCa, kCb, kCc, kOpacity, kR, kG, kB, kZ, kNumGrads };
constexpr int kPix = kTileSize * kTileSize;

void check_grad_size(std::size_t got, std::size_t want, const char* what) {
  if (got != 0 && got != want)
    throw std::invalid_argument(std::string("render::cpu::backward: dL/d") + what + " has " +
                                std::to_string(got) + " values, expected " + std::to_string(want) +
                                " (or none)");
}

}  // namespace

template <class T>
void rasterize_backward(const Camera& cam, const RasterOptions& opt, const ForwardState<T>& st,
                        const ImageGradsT<T>& dL, ScreenGradsT<T>& out) {
  const int W = st.width, H = st.height;
  if (cam.width != W || cam.height != H)
    throw std::invalid_argument("render::cpu::backward: camera size differs from the forward's");
  const std::size_t npix = std::size_t(W) * H, n = st.proj.size();
  check_grad_size(dL.rgb.size(), 3 * npix, "rgb");
  check_grad_size(dL.depth.size(), npix, "depth");
  check_grad_size(dL.alpha.size(), npix, "alpha");
  const bool has_rgb = !dL.rgb.empty(), has_depth = !dL.depth.empty(),
             has_alpha = !dL.alpha.empty();
  const TileBins& bins = st.bins;
  const T bg[3] = {T(opt.background[0]), T(opt.background[1]), T(opt.background[2])};

  // Every entry writes its slot exactly once, so no initialization is needed.
  std::unique_ptr<T[]> slot_grads(new T[bins.num_entries() * kNumGrads]);
  // Splat-major per tile, back to front: each splat visits the pixels of its
  // alpha >= 1/255 box for which it was in front of the pixel's last used Gaussian.
  struct Scratch {
    std::vector<Splat<T>> splats;
    // Per pixel: transmittance behind the current splat, the composite behind it
    // normalized by that transmittance (the 3DGS accum_rec), and the incoming gradients.
    T tr[kPix], ar[kPix], ag[kPix], ab[kPix], ad[kPix];
    T gr[kPix], gg[kPix], gb[kPix], gd[kPix], tgT[kPix];  // tgT = T_final dL/dT_final
    std::uint32_t taken[kPix];
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  tbb::parallel_for(0, bins.num_tiles(), [&](int tile) {
    Scratch& sc = scratch.local();
    detail::gather_tile(st.proj, bins, tile, sc.splats);
    const int m = static_cast<int>(sc.splats.size());
    if (m == 0) return;
    const detail::PixelRange pr = detail::tile_pixels(tile, bins.tiles_x, W, H);
    std::fill(sc.taken, sc.taken + kPix, 0u);
    std::uint32_t max_taken = 0;
    for (int py = pr.y0; py < pr.y1; ++py)
      for (int px = pr.x0; px < pr.x1; ++px) {
        const int q = (py - pr.y0) * kTileSize + (px - pr.x0);
        const std::size_t p = std::size_t(py) * W + px;
        sc.taken[q] = st.n_taken[p];
        max_taken = std::max(max_taken, sc.taken[q]);
        sc.tr[q] = st.final_T[p];
        sc.ar[q] = sc.ag[q] = sc.ab[q] = sc.ad[q] = T(0);
        sc.gr[q] = has_rgb ? dL.rgb[3 * p] : T(0);
        sc.gg[q] = has_rgb ? dL.rgb[3 * p + 1] : T(0);
        sc.gb[q] = has_rgb ? dL.rgb[3 * p + 2] : T(0);
        sc.gd[q] = has_depth ? dL.depth[p] : T(0);
        // dL/dT_final: through the background term and the alpha image (1 - T_final).
        sc.tgT[q] = sc.tr[q] * (sc.gr[q] * bg[0] + sc.gg[q] * bg[1] + sc.gb[q] * bg[2] -
                                (has_alpha ? dL.alpha[p] : T(0)));
      }
    const std::uint32_t base = bins.tile_offsets[tile];
    for (int j = m - 1; j >= 0; --j) {
      T acc[kNumGrads] = {};
      const Splat<T>& s = sc.splats[j];
      const detail::PixelRange box =
          std::uint32_t(j) < max_taken ? detail::clip_box(pr, s) : detail::PixelRange{0, 0, 0, 0};
      for (int py = box.y0; py < box.y1; ++py) {
        const T dy = s.my - T(py);
        const int row = (py - pr.y0) * kTileSize - pr.x0;
        for (int px = box.x0; px < box.x1; ++px) {
          const int q = row + px;
          if (std::uint32_t(j) >= sc.taken[q]) continue;
          const T dx = s.mx - T(px);
          const T power = detail::power_at(s, dx, dy);
          if (power > T(0) || power < s.min_power) continue;
          const T G = std::exp(power);
          const T oG = s.opacity * G;
          const T alpha = std::min(Rules<T>::kMaxAlpha, oG);
          if (alpha < Rules<T>::kMinAlpha) continue;
          const T one_minus = T(1) - alpha;
          const T tr_i = sc.tr[q] / one_minus;  // transmittance in front of splat j
          const T w = alpha * tr_i;
          acc[kR] += w * sc.gr[q];
          acc[kG] += w * sc.gg[q];
          acc[kB] += w * sc.gb[q];
          acc[kZ] += w * sc.gd[q];
          const T dalpha = tr_i * ((s.r - sc.ar[q]) * sc.gr[q] + (s.g - sc.ag[q]) * sc.gg[q] +
                                   (s.b - sc.ab[q]) * sc.gb[q] + (s.z - sc.ad[q]) * sc.gd[q]) -
                           sc.tgT[q] / one_minus;
          sc.ar[q] = alpha * s.r + one_minus * sc.ar[q];
          sc.ag[q] = alpha * s.g + one_minus * sc.ag[q];
          sc.ab[q] = alpha * s.b + one_minus * sc.ab[q];
          sc.ad[q] = alpha * s.z + one_minus * sc.ad[q];
          sc.tr[q] = tr_i;
          if (oG >= Rules<T>::kMaxAlpha) continue;  // alpha clamped: flat in o and G
          acc[kOpacity] += G * dalpha;
          const T dpow = oG * dalpha;
          acc[kMx] -= dpow * (s.ca * dx + s.cb * dy);
          acc[kMy] -= dpow * (s.cc * dy + s.cb * dx);
          acc[kCa] -= T(0.5) * dpow * dx * dx;
          acc[kCb] -= dpow * dx * dy;
          acc[kCc] -= T(0.5) * dpow * dy * dy;
        }
      }
      std::copy(acc, acc + kNumGrads,
                slot_grads.get() + std::size_t(bins.slots[base + j]) * kNumGrads);
    }
  });

  // Fixed-order (tile order) reduction per Gaussian: deterministic for any thread count.
  out.resize(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    T acc[kNumGrads] = {};
    for (std::uint32_t s = bins.gaussian_offsets[i]; s < bins.gaussian_offsets[i + 1]; ++s) {
      const T* src = slot_grads.get() + std::size_t(s) * kNumGrads;
      for (int k = 0; k < kNumGrads; ++k)
        acc[k] += src[k];
    }
    out.means2d[i] = {acc[kMx], acc[kMy]};
    out.conics[i] = {acc[kCa], acc[kCb], acc[kCc]};
    out.opacities[i] = acc[kOpacity];
    out.colors[i] = {acc[kR], acc[kG], acc[kB]};
    out.depths[i] = acc[kZ];
  });
}

template <class T>
void backward(const map::GaussiansT<T>& g, const Camera& cam, const RasterOptions& opt,
              const ForwardState<T>& state, const ImageGradsT<T>& dL_dimages,
              GaussianGradsT<T>& out) {
  if (state.proj.size() != g.size())
    throw std::invalid_argument("render::cpu::backward: state is for " +
                                std::to_string(state.proj.size()) + " Gaussians, got " +
                                std::to_string(g.size()));
  ScreenGradsT<T> sg;
  rasterize_backward(cam, opt, state, dL_dimages, sg);
  project_backward(g, cam, state.proj, sg, out);
}

template void rasterize_backward<float>(const Camera&, const RasterOptions&,
                                        const ForwardState<float>&, const ImageGradsT<float>&,
                                        ScreenGradsT<float>&);
template void rasterize_backward<double>(const Camera&, const RasterOptions&,
                                         const ForwardState<double>&, const ImageGradsT<double>&,
                                         ScreenGradsT<double>&);
template void backward<float>(const map::GaussiansT<float>&, const Camera&, const RasterOptions&,
                              const ForwardState<float>&, const ImageGradsT<float>&,
                              GaussianGradsT<float>&);
template void backward<double>(const map::GaussiansT<double>&, const Camera&, const RasterOptions&,
                               const ForwardState<double>&, const ImageGradsT<double>&,
                               GaussianGradsT<double>&);

}  // namespace rmgs::render::cpu
