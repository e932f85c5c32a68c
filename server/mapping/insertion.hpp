// Insertion with spatial-proximity de-duplication (PAPER.md "Optimization (Sec. III-C)",
// first bullet: before insertion, drop new Gaussians too close to existing ones), so a
// revisit of an already mapped surface does not duplicate it.
//
// The rule: a candidate Gaussian is NOVEL iff no Gaussian already in the index has its mean
// at a Euclidean distance STRICTLY below the radius (an exact duplicate is always rejected,
// one at exactly the radius is kept). Candidates are taken in order and every accepted one
// joins the index at once, so candidates are de-duplicated among themselves too: of two
// candidates closer than the radius the first one wins. Only means are compared; scale,
// opacity and colour play no part.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/config_node.hpp"
#include "map/gaussians.hpp"

namespace rmgs::mapping {

struct InsertionConfig {
  // Chosen (the paper gives no value): the 0.1 m scan downsample of FAST-LIVO2's Avia
  // configuration (PAPER.md), the spacing of the segment points that become Gaussians, so
  // the map keeps about one Gaussian per downsampled point and a revisit adds none. Half
  // of it (0.05 m) triples the map on small_loop (444k against 149k Gaussians) and, at the
  // same CPU time, trains to a lower held-out PSNR (fewer iterations per Gaussian).
  double radius_m = 0.1;
  // Beyond far_distance_m from the camera that saw them, candidates are compared with
  // far_radius_m instead: far surfaces are sampled sparsely by the LiDAR (each pass at other
  // places) and rendered at several metres per pixel, so a revisit would otherwise add a
  // second sparse layer of sub-pixel neighbours. Chosen: 30 m, where 0.1 m is about one
  // pixel of a 320-wide training image (f ≈ 323), and twice the near radius.
  double far_distance_m = 30.0;
  double far_radius_m = 0.2;

  // Throws std::invalid_argument unless radius_m is in the range parse accepts.
  void check() const;
};

// Reads keys radius_m [0.001, 10], far_distance_m [0.1, 1e5] and far_radius_m [radius_m, 10]
// from `section`; absent keys keep the defaults. An unknown key or out-of-range value is a
// core::ConfigError naming it.
InsertionConfig parse_insertion_config(const core::ConfigNode& section);

// A spatial hash over 3-D points (Gaussian means) with cells of edge = radius, so every
// point closer than the radius to a query lies in the query's cell or one of its 26
// neighbours. Insertion and query are O(1) expected; memory is ~16 bytes per point plus the
// cell table. Coordinates may be negative and arbitrarily large (far-away cells may share a
// hash slot, which only costs time: distances are always checked exactly). Not thread-safe
// for concurrent insert; concurrent const queries are fine.
class ProximityIndex {
 public:
  // Throws std::invalid_argument unless radius_m is finite and > 0.
  explicit ProximityIndex(double radius_m);
  // An index over the means of `existing` (e.g. a map snapshot).
  ProximityIndex(double radius_m, const map::Gaussians& existing);

  double radius() const { return radius_; }
  std::size_t size() const { return points_.size(); }

  // Adds a point / every mean of `g` unconditionally. Throws std::invalid_argument on a
  // non-finite coordinate (a NaN mean has no place in the map).
  void insert(const Eigen::Vector3f& p);
  void insert(const map::Gaussians& g);

  // True iff some indexed point is strictly closer than the radius to p. Throws
  // std::invalid_argument on a non-finite coordinate.
  bool has_neighbor(const Eigen::Vector3f& p) const;

  // The keep mask (1 = novel) of `candidates`, in order, by the rule at the top of this
  // file; the accepted ones are inserted into the index, so the index then describes the
  // map after insertion. Throws std::invalid_argument on a non-finite candidate mean (the
  // index is then left with the candidates accepted before it).
  std::vector<std::uint8_t> filter(const std::vector<Eigen::Vector3f>& candidates);
  std::vector<std::uint8_t> filter(const map::Gaussians& candidates);

 private:
  struct Slot {
    std::uint64_t key = 0;
    std::int32_t head = -1;  // first point of the cell's list; -1 = empty slot
  };
  struct Cell {
    std::int64_t x, y, z;
  };
  Cell cell_of(const Eigen::Vector3f& p) const;
  static std::uint64_t cell_key(const Cell& c, int dx, int dy, int dz);
  std::size_t find_slot(std::uint64_t key) const;  // the key's slot or the empty one to use
  void reserve_cells(std::size_t cells);           // load <= 1/2 with that many cells
  void rehash(std::size_t n_slots);                // n_slots: a power of two

  double radius_;
  float radius_sq_;
  double inv_cell_;
  std::vector<Eigen::Vector3f> points_;
  std::vector<std::int32_t> next_;  // per point: the next point of its cell, -1 = end
  std::vector<Slot> slots_;         // open addressing, linear probing, power-of-two size
  std::size_t used_slots_ = 0;
};

// Convenience: the keep mask of `candidates` against the means of `existing` and among
// themselves (ProximityIndex(radius, existing).filter(candidates)). Apply it with
// candidates.keep_if(mask) before appending to the map.
std::vector<std::uint8_t> novel_mask(const map::Gaussians& existing,
                                     const map::Gaussians& candidates, double radius_m);

}  // namespace rmgs::mapping
