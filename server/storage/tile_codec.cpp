#include "storage/tile_codec.hpp"
#include "storage/byte_io.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/error.hpp"

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "tile_codec.cpp writes the little-endian wire format by memcpy of host values"
#endif

namespace rmgs::storage {
namespace {

constexpr double kSqrt2 = 1.4142135623730951;

std::string gaussian_name(std::size_t i) {
  return "Gaussian " + std::to_string(i);
}

bool finite3(const Eigen::Vector3f& v) {
  return v.allFinite();
}

std::uint8_t unit_to_u8(double v) {
  return std::uint8_t(std::lround(std::clamp(v, 0.0, 1.0) * 255.0));
}

// Smallest three: the largest-magnitude component is dropped (made positive, so it is
// recovered as the positive root); the others lie in [-1/√2, 1/√2].
std::uint32_t pack_rotation(const Eigen::Vector4f& wxyz, std::size_t i) {
  Eigen::Vector4d q = wxyz.cast<double>();
  const double n = q.norm();
  if (!(n > 1e-12)) throw std::invalid_argument(gaussian_name(i) + ": zero-norm quaternion");
  q /= n;
  int largest = 0;
  for (int c = 1; c < 4; ++c)
    if (std::abs(q[c]) > std::abs(q[largest])) largest = c;
  if (q[largest] < 0) q = -q;
  std::uint32_t packed = std::uint32_t(largest) << 30;
  int shift = 20;
  for (int c = 0; c < 4; ++c) {
    if (c == largest) continue;
    const double u = (q[c] * kSqrt2 + 1.0) * 0.5;
    const auto bits = std::uint32_t(std::clamp<long>(std::lround(u * 1023.0), 0, 1023));
    packed |= bits << shift;
    shift -= 10;
  }
  return packed;
}

Eigen::Vector4f unpack_rotation(std::uint32_t packed) {
  const int largest = int(packed >> 30);
  double q[4];
  double sum = 0;
  int shift = 20;
  for (int c = 0; c < 4; ++c) {
    if (c == largest) continue;
    const double v = (double((packed >> shift) & 1023u) / 1023.0 * 2.0 - 1.0) / kSqrt2;
    q[c] = v;
    sum += v * v;
    shift -= 10;
  }
  q[largest] = std::sqrt(std::max(0.0, 1.0 - sum));
  return Eigen::Vector4d(q[0], q[1], q[2], q[3]).cast<float>();
}

void check_gaussian(const map::Gaussians& g, std::size_t i) {
  if (!finite3(g.means[i])) throw std::invalid_argument(gaussian_name(i) + ": non-finite mean");
  if (!finite3(g.log_scales[i]))
    throw std::invalid_argument(gaussian_name(i) + ": non-finite log-scale");
  if (!g.rotations[i].allFinite())
    throw std::invalid_argument(gaussian_name(i) + ": non-finite rotation");
  if (!std::isfinite(g.opacity_logits[i]))
    throw std::invalid_argument(gaussian_name(i) + ": non-finite opacity logit");
  const float* sh = g.sh_of(i);
  for (int k = 0; k < g.sh_coeffs() * 3; ++k)
    if (!std::isfinite(sh[k]))
      throw std::invalid_argument(gaussian_name(i) + ": non-finite SH coefficient " +
                                  std::to_string(k));
}

// Bits of x, y, z interleaved (z order), 16 bits each: neighbours in space become
// neighbours in the arrays, which zstd then finds alike.
std::uint64_t spread16(std::uint64_t v) {  // the usual 21-bit spread, fed 16 bits
  v &= 0xFFFF;
  v = (v | (v << 32)) & 0x1F00000000FFFFull;
  v = (v | (v << 16)) & 0x1F0000FF0000FFull;
  v = (v | (v << 8)) & 0x100F00F00F00F00Full;
  v = (v | (v << 4)) & 0x10C30C30C30C30C3ull;
  v = (v | (v << 2)) & 0x1249249249249249ull;
  return v;
}
std::uint64_t morton3(std::uint16_t x, std::uint16_t y, std::uint16_t z) {
  return spread16(x) | (spread16(y) << 1) | (spread16(z) << 2);
}

std::uint16_t quantize_position(double local, std::size_t i, int axis) {
  // 1e-4 of a tile: float rounding of k·s near the faces, never a wrong tile.
  if (!(local >= -1e-4 && local <= 1.0 + 1e-4))
    throw std::invalid_argument(gaussian_name(i) + ": mean axis " + std::to_string(axis) +
                                " lies outside the tile (at " + std::to_string(local) +
                                " tile sizes from its corner)");
  return std::uint16_t(std::clamp<long>(std::lround(local * 65535.0), 0, 65535));
}

}  // namespace

TileKey tile_key_of(const Eigen::Vector3f& mean, float tile_size_m) {
  if (!(std::isfinite(tile_size_m) && tile_size_m > 0))
    throw std::invalid_argument("tile size " + std::to_string(tile_size_m) +
                                " m: must be positive and finite");
  if (!mean.allFinite()) throw std::invalid_argument("tile_key_of: non-finite mean");
  std::int32_t k[3];
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor(double(mean[a]) / double(tile_size_m));
    if (f < double(std::numeric_limits<std::int32_t>::min()) ||
        f > double(std::numeric_limits<std::int32_t>::max()))
      throw std::invalid_argument("tile_key_of: mean axis " + std::to_string(a) + " (" +
                                  std::to_string(mean[a]) + " m) is outside the int32 tile range");
    k[a] = std::int32_t(f);
  }
  return {k[0], k[1], k[2]};
}

