// Forward compositing: per tile, per pixel, front to back (3DGS rules).
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <type_traits>

#include "render/cpu/composite.hpp"
#include "render/cpu/huge_pages.hpp"
#include "render/cpu/rasterizer.hpp"
#include "render/cpu/simd.hpp"

namespace rmgs::render::cpu {

using detail::Rules;
using detail::Splat;

namespace {
constexpr int kPix = kTileSize * kTileSize;

#ifdef RMGS_RASTER_X86
// The float tile kernels composite pixel-major: a block of one vector's pixels (8x2 with
// AVX-512, 8x1 with AVX2) keeps its colour, depth, transmittance and counts in registers
// and walks the splats that reach it in list order, until every pixel of it is saturated.
// Per pixel this is exactly the front-to-back loop of 3DGS (and of the portable loop
// below, which walks splat-major instead).
struct FwdScratchF {
  std::vector<Splat<float>> splats;  // the tile's list, gathered
  std::vector<std::int32_t> lists;   // per block, the splats (list indices) reaching it
  std::vector<std::int32_t> boxes;   // the splats' clip boxes (see fwd_tile)
  std::vector<std::uint8_t> hit;     // per splat: some pixel took it
};

struct FwdTileF {
  const std::vector<Splat<float>>* splats;
  const TileBins* bins;
  std::uint8_t* used;
  std::uint8_t* entry_hit;
  RenderImagesT<float>* img;
  ForwardState<float>* st;
  float bg[3];
  int W, H;
};

#define RMGS_SIMD_KERNELS "render/cpu/forward_tile.inl"
#include "render/cpu/simd_targets.inl"
#undef RMGS_SIMD_KERNELS
#endif

}  // namespace

template <class T>
void rasterize_projected_into(const ProjectedT<T>& proj, const Camera& cam,
                              const RasterOptions& opt, ForwardState<T>* state,
                              RenderImagesT<T>& img) {
  cam.check();
  const int W = cam.width, H = cam.height;
  const std::size_t n = proj.size(), npix = std::size_t(W) * H;
  ForwardState<T> local;
  ForwardState<T>& st = state ? *state : local;
  st.width = W;
  st.height = H;
  if (state && &state->proj != &proj) st.proj = proj;
  bin_tiles(proj, W, H, st.bins, &st.bin_scratch);
  detail::pack_splats(proj, st.splats);
  const TileBins& bins = st.bins;
  detail::reserve_huge(st.final_T, npix);
  detail::reserve_huge(st.n_taken, npix);
  st.final_T.assign(npix, T(1));
  st.n_taken.assign(npix, 0);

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
  std::vector<std::uint8_t>& used = st.used;  // by slot
  detail::reserve_huge(used, bins.num_entries());
  used.assign(bins.num_entries(), 0);
  detail::reserve_huge(st.entry_hit, bins.num_entries());
  st.entry_hit.resize(bins.num_entries());  // every entry is written below
  const T bg[3] = {T(opt.background[0]), T(opt.background[1]), T(opt.background[2])};

  bool fast = false;  // a float kernel ran
#ifdef RMGS_RASTER_X86
  if constexpr (std::is_same_v<T, float>) {
    const FwdTileF ctx{&st.splats, &bins, used.data(),           st.entry_hit.data(),
                       &img,       &st,   {bg[0], bg[1], bg[2]}, W,
                       H};
    fast = detail::simd::for_tiles_at<FwdScratchF>(
        simd_level(), bins.num_tiles(),
        [&](int tile, FwdScratchF& sc) { avx512::fwd_tile(ctx, tile, sc); },
        [&](int tile, FwdScratchF& sc) { avx2::fwd_tile(ctx, tile, sc); });
  }
#endif
  if (!fast) {
    // Splat-major per tile: each splat visits only the pixels of its alpha >= 1/255 box,
    // in depth order, which is exactly the per-pixel front-to-back loop of 3DGS.
    struct Scratch {
      std::vector<Splat<T>> splats;
      T tr[kPix], r[kPix], g[kPix], b[kPix], d[kPix];
      std::uint32_t taken[kPix], count[kPix];
      bool done[kPix];
    };
    tbb::enumerable_thread_specific<Scratch> scratch;
    tbb::parallel_for(0, bins.num_tiles(), [&](int tile) {
      Scratch& sc = scratch.local();
      const int m = detail::gather_tile(st.splats, bins, tile, sc.splats);
      const std::uint32_t base = bins.tile_offsets[tile];
      std::fill_n(st.entry_hit.begin() + base, m, std::uint8_t{0});  // the loop may stop early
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
        if (contributed) used[bins.slots[base + j]] = st.entry_hit[base + j] = 1;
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
}

template <class T>
RenderImagesT<T> rasterize_projected(const ProjectedT<T>& proj, const Camera& cam,
                                     const RasterOptions& opt, ForwardState<T>* state) {
  RenderImagesT<T> img;
  rasterize_projected_into(proj, cam, opt, state, img);
  return img;
}

template <class T>
void forward_into(const map::GaussiansT<T>& g, const Camera& cam, const RasterOptions& opt,
                  ForwardState<T>* state, RenderImagesT<T>& out) {
  cam.check();
  g.check_consistent();
  if (state) {  // project straight into the state: no copy
    project(g, cam, state->proj);
    rasterize_projected_into(state->proj, cam, opt, state, out);
    return;
  }
  ProjectedT<T> proj;
  project(g, cam, proj);
  rasterize_projected_into(proj, cam, opt, state, out);
}

template <class T>
RenderImagesT<T> forward(const map::GaussiansT<T>& g, const Camera& cam, const RasterOptions& opt,
                         ForwardState<T>* state) {
  RenderImagesT<T> img;
  forward_into(g, cam, opt, state, img);
  return img;
}

template RenderImagesT<float> rasterize_projected<float>(const ProjectedT<float>&, const Camera&,
                                                         const RasterOptions&,
                                                         ForwardState<float>*);
template RenderImagesT<double> rasterize_projected<double>(const ProjectedT<double>&, const Camera&,
                                                           const RasterOptions&,
                                                           ForwardState<double>*);
template void rasterize_projected_into<float>(const ProjectedT<float>&, const Camera&,
                                              const RasterOptions&, ForwardState<float>*,
                                              RenderImagesT<float>&);
template void rasterize_projected_into<double>(const ProjectedT<double>&, const Camera&,
                                               const RasterOptions&, ForwardState<double>*,
                                               RenderImagesT<double>&);
template void forward_into<float>(const map::GaussiansT<float>&, const Camera&,
                                  const RasterOptions&, ForwardState<float>*,
                                  RenderImagesT<float>&);
template void forward_into<double>(const map::GaussiansT<double>&, const Camera&,
                                   const RasterOptions&, ForwardState<double>*,
                                   RenderImagesT<double>&);
template RenderImagesT<float> forward<float>(const map::GaussiansT<float>&, const Camera&,
                                             const RasterOptions&, ForwardState<float>*);
template RenderImagesT<double> forward<double>(const map::GaussiansT<double>&, const Camera&,
                                               const RasterOptions&, ForwardState<double>*);

}  // namespace rmgs::render::cpu
