#include "mapping/insertion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace rmgs::mapping {

void InsertionConfig::check() const {
  if (!(radius_m >= 0.001 && radius_m <= 10.0))
    throw std::invalid_argument("insertion: radius_m = " + std::to_string(radius_m) +
                                " is outside [0.001, 10]");
  if (!(far_distance_m >= 0.1 && far_distance_m <= 1e5))
    throw std::invalid_argument("insertion: far_distance_m must be in [0.1, 1e5]");
  if (!(far_radius_m >= radius_m && far_radius_m <= 10.0))
    throw std::invalid_argument("insertion: far_radius_m must be in [radius_m, 10]");
}

InsertionConfig parse_insertion_config(const core::ConfigNode& section) {
  InsertionConfig c;
  c.radius_m = section.get_in_range<double>("radius_m", c.radius_m, 0.001, 10.0);
  c.far_distance_m = section.get_in_range<double>("far_distance_m", c.far_distance_m, 0.1, 1e5);
  c.far_radius_m = section.get_in_range<double>(
      "far_radius_m", std::max(c.far_radius_m, c.radius_m), c.radius_m, 10.0);
  section.check_no_unknown_keys();
  return c;
}

namespace {

// Cell coordinates are clamped here before the integer cast (a cast of an out-of-range
// double is undefined); points that far out only share cells, which costs time, not results.
constexpr double kMaxCell = 1e15;
constexpr std::uint64_t kAxisMask = (std::uint64_t(1) << 21) - 1;

std::int64_t axis_cell(float x, double inv_cell) {
  const double c = std::floor(double(x) * inv_cell);
  return static_cast<std::int64_t>(std::clamp(c, -kMaxCell, kMaxCell));
}

void check_finite(const Eigen::Vector3f& p, const char* what) {
  if (!p.allFinite())
    throw std::invalid_argument(std::string("ProximityIndex: ") + what +
                                " has a non-finite coordinate");
}

// The splitmix64 finalizer: every key bit reaches every slot bit (the packed key's low bits
// alone would hold only z, so cells along x and y would all collide).
std::size_t hash_slot(std::uint64_t key, std::size_t mask) {
  key = (key ^ (key >> 30)) * 0xBF58476D1CE4E5B9ull;
  key = (key ^ (key >> 27)) * 0x94D049BB133111EBull;
  return std::size_t(key ^ (key >> 31)) & mask;
}

}  // namespace

ProximityIndex::ProximityIndex(double radius_m) : radius_(radius_m) {
  if (!std::isfinite(radius_m) || radius_m <= 0)
    throw std::invalid_argument("ProximityIndex: radius must be finite and > 0, got " +
                                std::to_string(radius_m));
  radius_sq_ = float(radius_m * radius_m);
  inv_cell_ = 1.0 / radius_m;
  slots_.resize(1024);
}

ProximityIndex::ProximityIndex(double radius_m, const map::Gaussians& existing)
    : ProximityIndex(radius_m) {
  insert(existing);
}

// 21 bits per axis: cells wrap every 2^21 cells (about 100 km at 5 cm), so distinct far-away
// cells may share a key; has_neighbor() checks true distances, so that is harmless.
ProximityIndex::Cell ProximityIndex::cell_of(const Eigen::Vector3f& p) const {
  return {axis_cell(p.x(), inv_cell_), axis_cell(p.y(), inv_cell_), axis_cell(p.z(), inv_cell_)};
}

std::uint64_t ProximityIndex::cell_key(const Cell& c, int dx, int dy, int dz) {
  const auto ax = [](std::int64_t v, int d) { return std::uint64_t(v + d) & kAxisMask; };
  return (ax(c.x, dx) << 42) | (ax(c.y, dy) << 21) | ax(c.z, dz);
}

