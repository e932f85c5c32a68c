// A map cut into versioned tiles (web/PROTOCOL.md "0x01 tile"): each update re-tiles a
// snapshot of the Gaussians and gives a tile a new version exactly when its quantized
// content changed. Comparing the quantized content (not what happened to the map) covers
// insertion, optimization, pruning and loop correction alike, and ignores changes below
// the wire's resolution. A tile that loses all its Gaussians becomes a tombstone: a new
// version with count 0, which removes it from the clients.
//
// Not thread-safe: the publisher's thread owns it; readers get copies of tiles().
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <vector>

#include "map/gaussians.hpp"
#include "storage/tile_codec.hpp"

namespace rmgs::viewer {

using Clock = std::chrono::steady_clock;
using TileFrame = std::shared_ptr<const std::vector<std::uint8_t>>;

struct TileEntry {
  std::uint32_t version = 0;     // 1 for a tile's first content, +1 on every change
  std::uint32_t count = 0;       // 0: a tombstone (removed tile)
  TileFrame frame;               // this version's wire frame (shared by every client)
  Clock::time_point changed_at;  // the update that gave this version (latency figure)
  Eigen::Vector3f centre;        // of the cube, metres: nearest-first sending
  std::uint64_t content_hash = 0;
};

using TileTable = std::map<storage::TileKey, TileEntry>;

struct TileUpdateStats {
  std::size_t changed = 0;    // new or new version
  std::size_t removed = 0;    // became tombstones
  std::size_t unchanged = 0;  // kept their version
  std::size_t skipped = 0;    // Gaussians left out: non-finite or a zero-norm rotation
};

class TiledMap {
 public:
  // Throws std::invalid_argument for a tile size that is not positive and finite or a
  // zstd level outside zstd's range.
  TiledMap(double tile_size_m, bool sh1, int zstd_level = storage::kDefaultZstdLevel);

  // Re-tiles `g` (world frame); tiles whose quantized content differs from the last update
  // get version + 1, an encoded frame and changed_at = `now`. Gaussians that cannot be
  // encoded (non-finite values, zero-norm rotations) are skipped and counted, so one bad
  // value from the optimizer does not stop the viewer.
  TileUpdateStats update(const map::Gaussians& g, Clock::time_point now);

  // Every tile ever seen, tombstones included.
  const TileTable& tiles() const { return tiles_; }
  std::size_t live_tiles() const;  // tiles with count > 0
  bool sh1() const { return sh1_; }
  float tile_size_m() const { return tile_size_; }

 private:
  float tile_size_;
  bool sh1_;
  int zstd_level_;
  TileTable tiles_;
};

}  // namespace rmgs::viewer
