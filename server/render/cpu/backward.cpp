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
#include "render/cpu/simd8.hpp"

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

// The float tile kernel: 8 pixels of a tile row per vector (a row is two vectors).
// Per splat, the per-pixel gradient terms accumulate lane-wise over its pixels, then the
// lanes are summed in a fixed order: deterministic, and independent of the code path.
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

struct BwdScratchF {
  std::vector<Splat<float>> splats;
  float tr[kPix], ar[kPix], ag[kPix], ab[kPix], ad[kPix];
  float gr[kPix], gg[kPix], gb[kPix], gd[kPix], tgT[kPix];
  std::int32_t taken[kPix];
};

RMGS_SIMD_INLINE void bwd_tile_f32(const BwdTileF& c, int tile, BwdScratchF& sc) {
  using namespace detail::simd;
  using R = Rules<float>;
  const TileBins& bins = *c.bins;
  const ForwardState<float>& st = *c.st;
  const ImageGradsT<float>& dL = *c.dL;
  detail::gather_tile(*c.splats, bins, tile, sc.splats);
  const int m = static_cast<int>(sc.splats.size());
  if (m == 0) return;
  const detail::PixelRange pr = detail::tile_pixels(tile, bins.tiles_x, c.W, c.H);
  std::fill(sc.taken, sc.taken + kPix, 0);
  std::fill(sc.tr, sc.tr + kPix, 0.f);
  std::fill(sc.ar, sc.ar + kPix, 0.f);
  std::fill(sc.ag, sc.ag + kPix, 0.f);
  std::fill(sc.ab, sc.ab + kPix, 0.f);
  std::fill(sc.ad, sc.ad + kPix, 0.f);
  std::fill(sc.gr, sc.gr + kPix, 0.f);
  std::fill(sc.gg, sc.gg + kPix, 0.f);
  std::fill(sc.gb, sc.gb + kPix, 0.f);
  std::fill(sc.gd, sc.gd + kPix, 0.f);
  std::fill(sc.tgT, sc.tgT + kPix, 0.f);
  std::int32_t max_taken = 0;
  std::int32_t row_taken[kTileSize] = {};
  for (int py = pr.y0; py < pr.y1; ++py)
    for (int px = pr.x0; px < pr.x1; ++px) {
      const int q = (py - pr.y0) * kTileSize + (px - pr.x0);
      const std::size_t p = std::size_t(py) * c.W + px;
      const std::int32_t t = static_cast<std::int32_t>(st.n_taken[p]);
      sc.taken[q] = t;
      max_taken = std::max(max_taken, t);
      row_taken[py - pr.y0] = std::max(row_taken[py - pr.y0], t);
      sc.tr[q] = st.final_T[p];
      sc.gr[q] = c.has_rgb ? dL.rgb[3 * p] : 0.f;
      sc.gg[q] = c.has_rgb ? dL.rgb[3 * p + 1] : 0.f;
      sc.gb[q] = c.has_rgb ? dL.rgb[3 * p + 2] : 0.f;
      sc.gd[q] = c.has_depth ? dL.depth[p] : 0.f;
      sc.tgT[q] = sc.tr[q] * (sc.gr[q] * c.bg[0] + sc.gg[q] * c.bg[1] + sc.gb[q] * c.bg[2] -
                              (c.has_alpha ? dL.alpha[p] : 0.f));
    }
  const std::uint32_t base = bins.tile_offsets[tile];
  const v8f zero = splat8(0.f);
  for (int j = m - 1; j >= 0; --j) {
    float* dst = c.slot_grads + std::size_t(bins.slots[base + j]) * kNumGrads;
    if (j >= 4) {  // the slots are scattered: start the next ones' cache misses early
      const float* ahead = c.slot_grads + std::size_t(bins.slots[base + j - 4]) * kNumGrads;
      __builtin_prefetch(ahead, 1);
      __builtin_prefetch(ahead + kNumGrads - 1, 1);
    }
    const Splat<float>& s = sc.splats[j];
    const detail::PixelRange box =
        j < max_taken ? detail::clip_box(pr, s) : detail::PixelRange{0, 0, 0, 0};
    if (box.x1 <= box.x0 || box.y1 <= box.y0) {
      std::fill(dst, dst + kNumGrads, 0.f);
      continue;
    }
    v8f acc[kNumGrads];
    for (int k = 0; k < kNumGrads; ++k)
      acc[k] = zero;
    const int bx0 = box.x0 - pr.x0, bx1 = box.x1 - pr.x0;
    const int c0 = bx0 >> 3, c1 = (bx1 - 1) >> 3;
    const v8i jv = splat8i(j);
    const v8f mx = splat8(s.mx), ca = splat8(s.ca), cb = splat8(s.cb), cc = splat8(s.cc);
    const v8f op = splat8(s.opacity), sr = splat8(s.r), sg = splat8(s.g), sb = splat8(s.b),
              sz = splat8(s.z);
    for (int py = box.y0; py < box.y1; ++py) {
      if (j >= row_taken[py - pr.y0]) continue;  // behind every pixel's last Gaussian
      const float dys = s.my - float(py);
      const v8f dy = splat8(dys);
      const float ccdd = s.cc * dys * dys;
      const int row = (py - pr.y0) * kTileSize;
      for (int ch = c0; ch <= c1; ++ch) {
        const int o = row + 8 * ch;
        const v8i col = iota8i() + 8 * ch;
        const v8i inbox = (col >= bx0) & (col < bx1) & (load8i(sc.taken + o) > jv);
        if (!any(inbox)) continue;
        const v8f dx = mx - (splat8(float(pr.x0 + 8 * ch)) + iota8());
        const v8f power = -0.5f * (ca * dx * dx + ccdd) - cb * dx * dy;
        const v8f G = exp8(power);
        const v8f oG = op * G;
        const v8f alpha = sel(oG < R::kMaxAlpha, oG, splat8(R::kMaxAlpha));
        const v8i ok = inbox & (power <= 0.f) & (alpha >= R::kMinAlpha);
        if (!any(ok)) continue;
        const v8f tr = load8(sc.tr + o), ar = load8(sc.ar + o), ag = load8(sc.ag + o),
                  ab = load8(sc.ab + o), ad = load8(sc.ad + o);
        const v8f gr = load8(sc.gr + o), gg = load8(sc.gg + o), gb = load8(sc.gb + o),
                  gd = load8(sc.gd + o), tgT = load8(sc.tgT + o);
        const v8f one_minus = 1.f - alpha;
        const v8f inv_one_minus = 1.f / one_minus;  // one division for both uses
        const v8f tr_i = tr * inv_one_minus;        // transmittance in front of splat j
        const v8f w = alpha * tr_i;
        acc[kR] += and_zero(ok, w * gr);
        acc[kG] += and_zero(ok, w * gg);
        acc[kB] += and_zero(ok, w * gb);
        acc[kZ] += and_zero(ok, w * gd);
        const v8f dalpha =
            tr_i * ((sr - ar) * gr + (sg - ag) * gg + (sb - ab) * gb + (sz - ad) * gd) -
            tgT * inv_one_minus;
        store8(sc.ar + o, sel(ok, alpha * sr + one_minus * ar, ar));
        store8(sc.ag + o, sel(ok, alpha * sg + one_minus * ag, ag));
        store8(sc.ab + o, sel(ok, alpha * sb + one_minus * ab, ab));
        store8(sc.ad + o, sel(ok, alpha * sz + one_minus * ad, ad));
        store8(sc.tr + o, sel(ok, tr_i, tr));
        // Where alpha is clamped it is flat in o and G.
        const v8f da = and_zero(ok & (oG < R::kMaxAlpha), dalpha);
        acc[kOpacity] += G * da;
        const v8f dpow = oG * da;
        acc[kMx] += -(dpow * (ca * dx + cb * dy));
        acc[kMy] += -(dpow * (cc * dy + cb * dx));
        acc[kCa] += -(0.5f * dpow * dx * dx);
        acc[kCb] += -(dpow * dx * dy);
        acc[kCc] += -(0.5f * dpow * dy * dy);
      }
    }
    for (int k = 0; k < kNumGrads; ++k)
      dst[k] = hsum(acc[k]);
  }
}