QuantizedTile quantize_tile(const TileKey& key, float tile_size_m, const map::Gaussians& g,
                            const std::vector<std::uint32_t>* indices,
                            const TileEncodeOptions& options) {
  if (!(std::isfinite(tile_size_m) && tile_size_m > 0))
    throw std::invalid_argument("tile size " + std::to_string(tile_size_m) +
                                " m: must be positive and finite");
  g.check_consistent();
  const std::size_t n = indices ? indices->size() : g.size();
  if (n > kTileMaxCount)
    throw std::invalid_argument("tile of " + std::to_string(n) + " Gaussians: more than " +
                                std::to_string(kTileMaxCount));
  auto index = [&](std::size_t j) -> std::size_t {
    const std::size_t i = indices ? (*indices)[j] : j;
    if (i >= g.size())
      throw std::invalid_argument("tile index " + std::to_string(i) + " outside " +
                                  std::to_string(g.size()) + " Gaussians");
    return i;
  };

  QuantizedTile t;
  TileHeader& h = t.header;
  h.key = key;
  h.count = std::uint32_t(n);
  h.tile_size_m = tile_size_m;
  h.has_sh1 = options.sh1 && g.sh_degree >= 1 && n > 0;

  // Tile-wide ranges: log scale [lmin, lmax] and the SH-1 scale c1.
  float lmin = std::numeric_limits<float>::infinity(), lmax = -lmin, c1 = 0;
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = index(j);
    check_gaussian(g, i);
    lmin = std::min(lmin, g.log_scales[i].minCoeff());
    lmax = std::max(lmax, g.log_scales[i].maxCoeff());
    if (h.has_sh1) {
      const float* sh = g.sh_of(i);
      for (int c = 3; c < 12; ++c)
        c1 = std::max(c1, std::abs(sh[c]));
    }
  }
  if (n == 0) lmin = lmax = 0;
  h.log_scale_min = lmin;
  h.log_scale_max = lmax;
  h.sh1_scale = c1;

  const std::size_t per = kTileBytesPerGaussian + (h.has_sh1 ? kTileSh1BytesPerGaussian : 0);
  t.payload.assign(n * per, 0);
  std::uint8_t* pos = t.payload.data();
  std::uint8_t* scl = pos + n * 6;
  std::uint8_t* rot = scl + n * 3;
  std::uint8_t* col = rot + n * 4;
  std::uint8_t* sh1 = col + n * 4;
  const double s = tile_size_m;
  const double range = double(lmax) - double(lmin);
  const std::int32_t k[3] = {key.x, key.y, key.z};
  std::vector<std::uint16_t> qpos(n * 3);
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t i = index(j);
    for (int a = 0; a < 3; ++a)
      qpos[j * 3 + a] = quantize_position(double(g.means[i][a]) / s - double(k[a]), i, a);
  }
  t.order.resize(n);
  for (std::size_t j = 0; j < n; ++j)
    t.order[j] = std::uint32_t(j);
  if (options.spatial_order) {
    std::vector<std::uint64_t> code(n);
    for (std::size_t j = 0; j < n; ++j)
      code[j] = morton3(qpos[j * 3], qpos[j * 3 + 1], qpos[j * 3 + 2]);
    std::stable_sort(t.order.begin(), t.order.end(),
                     [&](std::uint32_t a, std::uint32_t b) { return code[a] < code[b]; });
  }
  for (std::size_t o = 0; o < n; ++o) {
    const std::size_t src = t.order[o];
    const std::size_t i = index(src);
    const std::size_t j = o;  // output slot
    for (int a = 0; a < 3; ++a) {
      put_bytes<std::uint16_t>(pos + (j * 3 + a) * 2, qpos[src * 3 + a]);
      const double u = range > 0 ? (double(g.log_scales[i][a]) - lmin) / range : 0.0;
      scl[j * 3 + a] = unit_to_u8(u);
    }
    put_bytes<std::uint32_t>(rot + j * 4, pack_rotation(g.rotations[i], i));
    const float* sh = g.sh_of(i);
    for (int c = 0; c < 3; ++c)
      col[j * 4 + c] = unit_to_u8(map::kShC0 * sh[c] + 0.5);
    col[j * 4 + 3] = unit_to_u8(1.0 / (1.0 + std::exp(-double(g.opacity_logits[i]))));
    if (h.has_sh1)
      for (int c = 0; c < 9; ++c) {
        const double v = c1 > 0 ? double(sh[3 + c]) / c1 * 127.0 : 0.0;
        sh1[j * 9 + c] = std::uint8_t(std::int8_t(std::clamp<long>(std::lround(v), -127, 127)));
      }
  }
  return t;
}

