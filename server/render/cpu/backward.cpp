// Backward compositing (per tile, per pixel, back to front from the last Gaussian used),
// then the projection backward pass.
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "render/cpu/rasterizer.hpp"

// GCC vectorizes the branch-free pixel loop below only when FP ops may not trap and the
// selects may become plain stores (to thread-local scratch). After all library headers,
// so it applies to this file's code and composite.hpp only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("no-trapping-math", "allow-store-data-races")
#endif

#include "render/cpu/composite.hpp"
#include "render/cpu/huge_pages.hpp"
#include "render/cpu/simd.hpp"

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

#ifdef RMGS_RASTER_X86
// The float tile kernels: one vector's pixels at a time (8 or 16; see bwd_tile's blocks).
// Per splat, the per-pixel gradient terms accumulate lane-wise over its pixels, then the
// lanes are summed in a fixed order: deterministic for a given instruction set.
struct BwdTileF {
  const std::vector<Splat<float>>* splats;
  const TileBins* bins;
  const ForwardState<float>* st;
  const ImageGradsT<float>* dL;
  bool has_rgb, has_depth, has_alpha;
  float bg[3];
  int W, H;
  float* slot_grads;
};

// Per pixel: transmittance behind the current splat; rec_g, the composite behind it
// (normalized by that transmittance: the 3DGS accum_rec of colour and depth) dotted with
// the pixel's colour and depth gradient, which is all dL/dα needs of it (one value
// instead of four); and the incoming gradients.
// The pixel state of one tile, row-major, kPix values plus a padding the kernels' blocks
// may read past the last row (lanes they mask out).
constexpr int kPixPadded = kPix + 2 * kTileSize;
struct BwdScratchF {
  std::vector<Splat<float>> splats;
  float tr[kPixPadded], rec_g[kPixPadded];
  float gr[kPixPadded], gg[kPixPadded], gb[kPixPadded], gd[kPixPadded], tgT[kPixPadded];
  std::int32_t taken[kPixPadded];
};

#define RMGS_SIMD_KERNELS "render/cpu/backward_tile.inl"
#include "render/cpu/simd_targets.inl"
#undef RMGS_SIMD_KERNELS
#endif

}  // namespace

