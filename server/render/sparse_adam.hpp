// Sparse Adam over a Gaussian map (PAPER.md "Optimization": a sparse gradient-based
// optimizer on visible, unfrozen Gaussians). The CPU backend's optimizer state.
//
// State: first and second moments m, v in the same layout as the parameters (two
// GaussiansT<float>, zero-initialized, the rotation moments included) and one step counter
// per Gaussian. A step updates ONLY the Gaussians with update[i] != 0; everything of the
// others (parameters, m, v, counter) is left untouched ("lazy" Adam: no moment decay while
// not visible, so no drift by stale momentum).
//
// Bias correction uses the PER-GAUSSIAN counter t_i (number of updates that Gaussian has
// received), not the global iteration. Why: the sparse Adam of 3DGS / gsplat corrects with
// the global step t, so a Gaussian first updated at t = 1000 gets m = 0.1 g,
// v = 0.001 g², corrections ≈ 1, and a first step of 0.1/√0.001 ≈ 3.2 lr instead of
// Adam's lr. In SLAM Gaussians are inserted all the time, so every new Gaussian would start
// with such oversized steps. With t_i each Gaussian follows textbook Adam over the
// iterations in which it was updated, whenever it was born; the cost is 4 bytes per
// Gaussian.
//
// Update per parameter p with gradient g (t = t_i after incrementing):
//   m = β1 m + (1 − β1) g;  v = β2 v + (1 − β2) g²
//   p -= lr · (m / (1 − β1^t)) / (√(v / (1 − β2^t)) + ε)
// A Gaussian whose gradient holds a NaN or infinity is skipped (nothing changes) and
// counted. Multi-threaded over Gaussians (TBB).
#pragma once

#include <cstdint>
#include <vector>

#include "map/gaussians.hpp"

namespace rmgs::render {

struct AdamConfig {
  // 3DGS position_lr_init; 3DGS multiplies it by the scene extent (and decays it): here it
  // is the absolute rate in metres-ish units, set by the caller.
  float lr_means = 1.6e-4f;
  float lr_log_scales = 5e-3f;  // 3DGS scaling_lr
  float lr_rotations = 1e-3f;   // 3DGS rotation_lr
  // 3DGS opacity_lr: 0.05 in the original release, 0.025 in the 2024 revision; we keep 0.05.
  float lr_opacity = 5e-2f;
  float lr_sh_dc = 2.5e-3f;           // 3DGS feature_lr
  float lr_sh_rest = 2.5e-3f / 20.f;  // 3DGS: feature_lr / 20 for the higher SH bands
  float beta1 = 0.9f;                 // 3DGS / torch defaults
  float beta2 = 0.999f;
  float eps = 1e-15f;  // 3DGS (torch's default is 1e-8)
};

struct AdamStepStats {
  std::size_t updated = 0;            // Gaussians stepped
  std::size_t skipped_nonfinite = 0;  // update[i] set but a gradient was NaN / infinite
};

class SparseAdam {
 public:
  // State for `n` Gaussians of SH degree `sh_degree`, all moments and counters zero.
  explicit SparseAdam(const AdamConfig& config = {}, int sh_degree = 0, std::size_t n = 0);

  // One step. params, grads and update must all have size() Gaussians and params, grads
  // this SH degree; otherwise std::invalid_argument (nothing changed).
  AdamStepStats step(map::GaussiansT<float>& params, const map::GaussiansT<float>& grads,
                     const std::vector<std::uint8_t>& update);

  // The state follows the map: append n fresh Gaussians (zero state) at the end; keep the
  // Gaussians with keep[i] != 0 in order (keep.size() == size(), else invalid_argument).
  void append(std::size_t n);
  void keep_if(const std::vector<std::uint8_t>& keep);
  // Zeroes m, v and the counter of the Gaussians with which[i] != 0 (e.g. after an
  // opacity reset or a re-initialization), so their next step is a first step again.
  void reset(const std::vector<std::uint8_t>& which);
  std::size_t size() const { return steps_.size(); }
  int sh_degree() const { return m_.sh_degree; }

  AdamConfig& config() { return config_; }  // e.g. to schedule lr_means
  const AdamConfig& config() const { return config_; }
  const map::GaussiansT<float>& first_moments() const { return m_; }
  const map::GaussiansT<float>& second_moments() const { return v_; }
  const std::vector<std::uint32_t>& steps() const { return steps_; }  // t_i per Gaussian
  std::uint64_t total_steps() const { return total_steps_; }          // step() calls

 private:
  AdamConfig config_;
  map::GaussiansT<float> m_, v_;
  std::vector<std::uint32_t> steps_;
  std::uint64_t total_steps_ = 0;
};

}  // namespace rmgs::render
