// Settings of one training step (PAPER.md "Optimization"): the loss weights, the
// geometric-support mask, and the optimizer.
#pragma once

#include <array>

#include "render/losses.hpp"
#include "render/sparse_adam.hpp"

namespace rmgs::render {

struct TrainingConfig {
  LossWeights weights;  // λrgb, λssim, λdepth
  AdamConfig adam;
  // M_geo: pixels whose rendered accumulated opacity exceeds this (ours; the paper gives
  // no value). M_int = Erode(M_geo, erode_radius_px) keeps losses off the map's borders.
  double support_alpha = 0.5;
  int erode_radius_px = 2;  // r_erode (ours), disk structuring element
  std::array<double, 3> background{0, 0, 0};
};

}  // namespace rmgs::render