std::size_t ProximityIndex::find_slot(std::uint64_t key) const {
  const std::size_t mask = slots_.size() - 1;
  std::size_t s = hash_slot(key, mask);
  while (slots_[s].head >= 0 && slots_[s].key != key)
    s = (s + 1) & mask;
  return s;
}

void ProximityIndex::reserve_cells(std::size_t cells) {
  std::size_t n = slots_.size();
  while (n < 2 * cells)
    n *= 2;
  if (n != slots_.size()) rehash(n);
}

void ProximityIndex::rehash(std::size_t n_slots) {
  std::vector<Slot> old(n_slots);
  old.swap(slots_);
  for (const Slot& o : old)
    if (o.head >= 0) slots_[find_slot(o.key)] = o;
}

void ProximityIndex::insert(const Eigen::Vector3f& p) {
  check_finite(p, "an inserted point");
  if (points_.size() >= std::size_t(std::numeric_limits<std::int32_t>::max()))
    throw std::length_error("ProximityIndex: more than 2^31 - 1 points");
  // Load factor at most 0.7 keeps linear probing short (most queries probe empty cells,
  // about 6 slots on average at 0.7, usually in one cache line).
  if (10 * (used_slots_ + 1) > 7 * slots_.size()) rehash(2 * slots_.size());
  const std::uint64_t key = cell_key(cell_of(p), 0, 0, 0);
  Slot& s = slots_[find_slot(key)];
  const auto index = std::int32_t(points_.size());
  if (s.head < 0) {
    s.key = key;
    ++used_slots_;
  }
  points_.push_back(p);
  next_.push_back(s.head);
  s.head = index;
}

void ProximityIndex::insert(const map::Gaussians& g) {
  points_.reserve(points_.size() + g.size());
  next_.reserve(next_.size() + g.size());
  // At most one new cell per point; growing once up front avoids repeated rehashing.
  reserve_cells(used_slots_ + g.size());
  // No rehash can happen below (reserved), so the home slot of a point a few ahead can be
  // prefetched while this one is inserted.
  constexpr std::size_t kAhead = 8;
  const std::size_t mask = slots_.size() - 1;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (i + kAhead < g.size() && g.means[i + kAhead].allFinite())
      __builtin_prefetch(&slots_[hash_slot(cell_key(cell_of(g.means[i + kAhead]), 0, 0, 0), mask)]);
    insert(g.means[i]);
  }
}

bool ProximityIndex::has_neighbor(const Eigen::Vector3f& p) const {
  check_finite(p, "a query point");
  const Cell c = cell_of(p);
  // The 27 cells' home slots are fetched together first: for a map larger than the caches
  // each is a cache miss, and issued at once they overlap instead of queueing.
  const std::size_t mask = slots_.size() - 1;
  std::uint64_t keys[27];
  int k = 0;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz, ++k) {
        keys[k] = cell_key(c, dx, dy, dz);
        __builtin_prefetch(&slots_[hash_slot(keys[k], mask)]);
      }
  for (const std::uint64_t key : keys) {
    const Slot& s = slots_[find_slot(key)];
    for (std::int32_t i = s.head; i >= 0; i = next_[std::size_t(i)])
      if ((points_[std::size_t(i)] - p).squaredNorm() < radius_sq_) return true;
  }
  return false;
}

std::vector<std::uint8_t> ProximityIndex::filter(const std::vector<Eigen::Vector3f>& candidates) {
  std::vector<std::uint8_t> keep(candidates.size(), 0);
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (has_neighbor(candidates[i])) continue;
    keep[i] = 1;
    insert(candidates[i]);
  }
  return keep;
}

std::vector<std::uint8_t> ProximityIndex::filter(const map::Gaussians& candidates) {
  return filter(candidates.means);
}

std::vector<std::uint8_t> novel_mask(const map::Gaussians& existing,
                                     const map::Gaussians& candidates, double radius_m) {
  ProximityIndex index(radius_m, existing);
  return index.filter(candidates);
}

}  // namespace rmgs::mapping
