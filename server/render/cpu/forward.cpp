// Forward compositing: per tile, per pixel, front to back (3DGS rules).
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <type_traits>

#include "render/cpu/composite.hpp"
#include "render/cpu/huge_pages.hpp"
#include "render/cpu/rasterizer.hpp"
#include "render/cpu/simd8.hpp"

namespace rmgs::render::cpu {

using detail::Rules;
using detail::Splat;

namespace {
constexpr int kPix = kTileSize * kTileSize;

// The float tile kernel: the splat-major loop below (rasterize_projected) with 8 pixels of
// a tile row per vector, branch-free per lane (selects), with identical per-pixel results.
struct FwdScratchF {
  std::vector<Splat<float>> splats;
  float tr[kPix], r[kPix], g[kPix], b[kPix], d[kPix];
  std::int32_t taken[kPix], count[kPix], done[kPix];
};

struct FwdTileF {
  const std::vector<Splat<float>>* splats;
  const TileBins* bins;
  std::uint8_t* used;
  RenderImagesT<float>* img;
  ForwardState<float>* st;
  float bg[3];
  int W, H;
};

RMGS_SIMD_INLINE void fwd_tile_f32(const FwdTileF& c, int tile, FwdScratchF& sc) {
  using namespace detail::simd;
  using R = Rules<float>;
  const TileBins& bins = *c.bins;
  detail::gather_tile(*c.splats, bins, tile, sc.splats);
  const std::uint32_t base = bins.tile_offsets[tile];
  const int m = static_cast<int>(sc.splats.size());
  const detail::PixelRange pr = detail::tile_pixels(tile, bins.tiles_x, c.W, c.H);
  int active = (pr.x1 - pr.x0) * (pr.y1 - pr.y0);
  std::fill(sc.tr, sc.tr + kPix, 1.f);
  std::fill(sc.r, sc.r + kPix, 0.f);
  std::fill(sc.g, sc.g + kPix, 0.f);
  std::fill(sc.b, sc.b + kPix, 0.f);
  std::fill(sc.d, sc.d + kPix, 0.f);
  std::fill(sc.taken, sc.taken + kPix, 0);
  std::fill(sc.count, sc.count + kPix, 0);
  std::fill(sc.done, sc.done + kPix, 0);
  for (int j = 0; j < m && active > 0; ++j) {
    const Splat<float>& s = sc.splats[j];
    if (j + 4 < m) __builtin_prefetch(c.used + bins.slots[base + j + 4], 1);
    const detail::PixelRange box = detail::clip_box(pr, s);
    if (box.x1 <= box.x0 || box.y1 <= box.y0) continue;
    const int bx0 = box.x0 - pr.x0, bx1 = box.x1 - pr.x0;
    const int c0 = bx0 >> 3, c1 = (bx1 - 1) >> 3;
    const v8f mx = splat8(s.mx), ca = splat8(s.ca), cb = splat8(s.cb);
    const v8f op = splat8(s.opacity), minp = splat8(s.min_power);
    const v8i jn = splat8i(j + 1);
    v8i contributed = splat8i(0), killed = splat8i(0);
    for (int py = box.y0; py < box.y1; ++py) {
      const float dys = s.my - float(py);
      const v8f dy = splat8(dys);
      const float ccdd = s.cc * dys * dys;
      const int row = (py - pr.y0) * kTileSize;
      for (int ch = c0; ch <= c1; ++ch) {
        const int o = row + 8 * ch;
        const v8i col = iota8i() + 8 * ch;
        const v8i done = load8i(sc.done + o);
        const v8i live = (col >= bx0) & (col < bx1) & ~done;
        if (!any(live)) continue;
        const v8f dx = mx - (splat8(float(pr.x0 + 8 * ch)) + iota8());
        const v8f power = -0.5f * (ca * dx * dx + ccdd) - cb * dx * dy;
        const v8i in_range = ~((power > 0.f) | (power < minp));
        const v8f oG = op * exp8(power);
        const v8f alpha = sel(oG < R::kMaxAlpha, oG, splat8(R::kMaxAlpha));
        const v8i cand = live & in_range & ~(alpha < R::kMinAlpha);
        if (!any(cand)) continue;
        const v8f tr = load8(sc.tr + o);
        const v8f next = tr * (1.f - alpha);
        const v8i low = next < R::kMinTransmittance;
        const v8i kill = cand & low, take = cand & ~low;
        store8i(sc.done + o, done | kill);
        killed -= kill;  // lanes are -1 where set
        const v8f w = alpha * tr;
        store8(sc.r + o, sel(take, load8(sc.r + o) + s.r * w, load8(sc.r + o)));
        store8(sc.g + o, sel(take, load8(sc.g + o) + s.g * w, load8(sc.g + o)));
        store8(sc.b + o, sel(take, load8(sc.b + o) + s.b * w, load8(sc.b + o)));
        store8(sc.d + o, sel(take, load8(sc.d + o) + s.z * w, load8(sc.d + o)));
        store8(sc.tr + o, sel(take, next, tr));
        store8i(sc.taken + o, seli(take, jn, load8i(sc.taken + o)));
        store8i(sc.count + o, load8i(sc.count + o) - take);
        contributed |= take;
      }
    }
    for (int l = 0; l < 8; ++l)
      active -= killed[l];
    if (any(contributed)) c.used[bins.slots[base + j]] = 1;
  }
  RenderImagesT<float>& img = *c.img;
  ForwardState<float>& st = *c.st;
  for (int py = pr.y0; py < pr.y1; ++py)
    for (int px = pr.x0; px < pr.x1; ++px) {
      const int q = (py - pr.y0) * kTileSize + (px - pr.x0);
      const std::size_t p = std::size_t(py) * c.W + px;
      img.rgb[3 * p] = sc.r[q] + sc.tr[q] * c.bg[0];
      img.rgb[3 * p + 1] = sc.g[q] + sc.tr[q] * c.bg[1];
      img.rgb[3 * p + 2] = sc.b[q] + sc.tr[q] * c.bg[2];
      img.depth[p] = sc.d[q];
      img.alpha[p] = 1.f - sc.tr[q];
      img.contributors[p] = static_cast<std::uint32_t>(sc.count[q]);
      st.final_T[p] = sc.tr[q];
      st.n_taken[p] = static_cast<std::uint32_t>(sc.taken[q]);
    }
}

// Only where AVX2 is there at run time (x86; the binary stays portable): elsewhere the
// generic loop of the caller runs, as fast as before on such machines.
#ifdef RMGS_RASTER_AVX2
[[RMGS_AVX2_TARGET]] void fwd_tile_avx2(const FwdTileF& c, int tile, FwdScratchF& sc) {
  fwd_tile_f32(c, tile, sc);
}
#endif

}  // namespace

template <class T>
RenderImagesT<T> rasterize_projected(const ProjectedT<T>& proj, const Camera& cam,
                                     const RasterOptions& opt, ForwardState<T>* state) {
  cam.check();
  const int W = cam.width, H = cam.height;
  const std::size_t n = proj.size(), npix = std::size_t(W) * H;
  ForwardState<T> local;
  ForwardState<T>& st = state ? *state : local;
  st.width = W;
  st.height = H;
  if (state && &state->proj != &proj) st.proj = proj;
  bin_tiles(proj, W, H, st.bins);
  detail::pack_splats(proj, st.splats);
  const TileBins& bins = st.bins;
  detail::reserve_huge(st.final_T, npix);
  detail::reserve_huge(st.n_taken, npix);
  st.final_T.assign(npix, T(1));
  st.n_taken.assign(npix, 0);

  RenderImagesT<T> img;
  img.width = W;
  img.height = H;
  detail::reserve_huge(img.rgb, 3 * npix);
  detail::reserve_huge(img.depth, npix);
  detail::reserve_huge(img.alpha, npix);
  detail::reserve_huge(img.contributors, npix);
  img.rgb.assign(3 * npix, T(0));
  img.depth.assign(npix, T(0));
  img.alpha.assign(npix, T(0));
  img.contributors.assign(npix, 0);
  std::vector<std::uint8_t> used;  // by slot
  detail::reserve_huge(used, bins.num_entries());
  used.assign(bins.num_entries(), 0);
  const T bg[3] = {T(opt.background[0]), T(opt.background[1]), T(opt.background[2])};

  // Splat-major per tile: each splat visits only the pixels of its alpha >= 1/255 box,
  // in depth order, which is exactly the per-pixel front-to-back loop of 3DGS.
  bool fast = false;  // the float kernel ran
#ifdef RMGS_RASTER_AVX2
  if constexpr (std::is_same_v<T, float>) {
    const FwdTileF ctx{&st.splats, &bins, used.data(), &img, &st, {bg[0], bg[1], bg[2]}, W, H};
    fast = detail::simd::for_tiles_avx2<FwdScratchF>(
        bins.num_tiles(), [&](int tile, FwdScratchF& sc) { fwd_tile_avx2(ctx, tile, sc); });
  }
#endif
  if (!fast) {
    struct Scratch {
      std::vector<Splat<T>> splats;
      T tr[kPix], r[kPix], g[kPix], b[kPix], d[kPix];
      std::uint32_t taken[kPix], count[kPix];
      bool done[kPix];
    };
    tbb::enumerable_thread_specific<Scratch> scratch;
    tbb::parallel_for(0, bins.num_tiles(), [&](int tile) {
      Scratch& sc = scratch.local();
      detail::gather_tile(st.splats, bins, tile, sc.splats);
      const std::uint32_t base = bins.tile_offsets[tile];
      const int m = static_cast<int>(sc.splats.size());
      const detail::PixelRange pr = detail::tile_pixels(tile, bins.tiles_x, W, H);
      int active = (pr.x1 - pr.x0) * (pr.y1 - pr.y0);
      std::fill(sc.tr, sc.tr + kPix, T(1));
      std::fill(sc.r, sc.r + kPix, T(0));
      std::fill(sc.g, sc.g + kPix, T(0));
      std::fill(sc.b, sc.b + kPix, T(0));
      std::fill(sc.d, sc.d + kPix, T(0));
      std::fill(sc.taken, sc.taken + kPix, 0u);
      std::fill(sc.count, sc.count + kPix, 0u);
      std::fill(sc.done, sc.done + kPix, false);
      for (int j = 0; j < m && active > 0; ++j) {
        const Splat<T>& s = sc.splats[j];
        const detail::PixelRange box = detail::clip_box(pr, s);
        bool contributed = false;
        for (int py = box.y0; py < box.y1; ++py) {
          const T dy = s.my - T(py);
          const int row = (py - pr.y0) * kTileSize - pr.x0;
          for (int px = box.x0; px < box.x1; ++px) {
            const int q = row + px;
            if (sc.done[q]) continue;
            const T power = detail::power_at(s, s.mx - T(px), dy);
            if (power > T(0) || power < s.min_power) continue;
            const T alpha = std::min(Rules<T>::kMaxAlpha, s.opacity * detail::exp_fast(power));
            if (alpha < Rules<T>::kMinAlpha) continue;
            const T next = sc.tr[q] * (T(1) - alpha);
            if (next < Rules<T>::kMinTransmittance) {
              sc.done[q] = true;
              --active;
              continue;
            }
            const T w = alpha * sc.tr[q];
            sc.r[q] += s.r * w;
            sc.g[q] += s.g * w;
            sc.b[q] += s.b * w;
            sc.d[q] += s.z * w;
            sc.tr[q] = next;
            sc.taken[q] = static_cast<std::uint32_t>(j + 1);
            ++sc.count[q];
            contributed = true;
          }
        }
        if (contributed) used[bins.slots[base + j]] = 1;
      }
      for (int py = pr.y0; py < pr.y1; ++py)
        for (int px = pr.x0; px < pr.x1; ++px) {
          const int q = (py - pr.y0) * kTileSize + (px - pr.x0);
          const std::size_t p = std::size_t(py) * W + px;
          img.rgb[3 * p] = sc.r[q] + sc.tr[q] * bg[0];
          img.rgb[3 * p + 1] = sc.g[q] + sc.tr[q] * bg[1];
          img.rgb[3 * p + 2] = sc.b[q] + sc.tr[q] * bg[2];
          img.depth[p] = sc.d[q];
          img.alpha[p] = T(1) - sc.tr[q];
          img.contributors[p] = sc.count[q];
          st.final_T[p] = sc.tr[q];
          st.n_taken[p] = sc.taken[q];
        }
    });
  }

  img.visible.assign(n, 0);
  img.radius_px.assign(n, 0.f);
  tbb::parallel_for(std::size_t(0), n, [&](std::size_t i) {
    img.radius_px[i] = static_cast<float>(proj.radii[i]);
    for (std::uint32_t s = bins.gaussian_offsets[i]; s < bins.gaussian_offsets[i + 1]; ++s)
      if (used[s]) {
        img.visible[i] = 1;
        break;
      }
  });
  return img;
}

template <class T>
RenderImagesT<T> forward(const map::GaussiansT<T>& g, const Camera& cam, const RasterOptions& opt,
                         ForwardState<T>* state) {
  cam.check();
  g.check_consistent();
  if (state) {  // project straight into the state: no copy
    project(g, cam, state->proj);
    return rasterize_projected(state->proj, cam, opt, state);
  }
  ProjectedT<T> proj;
  project(g, cam, proj);
  return rasterize_projected(proj, cam, opt, state);
}

template RenderImagesT<float> rasterize_projected<float>(const ProjectedT<float>&, const Camera&,
                                                         const RasterOptions&,
                                                         ForwardState<float>*);
template RenderImagesT<double> rasterize_projected<double>(const ProjectedT<double>&, const Camera&,
                                                           const RasterOptions&,
                                                           ForwardState<double>*);
template RenderImagesT<float> forward<float>(const map::GaussiansT<float>&, const Camera&,
                                             const RasterOptions&, ForwardState<float>*);
template RenderImagesT<double> forward<double>(const map::GaussiansT<double>&, const Camera&,
                                               const RasterOptions&, ForwardState<double>*);

}  // namespace rmgs::render::cpu
