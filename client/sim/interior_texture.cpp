#include "sim/interior_texture.hpp"

#include <algorithm>
#include <cmath>

namespace rmgs::sim {
namespace {

using Eigen::Vector2f;
using Eigen::Vector3f;

float clamp01(float x) {
  return std::min(1.0f, std::max(0.0f, x));
}

Vector3f mix(const Vector3f& a, const Vector3f& b, float t) {
  return a + (b - a) * t;
}

// Fraction of the window [x - fw/2, x + fw/2] inside [a, b]: a box-filtered edge, sharp
// for the LiDAR (fw ~ 0) and antialiased in the camera.
float coverage(float x, float a, float b, float fw) {
  fw = std::max(fw, 1e-4f);
  const float lo = std::max(x - 0.5f * fw, a), hi = std::min(x + 0.5f * fw, b);
  return std::max(0.0f, hi - lo) / fw;
}

// The same for [a, b] + k * period (0 <= a < b <= period); far away it tends to the mean.
float periodic_coverage(float x, float period, float a, float b, float fw) {
  fw = std::min(std::max(fw, 1e-4f), period);
  const float t = x - std::floor(x / period) * period;
  return std::min(1.0f, coverage(t, a, b, fw) + coverage(t - period, a, b, fw) +
                            coverage(t + period, a, b, fw));
}

// 1 when a feature of this size (m) is resolved, 0 below the footprint.
float resolved(float feature, float footprint) {
  return clamp01(feature / std::max(footprint, 1e-6f) - 1.0f);
}

// A per-cell random value that fades to 0.5 where the cells are not resolved.
float cell_value(std::int32_t x, std::int32_t y, std::uint32_t seed, float cell, float fp) {
  return 0.5f + (cell_hash01(x, y, seed) - 0.5f) * resolved(cell, fp);
}

std::int32_t cell_of(float x, float size) {
  return static_cast<std::int32_t>(std::floor(x / size));
}

// Saturated poster colours.
Vector3f palette(float h) {
  static const Vector3f colours[8] = {
      {0.85f, 0.12f, 0.1f}, {0.95f, 0.75f, 0.1f}, {0.1f, 0.35f, 0.8f}, {0.1f, 0.6f, 0.25f},
      {0.9f, 0.9f, 0.88f},  {0.08f, 0.08f, 0.1f}, {0.9f, 0.45f, 0.1f}, {0.55f, 0.2f, 0.6f}};
  return colours[std::min(7, static_cast<int>(h * 8.0f))];
}

// Poster content at q (metres from its lower-left corner) of a w x h poster.
Vector3f poster_content(const Vector2f& q, float w, float h, std::uint32_t s, float fp) {
  const float margin = 0.03f;
  const float inner =
      coverage(q.x(), margin, w - margin, fp) * coverage(q.y(), margin, h - margin, fp);
  const Vector3f paper(0.92f, 0.92f, 0.9f);
  // Upper 55 %: a photo-like picture of colour blocks under coloured noise.
  const float block = 0.1f;
  const std::int32_t bx = cell_of(q.x(), block), by = cell_of(q.y(), block);
  const Vector3f tint =
      mix(Vector3f(0.5f, 0.5f, 0.5f), palette(cell_hash01(bx, by, s + 11)), resolved(block, fp));
  const float n = fbm(q, 0.15f, 3, s + 12, fp);
  const Vector3f picture = tint * (0.45f + 1.1f * n);
  const float pic = coverage(q.y(), 0.45f * h, h - 2 * margin, fp);
  // Lower 40 %: lines of dark text, words of random length.
  const float pitch = 0.045f, ink_h = 0.025f;
  const std::int32_t line = cell_of(q.y(), pitch);
  const float word = 0.06f + 0.1f * cell_hash01(line, cell_of(q.x(), 0.16f), s + 13);
  const float in_word = coverage(q.x() - 0.16f * std::floor(q.x() / 0.16f), 0.0f, word, fp);
  const float text = periodic_coverage(q.y(), pitch, 0.0f, ink_h, fp) * in_word *
                     coverage(q.y(), 2 * margin, 0.4f * h, fp) *
                     coverage(q.x(), 2 * margin, w - 2 * margin, fp);
  const Vector3f ink = palette(cell_hash01(0, 0, s + 14)) * 0.5f;
  Vector3f c = mix(paper, picture, pic);
  c = mix(c, ink, text);
  return mix(paper, c, inner);
}

SurfaceSample wall(const Material& m, const Vector2f& p, float fp) {
  const std::uint32_t s = m.pattern_seed;
  const float fine = fbm(p, 0.35f, 4, s + 1, fp);
  const float stain = fbm(Vector2f(0.5f * p.x(), p.y()), 2.0f, 2, s + 2, fp);
  Vector3f albedo = m.base_rgb * (0.7f + 0.6f * fine) * (0.8f + 0.4f * stain);
  float refl = m.reflectivity * (0.85f + 0.3f * fine);

  // Dado of 30 x 15 cm glazed tiles, white and teal, below 1.1 m.
  const float tw = 0.3f, th = 0.15f, grout = 0.008f;
  const float tile =
      periodic_coverage(p.x(), tw, grout, tw, fp) * periodic_coverage(p.y(), th, grout, th, fp);
  const float which = cell_value(cell_of(p.x(), tw), cell_of(p.y(), th), s + 3, th, fp);
  const Vector3f tile_rgb = mix(Vector3f(0.85f, 0.85f, 0.8f), Vector3f(0.15f, 0.4f, 0.5f), which);
  const Vector3f dado = mix(Vector3f(0.4f, 0.38f, 0.35f), tile_rgb, tile);
  const float in_dado = coverage(p.y(), -100.0f, 1.1f, fp);
  albedo = mix(albedo, dado, in_dado);
  // A painted band above it.
  albedo = mix(albedo, Vector3f(0.6f, 0.12f, 0.08f), coverage(p.y(), 1.1f, 1.2f, fp));

  // Posters, one per 2.2 m bay (most bays), hung 1.35-1.55 m above the floor.
  const float bay = 2.2f;
  const std::int32_t k = cell_of(p.x(), bay);
  if (cell_hash01(k, 0, s + 4) < 0.85f) {
    const float w = 0.7f + 0.5f * cell_hash01(k, 1, s + 4);
    const float h = 0.8f + 0.4f * cell_hash01(k, 2, s + 4);
    const float x0 = static_cast<float>(k) * bay + (bay - w) * cell_hash01(k, 3, s + 4);
    const float y0 = 1.35f + 0.2f * cell_hash01(k, 4, s + 4);
    const float cov = coverage(p.x(), x0, x0 + w, fp) * coverage(p.y(), y0, y0 + h, fp);
    if (cov > 0) {
      const std::uint32_t ps = s + 97u * static_cast<std::uint32_t>(k);
      albedo = mix(albedo, poster_content(Vector2f(p.x() - x0, p.y() - y0), w, h, ps, fp), cov);
      refl = refl * (1.0f - cov) + 0.6f * cov;
    }
  }
  return {albedo, refl};
}

SurfaceSample floor_tiles(const Material& m, const Vector2f& p, float fp) {
  const std::uint32_t s = m.pattern_seed;
  const float size = 0.6f, grout = 0.01f;
  const float tile = periodic_coverage(p.x(), size, grout, size, fp) *
                     periodic_coverage(p.y(), size, grout, size, fp);
  const std::int32_t ix = cell_of(p.x(), size), iy = cell_of(p.y(), size);
  // Checkerboard of light and dark terrazzo, each tile a little different.
  const float checker = ((ix + iy) & 1) ? 1.0f : 0.0f;
  const float dark = 0.5f + (checker - 0.5f) * resolved(size, fp);
  const float tint = 0.85f + 0.3f * cell_value(ix, iy, s + 1, size, fp);
  const float speckle = clamp01(0.5f + 2.5f * (fbm(p, 0.05f, 3, s + 2, fp) - 0.5f));
  const float scuff = fbm(p, 1.5f, 2, s + 3, fp);
  const Vector3f base = mix(m.base_rgb, m.base_rgb * 0.35f, dark) * tint;
  const Vector3f terrazzo = base * (0.7f + 0.6f * speckle) * (0.85f + 0.3f * scuff);
  const Vector3f albedo = mix(Vector3f(0.2f, 0.2f, 0.2f), terrazzo, tile);
  return {albedo, m.reflectivity * (0.8f + 0.4f * speckle)};
}

SurfaceSample ceiling(const Material& m, const Vector2f& p, const Vector3f& n, float fp) {
  const std::uint32_t s = m.pattern_seed;
  if (std::abs(n.z()) < 0.7f) {  // the slab's outer faces: board-marked concrete
    const float g = fbm(Vector2f(p.x(), 4.0f * p.y()), 0.5f, 3, s + 1, fp);
    return {Vector3f(0.5f, 0.5f, 0.48f) * (0.7f + 0.6f * g), m.reflectivity * (0.8f + 0.4f * g)};
  }
  const float size = 0.6f, bar = 0.0125f;
  const float panel = periodic_coverage(p.x(), size, bar, size - bar, fp) *
                      periodic_coverage(p.y(), size, bar, size - bar, fp);
  const std::int32_t ix = cell_of(p.x(), size), iy = cell_of(p.y(), size);
  const float perforation = fbm(p, 0.04f, 2, s + 2, fp);
  const Vector3f tile = m.base_rgb * (0.85f + 0.2f * cell_value(ix, iy, s + 3, size, fp)) *
                        (0.8f + 0.4f * perforation);
  // Every 4th panel along x is a light: bright diffuser with a dark louvre pattern.
  const float is_light = ((ix & 3) == 1 && (iy & 1) == 0) ? 1.0f : 0.0f;
  const float louvre = periodic_coverage(p.x(), 0.1f, 0.0f, 0.02f, fp);
  const Vector3f light = mix(Vector3f(0.97f, 0.97f, 0.95f), Vector3f(0.3f, 0.3f, 0.32f), louvre);
  const float r = resolved(size, fp);  // unresolved: the mean light coverage, 1/8
  const Vector3f inner = mix(tile, light, r * is_light + (1.0f - r) * 0.125f);
  const Vector3f albedo = mix(Vector3f(0.75f, 0.75f, 0.73f), inner, panel);
  return {albedo, m.reflectivity * (0.85f + 0.3f * perforation)};
}

}  // namespace

SurfaceSample interior_surface(const Material& material, const Eigen::Vector2f& uv,
                               const Eigen::Vector3f& normal, float footprint) {
  switch (material.pattern_seed % 3) {
    case kInteriorWall:
      return wall(material, uv, footprint);
    case kInteriorFloor:
      return floor_tiles(material, uv, footprint);
    default:
      return ceiling(material, uv, normal, footprint);
  }
}

}  // namespace rmgs::sim