// Only where AVX2 is there at run time (x86; the binary stays portable): elsewhere the
// generic loop of the caller runs, as fast as before on such machines.
#ifdef RMGS_RASTER_AVX2
[[RMGS_AVX2_TARGET]] void bwd_tile_avx2(const BwdTileF& c, int tile, BwdScratchF& sc) {
  bwd_tile_f32(c, tile, sc);
}
#endif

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
  const auto slot_grads = detail::alloc_uninit<T>(bins.num_entries() * kNumGrads);
  bool fast = false;  // the float kernel ran
#ifdef RMGS_RASTER_AVX2
  if constexpr (std::is_same_v<T, float>) {
    const BwdTileF ctx{&st.splats,
                       &bins,
                       &st,
                       &dL,
                       has_rgb,
                       has_depth,
                       has_alpha,
                       {bg[0], bg[1], bg[2]},
                       W,
                       H,
                       slot_grads.get()};
    fast = detail::simd::for_tiles_avx2<BwdScratchF>(
        bins.num_tiles(), [&](int tile, BwdScratchF& sc) { bwd_tile_avx2(ctx, tile, sc); });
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
      detail::gather_tile(st.splats, bins, tile, sc.splats);
      const int m = static_cast<int>(sc.splats.size());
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
        const detail::PixelRange box =
            j < max_taken ? detail::clip_box(pr, s) : detail::PixelRange{0, 0, 0, 0};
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
        std::copy(acc, acc + kNumGrads,
                  slot_grads.get() + std::size_t(bins.slots[base + j]) * kNumGrads);
      }
    });
  }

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
