// Cascaded Gaussian initialization (PAPER.md Sec. III-B; DESIGN.md §4 parameterization):
// one Gaussian per aggregated segment point, mean = point, SH DC from the point colour, and
// the rest Θ(p) from the first branch that applies:
//   model      the feed-forward prediction of the closer valid loopframe view,
//   pca        the point's voxel-PCA prior when it is reliable (m = 1),
//   heuristic  identity rotation, isotropic log(d / f).
//
// Rules this implementation fixes where the paper leaves a choice:
// - A view is usable for a point when its camera z > near_m and the projection (u, v) lies in
//   [0, width - 1] x [0, height - 1] (pixel centres at integers, render/camera.hpp). Per view,
//   a z-buffer at pixel resolution (pixel = round(u), round(v)) keeps only the closest point
//   (ties: the lower index); a point that is not the closest at its pixel cannot take that
//   view's prediction. Among the views where the point is the closest and the prediction's
//   sample is valid, the one with the smaller depth wins.
// - Model scale: the predicted scale's axis ratios a are normalized to geometric mean 1
//   (a = r / cbrt(r0 r1 r2)), so the Gaussian's volume equals the heuristic's isotropic
//   (d / f)³ and only the shape comes from the model; s = log(d / f) + log(a), f = (fx+fy)/2.
// - β = clamp(ratio, beta_min, beta_max), ratio = (#points with m = 1 and no valid model
//   prediction) / (#all points), the paper's rule; one β per call (per segment).
// - SH DC: (c − 0.5) / C0 from the point colour c ∈ [0, 1] (so colour = C0·DC + 0.5 gives c
//   back). Uncoloured points: the model's DC in the model branch, else 0 (grey 0.5).
//   With model_sh_dc the model branch takes the model's DC for every point (an option: the
//   paper takes DC from the point colour).
// - Heuristic depth d: the depth in the closer usable view (z-buffer not applied: the rule is
//   about the model's per-pixel maps); for a point in no view, the distance to the nearer
//   camera centre, with that camera's focal length.
// - Every branch's per-axis scale is clamped to [min_scale_m, max_scale_m]. A non-finite point
//   gets the heuristic branch with min_scale_m (its mean stays non-finite: callers filter).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/config_node.hpp"
#include "map/gaussians.hpp"
#include "map/world_point.hpp"
#include "mapping/ffm/ffm_prediction.hpp"
#include "mapping/voxel_pca.hpp"
#include "render/camera.hpp"

namespace rmgs::mapping {

struct CascadedInitConfig {
  double initial_opacity = 0.5;  // chosen: paper says "constant"; 0.5 = logit 0, mid-range
  double beta_min = 0.5;         // chosen: paper says "bounded"; PCA extent at most halved
  double beta_max = 1.0;         // chosen: never stretch beyond the 1σ PCA extent (paper: avoid
                                 // over-stretched Gaussians)
  int sh_degree = 0;             // chosen: DC only unless the model predicts higher SH (0..3)
  double min_scale_m = 1e-3;     // chosen: 1 mm, below LiDAR noise; keeps log-scales finite
  double max_scale_m = 2.0;      // chosen: 4× the voxel-PCA root voxel (0.5 m); no huge splats
  bool model_sh_dc = false;      // paper: DC from the point colour even in the model branch
};

// Reads the keys above (all optional, range-checked; beta_min <= beta_max, min_scale_m <=
// max_scale_m) and rejects unknown keys. Throws core::ConfigError naming the key.
CascadedInitConfig parse_cascaded_init_config(const core::ConfigNode& node);

// The paper's ablation (Table III): which branches may run. The heuristic always may.
enum class InitVariant : std::uint8_t {
  kFull = 0,   // model, pca, heuristic
  kNoFfm = 1,  // pca, heuristic
  kNoPca = 2,  // model, heuristic
  kPoints = 3  // heuristic only
};
// "full", "no_ffm", "no_pca", "points" (the rmgs-map --init values); throws
// std::invalid_argument listing them for anything else.
InitVariant parse_init_variant(const std::string& name);
const char* to_string(InitVariant variant);

enum class InitSource : std::uint8_t { kModel = 0, kPca = 1, kHeuristic = 2 };

// One loopframe view: the camera (pose T_camera_world, pinhole) and, when a model is
// configured, its prediction (width/height must equal the camera's). Not owned.
struct InitView {
  render::Camera camera;
  const FfmPrediction* prediction = nullptr;  // null: no model for this view
};

struct CascadedInitResult {
  map::Gaussians gaussians;         // one per input point, input order, W frame
  std::vector<InitSource> sources;  // provenance per Gaussian
  std::size_t model_count = 0, pca_count = 0, heuristic_count = 0;  // sum = size()
  double beta = 1.0;  // the β the PCA branch used (clamped ratio)
};

// Initializes one Gaussian per point of `points` (W, m). `pca` must be compute_voxel_pca's
// result for the same points (pca.points.size() == points.size(), else
// std::invalid_argument). The cameras must pass Camera::check(); a prediction whose size
// differs from its camera's throws std::invalid_argument. Output SH degree =
// config.sh_degree; model higher SH fill the coefficients both degrees have, the rest are 0.
// Deterministic; single-threaded.
CascadedInitResult cascaded_init(const std::vector<map::WorldPoint>& points,
                                 const VoxelPcaResult& pca, const InitView& current,
                                 const InitView& previous, const CascadedInitConfig& config,
                                 InitVariant variant = InitVariant::kFull);

}  // namespace rmgs::mapping