std::vector<std::uint8_t> tile_frame(const QuantizedTile& tile, std::uint32_t version,
                                     int zstd_level) {
  const TileHeader& h = tile.header;
  const std::vector<std::uint8_t> z =
      zstd_compress(tile.payload.data(), tile.payload.size(), zstd_level);
  std::vector<std::uint8_t> out(kTileHeaderBytes + z.size());
  std::uint8_t* p = out.data();
  p[0] = kTileOpcode;
  p[1] = h.has_sh1 ? kTileFlagSh1 : 0;
  put_bytes<std::uint16_t>(p + 2, 0);
  put_bytes<std::int32_t>(p + 4, h.key.x);
  put_bytes<std::int32_t>(p + 8, h.key.y);
  put_bytes<std::int32_t>(p + 12, h.key.z);
  put_bytes<std::uint32_t>(p + 16, version);
  put_bytes<std::uint32_t>(p + 20, h.count);
  put_bytes<float>(p + 24, h.tile_size_m);
  put_bytes<float>(p + 28, h.log_scale_min);
  put_bytes<float>(p + 32, h.log_scale_max);
  put_bytes<float>(p + 36, h.sh1_scale);
  std::memcpy(p + kTileHeaderBytes, z.data(), z.size());
  return out;
}

std::vector<std::uint8_t> encode_tile(const TileKey& key, std::uint32_t version, float tile_size_m,
                                      const map::Gaussians& g, const TileEncodeOptions& options) {
  return tile_frame(quantize_tile(key, tile_size_m, g, nullptr, options), version,
                    options.zstd_level);
}

std::vector<std::uint8_t> empty_tile_frame(const TileKey& key, std::uint32_t version,
                                           float tile_size_m) {
  return encode_tile(key, version, tile_size_m, map::Gaussians(0));
}

TileHeader parse_tile_header(const std::uint8_t* data, std::size_t bytes) {
  if (bytes < kTileHeaderBytes)
    throw core::InputError("tile frame of " + std::to_string(bytes) +
                           " bytes is shorter than its 40-byte header");
  if (data[0] != kTileOpcode)
    throw core::InputError("tile frame: opcode " + std::to_string(data[0]) + ", expected 1");
  if (data[1] & ~kTileFlagSh1)
    throw core::InputError("tile frame: unknown flag bits " + std::to_string(data[1]));
  if (get_bytes<std::uint16_t>(data + 2) != 0)
    throw core::InputError("tile frame: reserved bytes 2-3 are not zero");
  TileHeader h;
  h.has_sh1 = data[1] & kTileFlagSh1;
  h.key = {get_bytes<std::int32_t>(data + 4), get_bytes<std::int32_t>(data + 8),
           get_bytes<std::int32_t>(data + 12)};
  h.version = get_bytes<std::uint32_t>(data + 16);
  h.count = get_bytes<std::uint32_t>(data + 20);
  h.tile_size_m = get_bytes<float>(data + 24);
  h.log_scale_min = get_bytes<float>(data + 28);
  h.log_scale_max = get_bytes<float>(data + 32);
  h.sh1_scale = get_bytes<float>(data + 36);
  if (!(std::isfinite(h.tile_size_m) && h.tile_size_m > 0))
    throw core::InputError("tile frame: tile size " + std::to_string(h.tile_size_m) +
                           " is not positive and finite");
  if (!std::isfinite(h.log_scale_min) || !std::isfinite(h.log_scale_max))
    throw core::InputError("tile frame: non-finite log-scale range");
  if (h.log_scale_max < h.log_scale_min)
    throw core::InputError("tile frame: lmax " + std::to_string(h.log_scale_max) + " < lmin " +
                           std::to_string(h.log_scale_min));
  if (!std::isfinite(h.sh1_scale) || h.sh1_scale < 0)
    throw core::InputError("tile frame: SH-1 scale c1 " + std::to_string(h.sh1_scale) +
                           " is not a finite value >= 0");
  if (h.count > kTileMaxCount)
    throw core::InputError("tile frame: count " + std::to_string(h.count) + " above the limit " +
                           std::to_string(kTileMaxCount));
  return h;
}