template <class T>
void rasterize_backward(const Camera& cam, const RasterOptions& opt, const ForwardState<T>& st,
                        const ImageGradsT<T>& dL, ScreenGradsT<T>& out,
                        std::vector<T>* slot_buffer) {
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

  // Every entry writes its slot exactly once, so a reused buffer needs no initialization.
  std::vector<T> local;
  std::vector<T>& slots = slot_buffer ? *slot_buffer : local;
  const std::size_t slot_values = bins.num_entries() * kNumGrads;
  if (slots.size() < slot_values) {
    slots.clear();
    detail::reserve_huge(slots, slot_values);
    slots.resize(slot_values);
  }
  T* const slot_grads = slots.data();
  bool fast = false;  // a float kernel ran
#ifdef RMGS_RASTER_X86
  if constexpr (std::is_same_v<T, float>) {
    const BwdTileF ctx{&st.splats, &bins,     &st,       &dL,
                       has_rgb,    has_depth, has_alpha, {bg[0], bg[1], bg[2]},
                       W,          H,         slot_grads};
    fast = detail::simd::for_tiles_at<BwdScratchF>(
        simd_level(), bins.num_tiles(),
        [&](int tile, BwdScratchF& sc) { avx512::bwd_tile(ctx, tile, sc); },
        [&](int tile, BwdScratchF& sc) { avx2::bwd_tile(ctx, tile, sc); });
  }
#endif
  if (!fast) {
    // Splat-major per tile, back to front: each splat visits the pixels of its
    // alpha >= 1/255 box for which it was in front of the pixel's last used Gaussian.
    struct Scratch {
      std::vector<Splat<T>> splats;
      // Per pixel: transmittance behind the current splat, the composite behind it
      // normalized by that transmittance (the 3DGS accum_rec), and the incoming gradients.
      T tr[kPix], ar[kPix], ag[kPix], ab[kPix], ad[kPix];
      T gr[kPix], gg[kPix], gb[kPix], gd[kPix], tgT[kPix];  // tgT = T_final dL/dT_final
      T taken[kPix];  // as T: an all-T loop body is what GCC vectorizes
    };
    tbb::enumerable_thread_specific<Scratch> scratch;
    tbb::parallel_for(0, bins.num_tiles(), [&](int tile) {
      Scratch& sc = scratch.local();
      const int m = detail::gather_tile(st.splats, bins, tile, sc.splats);
      if (m == 0) return;
      const detail::PixelRange pr = detail::tile_pixels(tile, bins.tiles_x, W, H);
      std::fill(sc.taken, sc.taken + kPix, T(0));
      std::int32_t max_taken = 0;
      std::int32_t row_taken[kTileSize] = {};  // per tile row: max over its pixels
      for (int py = pr.y0; py < pr.y1; ++py)
        for (int px = pr.x0; px < pr.x1; ++px) {
          const int q = (py - pr.y0) * kTileSize + (px - pr.x0);
          const std::size_t p = std::size_t(py) * W + px;
          sc.taken[q] = T(st.n_taken[p]);
          const std::int32_t t = static_cast<std::int32_t>(st.n_taken[p]);
          max_taken = std::max(max_taken, t);
          row_taken[py - pr.y0] = std::max(row_taken[py - pr.y0], t);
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
        const detail::PixelRange box = j < max_taken && st.entry_hit[base + j]
                                           ? detail::clip_box(pr, s)
                                           : detail::PixelRange{0, 0, 0, 0};
        const T jj = T(j);
        for (int py = box.y0; py < box.y1; ++py) {
          if (j >= row_taken[py - pr.y0]) continue;  // behind every pixel's last Gaussian
          const T dy = s.my - T(py);
          const int row = (py - pr.y0) * kTileSize - pr.x0;
          // Branch-free over the row (selects instead of skips) so the float path
          // vectorizes; per-pixel terms go to `part` and are summed in pixel order below.
          T part[kNumGrads][kTileSize];
          const int x0 = box.x0, n_px = box.x1 - box.x0;
          const int o = row + x0;  // pixel state of this row's first pixel
          T* __restrict tr = sc.tr + o;
          T* __restrict ar = sc.ar + o;
          T* __restrict ag = sc.ag + o;
          T* __restrict ab = sc.ab + o;
          T* __restrict ad = sc.ad + o;
          const T* __restrict gr = sc.gr + o;
          const T* __restrict gg = sc.gg + o;
          const T* __restrict gb = sc.gb + o;
          const T* __restrict gd = sc.gd + o;
          const T* __restrict tgT = sc.tgT + o;
          const T* __restrict taken = sc.taken + o;
          const Splat<T> sp = s;  // a local copy cannot alias the pixel state
          for (int l = 0; l < n_px; ++l) {
            const T dx = sp.mx - T(x0 + l);
            const T power = detail::power_at(sp, dx, dy);
            const T G = detail::exp_fast(power);
            const T oG = sp.opacity * G;
            const T alpha = oG < Rules<T>::kMaxAlpha ? oG : Rules<T>::kMaxAlpha;
            // The masks as 0/1 products (bool '&' of mixed compares defeats the vectorizer).
            const T okf = (jj < taken[l] ? T(1) : T(0)) * (power <= T(0) ? T(1) : T(0)) *
                          (alpha >= Rules<T>::kMinAlpha ? T(1) : T(0));
            const bool ok = okf != T(0);
            const T one_minus = T(1) - alpha;
            const T tr_i = tr[l] / one_minus;  // transmittance in front of splat j
            const T w = okf * (alpha * tr_i);
            part[kR][l] = w * gr[l];
            part[kG][l] = w * gg[l];
            part[kB][l] = w * gb[l];
            part[kZ][l] = w * gd[l];
            const T dalpha = tr_i * ((sp.r - ar[l]) * gr[l] + (sp.g - ag[l]) * gg[l] +
                                     (sp.b - ab[l]) * gb[l] + (sp.z - ad[l]) * gd[l]) -
                             tgT[l] / one_minus;
            ar[l] = ok ? alpha * sp.r + one_minus * ar[l] : ar[l];
            ag[l] = ok ? alpha * sp.g + one_minus * ag[l] : ag[l];
            ab[l] = ok ? alpha * sp.b + one_minus * ab[l] : ab[l];
            ad[l] = ok ? alpha * sp.z + one_minus * ad[l] : ad[l];
            tr[l] = ok ? tr_i : tr[l];
            // Where alpha is clamped it is flat in o and G.
            const T da = okf * (oG < Rules<T>::kMaxAlpha ? T(1) : T(0)) * dalpha;
            part[kOpacity][l] = G * da;
            const T dpow = oG * da;
            part[kMx][l] = -(dpow * (sp.ca * dx + sp.cb * dy));
            part[kMy][l] = -(dpow * (sp.cc * dy + sp.cb * dx));
            part[kCa][l] = -(T(0.5) * dpow * dx * dx);
            part[kCb][l] = -(dpow * dx * dy);
            part[kCc][l] = -(T(0.5) * dpow * dy * dy);
          }
          for (int k = 0; k < kNumGrads; ++k)
            for (int l = 0; l < n_px; ++l)
              acc[k] += part[k][l];
        }
        std::copy(acc, acc + kNumGrads, slot_grads + std::size_t(bins.slots[base + j]) * kNumGrads);
      }
    });
  }

  // Fixed-order (tile order) reduction per Gaussian: deterministic for any thread count.
  // It writes every element, so storage of the right size is reused without a fill.
  if (out.means2d.size() != n || out.depths.size() != n) out.resize(n);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    T acc[kNumGrads] = {};
    for (std::uint32_t s = bins.gaussian_offsets[i]; s < bins.gaussian_offsets[i + 1]; ++s) {
      const T* src = slot_grads + std::size_t(s) * kNumGrads;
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
              GaussianGradsT<T>& out, BackwardScratch<T>* scratch) {
  if (state.proj.size() != g.size())
    throw std::invalid_argument("render::cpu::backward: state is for " +
                                std::to_string(state.proj.size()) + " Gaussians, got " +
                                std::to_string(g.size()));
  BackwardScratch<T> local;
  BackwardScratch<T>& sc = scratch ? *scratch : local;
  rasterize_backward(cam, opt, state, dL_dimages, sc.screen, &sc.slot_grads);
  project_backward(g, cam, state.proj, sc.screen, out);
}

template void rasterize_backward<float>(const Camera&, const RasterOptions&,
                                        const ForwardState<float>&, const ImageGradsT<float>&,
                                        ScreenGradsT<float>&, std::vector<float>*);
template void rasterize_backward<double>(const Camera&, const RasterOptions&,
                                         const ForwardState<double>&, const ImageGradsT<double>&,
                                         ScreenGradsT<double>&, std::vector<double>*);
template void backward<float>(const map::GaussiansT<float>&, const Camera&, const RasterOptions&,
                              const ForwardState<float>&, const ImageGradsT<float>&,
                              GaussianGradsT<float>&, BackwardScratch<float>*);
template void backward<double>(const map::GaussiansT<double>&, const Camera&, const RasterOptions&,
                               const ForwardState<double>&, const ImageGradsT<double>&,
                               GaussianGradsT<double>&, BackwardScratch<double>*);

}  // namespace rmgs::render::cpu
