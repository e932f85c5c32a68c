#include "viewer/tiled_map.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>

namespace rmgs::viewer {
namespace {

bool encodable(const map::Gaussians& g, std::size_t i) {
  if (!g.means[i].allFinite() || !g.log_scales[i].allFinite() || !g.rotations[i].allFinite() ||
      !std::isfinite(g.opacity_logits[i]))
    return false;
  if (!(g.rotations[i].squaredNorm() > 1e-24f)) return false;
  const float* sh = g.sh_of(i);
  for (int k = 0; k < g.sh_coeffs() * 3; ++k)
    if (!std::isfinite(sh[k])) return false;
  return true;
}

// The quantized content: payload and the header fields that decode it (not the version).
std::uint64_t content_hash(const storage::QuantizedTile& q) {
  const storage::TileHeader& h = q.header;
  float fields[4] = {h.log_scale_min, h.log_scale_max, h.sh1_scale, float(h.has_sh1)};
  std::string_view head(reinterpret_cast<const char*>(fields), sizeof(fields));
  std::string_view body(reinterpret_cast<const char*>(q.payload.data()), q.payload.size());
  const std::uint64_t a = std::hash<std::string_view>()(head);
  const std::uint64_t b = std::hash<std::string_view>()(body);
  return a ^ (b + 0x9E3779B97F4A7C15ull + (a << 6) + (a >> 2)) ^ (std::uint64_t(h.count) << 40);
}

}  // namespace

TiledMap::TiledMap(double tile_size_m, bool sh1, int zstd_level)
    : tile_size_(float(tile_size_m)), sh1_(sh1), zstd_level_(zstd_level) {
  if (!(std::isfinite(tile_size_m) && tile_size_m > 0))
    throw std::invalid_argument("tile size " + std::to_string(tile_size_m) +
                                " m: must be positive and finite");
  storage::zstd_compress("", 0, zstd_level);  // checks the level now, not at the first tile
}

std::size_t TiledMap::live_tiles() const {
  std::size_t n = 0;
  for (const auto& [key, e] : tiles_)
    n += e.count > 0;
  return n;
}

TileUpdateStats TiledMap::update(const map::Gaussians& g, Clock::time_point now) {
  g.check_consistent();
  TileUpdateStats stats;
  std::map<storage::TileKey, std::vector<std::uint32_t>> buckets;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (!encodable(g, i)) {
      ++stats.skipped;
      continue;
    }
    try {
      buckets[storage::tile_key_of(g.means[i], tile_size_)].push_back(std::uint32_t(i));
    } catch (const std::invalid_argument&) {  // beyond the int32 tile range
      ++stats.skipped;
    }
  }
  const storage::TileEncodeOptions options{sh1_, zstd_level_, /*spatial_order=*/true};
  for (const auto& [key, idx] : buckets) {
    const storage::QuantizedTile q = storage::quantize_tile(key, tile_size_, g, &idx, options);
    const std::uint64_t hash = content_hash(q);
    auto it = tiles_.find(key);
    if (it != tiles_.end() && it->second.count > 0 && it->second.content_hash == hash) {
      ++stats.unchanged;
      continue;
    }
    TileEntry& e = tiles_[key];
    ++e.version;
    e.count = q.header.count;
    e.content_hash = hash;
    e.changed_at = now;
    e.centre = (Eigen::Vector3f(float(key.x), float(key.y), float(key.z)) +
                Eigen::Vector3f::Constant(0.5f)) *
               tile_size_;
    e.frame = std::make_shared<const std::vector<std::uint8_t>>(
        storage::tile_frame(q, e.version, zstd_level_));
    ++stats.changed;
  }
  for (auto& [key, e] : tiles_) {
    if (e.count == 0 || buckets.count(key)) continue;
    ++e.version;
    e.count = 0;
    e.content_hash = 0;
    e.changed_at = now;
    e.frame = std::make_shared<const std::vector<std::uint8_t>>(
        storage::empty_tile_frame(key, e.version, tile_size_));
    ++stats.removed;
  }
  return stats;
}

}  // namespace rmgs::viewer