DecodedTile decode_tile(const std::uint8_t* data, std::size_t bytes) {
  DecodedTile t;
  t.header = parse_tile_header(data, bytes);
  const TileHeader& h = t.header;
  const std::size_t n = h.count;
  const std::size_t per = kTileBytesPerGaussian + (h.has_sh1 ? kTileSh1BytesPerGaussian : 0);
  std::vector<std::uint8_t> payload;
  try {
    payload = zstd_decompress(data + kTileHeaderBytes, bytes - kTileHeaderBytes, n * per);
  } catch (const core::InputError& e) {
    throw core::InputError("tile frame (" + std::to_string(n) + " Gaussians" +
                           (h.has_sh1 ? ", SH 1" : "") + "): payload: " + e.what());
  }
  const std::uint8_t* pos = payload.data();
  const std::uint8_t* scl = pos + n * 6;
  const std::uint8_t* rot = scl + n * 3;
  const std::uint8_t* col = rot + n * 4;
  const std::uint8_t* sh1 = col + n * 4;
  const double s = h.tile_size_m;
  const double range = double(h.log_scale_max) - double(h.log_scale_min);
  const std::int32_t k[3] = {h.key.x, h.key.y, h.key.z};
  t.means.resize(n);
  t.log_scales.resize(n);
  t.rotations.resize(n);
  t.rgba.resize(n);
  if (h.has_sh1) t.sh1.resize(n * 9);
  for (std::size_t j = 0; j < n; ++j) {
    for (int a = 0; a < 3; ++a) {
      const double q = get_bytes<std::uint16_t>(pos + (j * 3 + a) * 2);
      t.means[j][a] = float((double(k[a]) + q / 65535.0) * s);
      t.log_scales[j][a] = float(h.log_scale_min + double(scl[j * 3 + a]) / 255.0 * range);
    }
    t.rotations[j] = unpack_rotation(get_bytes<std::uint32_t>(rot + j * 4));
    for (int c = 0; c < 4; ++c)
      t.rgba[j][c] = col[j * 4 + c];
    if (h.has_sh1)
      for (int c = 0; c < 9; ++c)
        t.sh1[j * 9 + c] = float(double(std::int8_t(sh1[j * 9 + c])) / 127.0 * h.sh1_scale);
  }
  return t;
}

map::Gaussians to_gaussians(const DecodedTile& t) {
  map::Gaussians g(t.header.has_sh1 ? 1 : 0);
  g.resize(t.means.size());
  for (std::size_t j = 0; j < t.means.size(); ++j) {
    g.means[j] = t.means[j];
    g.log_scales[j] = t.log_scales[j];
    g.rotations[j] = t.rotations[j];
    const double a = std::clamp(t.rgba[j][3] / 255.0, 1e-6, 1.0 - 1e-6);
    g.opacity_logits[j] = float(std::log(a / (1.0 - a)));
    float* sh = g.sh_of(j);
    for (int c = 0; c < 3; ++c)
      sh[c] = float((t.rgba[j][c] / 255.0 - 0.5) / map::kShC0);
    if (t.header.has_sh1)
      for (int c = 0; c < 9; ++c)
        sh[3 + c] = t.sh1[j * 9 + c];
  }
  return g;
}

}  // namespace rmgs::storage
