// Internal to the CPU rasterizer: the per-Gaussian record of the compositing loops, packed
// once per render so each tile-list entry reads one cache line instead of six arrays.
#pragma once

#include <vector>

#include "render/cpu/projection.hpp"

namespace rmgs::render::cpu::detail {

template <class T>
struct Splat {
  T mx, my;      // screen mean, pixels
  T ca, cb, cc;  // conic
  T opacity;
  T r, g, b;
  T z;
  T ex, ey;     // half extents (pixels) of the region where alpha >= 1/255; < 0: nowhere
  T min_power;  // below it alpha < 1/255 for sure: skips exp() (conservative bound)
  T pad_[3];    // 16 values: a float record is one 64-byte cache line
};

// out[i] = the record of Gaussian i (culled ones are never read).
template <class T>
void pack_splats(const ProjectedT<T>& proj, std::vector<Splat<T>>& out);

}  // namespace rmgs::render::cpu::detail
