#include "sim/procedural_texture.hpp"

#include <algorithm>
#include <cmath>

#include "sim/interior_texture.hpp"

namespace rmgs::sim {
namespace {

// Inlined into the noise loops: the textures are the renderer's hottest code.
inline float hash01(std::int32_t x, std::int32_t y, std::uint32_t seed) {
  std::uint32_t h = seed * 0x9E3779B9u + 0x7F4A7C15u;
  h ^= static_cast<std::uint32_t>(x) * 0x85EBCA6Bu;
  h = (h ^ (h >> 15)) * 0x2C1B3C6Du;
  h ^= static_cast<std::uint32_t>(y) * 0xC2B2AE35u;
  h = (h ^ (h >> 13)) * 0x297A2D39u;
  h ^= h >> 16;
  return static_cast<float>(h >> 8) * (1.0f / 16777216.0f);
}

inline float noise2(float x, float y, std::uint32_t seed) {
  const float fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int32_t>(fx), iy = static_cast<std::int32_t>(fy);
  float tx = x - fx, ty = y - fy;
  tx = tx * tx * (3.0f - 2.0f * tx);
  ty = ty * ty * (3.0f - 2.0f * ty);
  const float a = hash01(ix, iy, seed), b = hash01(ix + 1, iy, seed);
  const float c = hash01(ix, iy + 1, seed), d = hash01(ix + 1, iy + 1, seed);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

using Eigen::Vector2f;
using Eigen::Vector3f;

float clamp01(float x) {
  return std::min(1.0f, std::max(0.0f, x));
}

float smoothstep(float a, float b, float x) {
  const float t = clamp01((x - a) / (b - a));
  return t * t * (3.0f - 2.0f * t);
}

// Box-filtered indicator of [a, b] over a window of width fw centred at x: edges of
// markings and windows stay antialiased in the camera and sharp for the LiDAR (fw ~ 0).
float band(float x, float a, float b, float fw) {
  fw = std::max(fw, 1e-4f);
  const float lo = std::max(x - 0.5f * fw, a);
  const float hi = std::min(x + 0.5f * fw, b);
  return std::max(0.0f, hi - lo) / fw;
}

// The same for the periodic set [a, b] + k * period with 0 <= a < b <= period. With the
// filter clamped to one period, a far-away pattern converges to its mean coverage.
float periodic_band(float x, float period, float a, float b, float fw) {
  fw = std::min(std::max(fw, 1e-4f), period);
  const float t = x - std::floor(x / period) * period;
  return std::min(1.0f,
                  band(t, a, b, fw) + band(t - period, a, b, fw) + band(t + period, a, b, fw));
}

// 1 when the feature (size in metres) is well resolved, 0 when it is below the footprint.
float detail(float feature, float footprint) {
  return clamp01(feature / std::max(footprint, 1e-6f) - 1.0f);
}

Vector3f mix(const Vector3f& a, const Vector3f& b, float t) {
  return a + (b - a) * t;
}

// fbm has a standard deviation of only ~0.12 about 0.5; natural ground and asphalt are
// more contrasted than that.
float stretch(float n, float k) {
  return clamp01(0.5f + (n - 0.5f) * k);
}

SurfaceSample ground(const Material& m, const Vector2f& uv, float fp) {
  const std::uint32_t s = m.pattern_seed;
  const float patch = smoothstep(0.42f, 0.6f, fbm(uv, 14.0f, 3, s, fp));
  const float d1 = stretch(fbm(uv, 0.8f, 5, s + 1, fp), 2.0f);
  const float d2 =
      stretch(fbm(uv, 1.2f, 6, s + 2, fp), 2.0f);  // mid-scale blotches survive the LOD
  const Vector3f grass = m.base_rgb * (0.5f + 1.0f * d1);
  const Vector3f gravel = Vector3f(0.36f, 0.33f, 0.29f) * (0.45f + 1.1f * d2);
  const float refl = (m.reflectivity + (0.45f - m.reflectivity) * patch) * (0.8f + 0.4f * d1);
  return {mix(grass, gravel, patch), refl};
}

SurfaceSample road(const Material& m, const Vector2f& uv, float fp) {
  const std::uint32_t s = m.pattern_seed;
  const float fine = stretch(fbm(uv, 0.3f, 4, s, fp), 1.5f);
  const float coarse = fbm(uv, 6.0f, 2, s + 1, fp);
  const Vector3f asphalt = m.base_rgb * (0.6f + 0.8f * fine) * (0.75f + 0.5f * coarse);
  // Dashed centre line (3 m on, 3 m off, 15 cm wide) and solid edge lines 30 cm inside.
  const float hw = m.road_half_width;
  const float dash =
      periodic_band(uv.x(), 6.0f, 0.0f, 3.0f, fp) * band(uv.y(), -0.075f, 0.075f, fp);
  const float edge = band(std::abs(uv.y()), hw - 0.45f, hw - 0.3f, fp);
  const float mark = std::min(1.0f, dash + edge);
  const float wear = 0.7f + 0.3f * fbm(uv, 0.5f, 2, s + 2, fp);
  const Vector3f paint = Vector3f(0.8f, 0.8f, 0.74f) * wear;
  const float refl = m.reflectivity * (0.8f + 0.4f * fine) * (1.0f - mark) + 0.85f * wear * mark;
  return {mix(asphalt, paint, mark), refl};
}

Vector3f wall_pattern(const Material& m, const Vector2f& p, float fp, float floor_h) {
  const std::uint32_t s = m.pattern_seed;
  switch (s % 3) {
    case 0: {  // running-bond brick 24 x 7.5 cm with 1.2 cm mortar
      const float bh = 0.075f, bw = 0.24f, mortar = 0.012f;
      const float row = std::floor(p.y() / bh);
      const float u = p.x() + (static_cast<int>(row) & 1 ? 0.5f * bw : 0.0f);
      const float brick =
          periodic_band(p.y(), bh, mortar, bh, fp) * periodic_band(u, bw, mortar, bw, fp);
      const float h = hash01(static_cast<int>(std::floor(u / bw)), static_cast<int>(row), s);
      const float var = 0.5f + (h - 0.5f) * detail(bh, fp);
      const Vector3f brick_rgb = m.base_rgb * (0.7f + 0.6f * var);
      return mix(Vector3f(0.55f, 0.53f, 0.5f), brick_rgb, brick);
    }
    case 1: {  // concrete panels with dark joints
      const float pw = 1.5f, ph = 0.5f * floor_h, joint = 0.03f;
      const float panel =
          periodic_band(p.x(), pw, joint, pw, fp) * periodic_band(p.y(), ph, joint, ph, fp);
      const float h = hash01(static_cast<int>(std::floor(p.x() / pw)),
                             static_cast<int>(std::floor(p.y() / ph)), s);
      const float tint = 0.85f + 0.3f * (0.5f + (h - 0.5f) * detail(pw, fp));
      const Vector3f rgb = m.base_rgb * tint * (0.8f + 0.4f * fbm(p, 0.4f, 3, s + 5, fp));
      return mix(Vector3f(0.12f, 0.12f, 0.12f), rgb, panel);
    }
    default: {  // plaster with stains
      const float fine = fbm(p, 0.5f, 4, s + 5, fp);
      const float stain = fbm(Vector2f(p.x(), 0.3f * p.y()), 3.0f, 2, s + 6, fp);
      return m.base_rgb * (0.7f + 0.5f * fine) * (0.8f + 0.4f * stain);
    }
  }
}

SurfaceSample facade(const Material& m, const Vector2f& uv, const Vector3f& n, float fp) {
  const std::uint32_t s = m.pattern_seed;
  if (std::abs(n.z()) > 0.7f) {  // roofs and undersides: gravel
    const float g = fbm(uv, 0.6f, 4, s + 7, fp);
    return {Vector3f(0.24f, 0.23f, 0.22f) * (0.55f + 0.9f * g), 0.2f * (0.8f + 0.4f * g)};
  }
  const Vector2f p(uv.x() + 13.0f * hash01(0, 0, s), uv.y());
  const float floor_h = (s % 3 == 1) ? 3.6f : 3.2f;
  const float col = 2.4f + 0.4f * static_cast<float>((s / 3) % 4);
  const float ww = col * (0.45f + 0.1f * static_cast<float>((s / 12) % 3));
  const float sill = 0.9f, wh = 1.5f, frame_w = 0.08f;
  const float x0 = 0.5f * (col - ww), x1 = 0.5f * (col + ww);
  const float win =
      periodic_band(p.x(), col, x0, x1, fp) * periodic_band(p.y(), floor_h, sill, sill + wh, fp);
  const float outer = periodic_band(p.x(), col, x0 - frame_w, x1 + frame_w, fp) *
                      periodic_band(p.y(), floor_h, sill - frame_w, sill + wh + frame_w, fp);
  const float frame = std::max(0.0f, outer - win);
  // Per-window glass brightness (curtains, reflections): strong photometric texture.
  const float gh = hash01(static_cast<int>(std::floor(p.x() / col)),
                          static_cast<int>(std::floor(p.y() / floor_h)), s + 3);
  const float gv = 0.5f + (gh - 0.5f) * detail(col, fp);
  const Vector3f glass = Vector3f(0.05f, 0.07f, 0.1f) + gv * Vector3f(0.3f, 0.27f, 0.2f);
  const Vector3f frame_rgb(0.7f, 0.7f, 0.68f);
  Vector3f wall = wall_pattern(m, p, fp, floor_h);
  const float plinth = band(p.y(), -100.0f, 0.6f, fp);
  wall = mix(wall, Vector3f(0.33f, 0.32f, 0.3f), plinth);
  const float wall_cov = std::max(0.0f, 1.0f - outer);
  const Vector3f albedo = wall * wall_cov + frame_rgb * frame + glass * win;
  const float g = fbm(p, 0.7f, 2, s + 9, fp);
  const float refl = m.reflectivity * (0.85f + 0.3f * g) * wall_cov + 0.5f * frame + 0.05f * win;
  return {albedo, refl};
}

SurfaceSample pole(const Material& m, const Vector2f& uv, float fp) {
  const float g = fbm(uv, 0.3f, 3, m.pattern_seed, fp);
  // A white retro-reflective band 0.8-1.0 m above the foot: bright in camera and LiDAR.
  const float stripe = band(uv.y(), 0.8f, 1.0f, fp);
  const Vector3f paint = m.base_rgb * (0.75f + 0.5f * g);
  const float refl = m.reflectivity * (0.85f + 0.3f * g) * (1.0f - stripe) + 0.9f * stripe;
  return {mix(paint, Vector3f(0.85f, 0.85f, 0.85f), stripe), refl};
}

SurfaceSample clutter(const Material& m, const Vector2f& uv, float fp) {
  const std::uint32_t s = m.pattern_seed;
  const float g = fbm(uv, 0.3f, 4, s, fp);
  float refl = m.reflectivity * (0.85f + 0.3f * g);
  switch (s % 4) {
    case 1: {  // wood grain
      const float grain = fbm(Vector2f(uv.x() * 0.15f, uv.y() * 4.0f), 0.4f, 3, s + 1, fp);
      return {m.base_rgb * (0.55f + 0.9f * grain), refl};
    }
    case 2: {  // parked car: paint, dark window band, dark tyres/bumper band
      const Vector3f paint = m.base_rgb * (0.85f + 0.3f * fbm(uv, 1.0f, 2, s + 1, fp));
      const float glass = band(uv.y(), 0.95f, 1.4f, fp);
      const float low = band(uv.y(), -1.0f, 0.3f, fp);
      const float dark = std::min(1.0f, glass + low);
      refl = refl * (1.0f - dark) + 0.08f * dark;
      return {mix(paint, Vector3f(0.04f, 0.04f, 0.05f), dark), refl};
    }
    case 3: {  // road sign: retro-reflective diagonal stripes
      const float stripe = periodic_band(uv.x() + uv.y(), 0.3f, 0.0f, 0.15f, fp);
      return {mix(m.base_rgb, Vector3f(0.9f, 0.9f, 0.9f), stripe), 0.9f};
    }
    default:
      return {m.base_rgb * (0.65f + 0.7f * g), refl};
  }
}

SurfaceSample tree(const Material& m, const Vector2f& uv, float fp) {
  const std::uint32_t s = m.pattern_seed;
  if (s % 2 == 1) {  // bark: vertical streaks
    const float g = fbm(Vector2f(uv.x() * 4.0f, uv.y() * 0.5f), 0.3f, 3, s, fp);
    return {m.base_rgb * (0.55f + 0.9f * g), m.reflectivity * (0.8f + 0.4f * g)};
  }
  const float g = fbm(uv, 0.4f, 4, s, fp);  // leaf clumps: high contrast
  return {m.base_rgb * (0.3f + 1.4f * g), m.reflectivity * (0.75f + 0.5f * g)};
}

}  // namespace

float cell_hash01(std::int32_t x, std::int32_t y, std::uint32_t seed) {
  return hash01(x, y, seed);
}

float value_noise(float x, float y, std::uint32_t seed) {
  return noise2(x, y, seed);
}

float fbm(const Vector2f& p, float wavelength, int octaves, std::uint32_t seed, float footprint) {
  float sum = 0, norm = 0, amp = 1, lambda = wavelength;
  for (int o = 0; o < octaves; ++o) {
    const float w = clamp01(0.5f * (lambda / std::max(footprint, 1e-6f) - 2.0f));
    const float inv = 1.0f / lambda;
    // Octave-specific offsets decorrelate the lattices of successive octaves.
    const float n = w > 0 ? noise2(p.x() * inv + 17.3f * o, p.y() * inv - 9.1f * o,
                                   seed + 101u * static_cast<std::uint32_t>(o))
                          : 0.5f;
    sum += amp * (w * n + (1.0f - w) * 0.5f);
    norm += amp;
    amp *= 0.5f;
    lambda *= 0.5f;
  }
  return sum / norm;
}

SurfaceSample sample_surface(const Material& material, const Eigen::Vector2f& uv,
                             const Eigen::Vector3f& normal, float footprint) {
  SurfaceSample out;
  switch (material.kind) {
    case SurfaceKind::kGround:
      out = ground(material, uv, footprint);
      break;
    case SurfaceKind::kRoad:
      out = road(material, uv, footprint);
      break;
    case SurfaceKind::kFacade:
      out = facade(material, uv, normal, footprint);
      break;
    case SurfaceKind::kPole:
      out = pole(material, uv, footprint);
      break;
    case SurfaceKind::kClutter:
      out = clutter(material, uv, footprint);
      break;
    case SurfaceKind::kTree:
      out = tree(material, uv, footprint);
      break;
    case SurfaceKind::kInterior:
      out = interior_surface(material, uv, normal, footprint);
      break;
  }
  out.albedo = out.albedo.cwiseMax(0.0f).cwiseMin(1.0f);
  out.reflectivity = clamp01(out.reflectivity);
  return out;
}

}  // namespace rmgs::sim
