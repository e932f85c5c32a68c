// Forward compositing: per tile, per pixel, front to back (3DGS rules).
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "render/cpu/composite.hpp"
#include "render/cpu/rasterizer.hpp"

namespace rmgs::render::cpu {

using detail::Rules;
using detail::Splat;

namespace {
constexpr int kPix = kTileSize * kTileSize;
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
  bin_tiles(proj.means2d, proj.radii, proj.depths, W, H, st.bins);
  const TileBins& bins = st.bins;
  st.final_T.assign(npix, T(1));
  st.n_taken.assign(npix, 0);

  RenderImagesT<T> img;
  img.width = W;
  img.height = H;
  img.rgb.assign(3 * npix, T(0));
  img.depth.assign(npix, T(0));
  img.alpha.assign(npix, T(0));
  img.contributors.assign(npix, 0);
  std::vector<std::uint8_t> used(bins.num_entries(), 0);  // by slot
  const T bg[3] = {T(opt.background[0]), T(opt.background[1]), T(opt.background[2])};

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
    detail::gather_tile(proj, bins, tile, sc.splats);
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
