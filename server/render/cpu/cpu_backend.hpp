// The CPU reference Backend: parameters, Adam state and segment tags in host memory, the
// tile rasterizer of render/cpu/rasterizer.hpp, the masked losses and sparse Adam.
#pragma once

#include <set>

#include "render/backend.hpp"
#include "render/cpu/rasterizer.hpp"

namespace rmgs::render::cpu {

class CpuBackend final : public Backend {
 public:
  explicit CpuBackend(const BackendConfig& config);

  std::string name() const override { return "cpu"; }
  std::size_t size() const override { return params_.size(); }
  void add(const map::Gaussians& g, std::uint32_t segment) override;
  void remove(const std::vector<std::uint8_t>& remove) override;
  void transform_segment(std::uint32_t segment, const core::SE3& T) override;
  void set_segment_frozen(std::uint32_t segment, bool frozen) override;
  RenderImages render(const Camera& camera) override;
  void render_gradients(const Camera& camera, const ImageGrads& dL_dimages, GaussianGrads& out,
                        RenderImages* images) override;
  TrainStepStats train_step(const std::vector<const TrainingView*>& views) override;
  map::Gaussians snapshot() const override { return params_; }
  std::vector<std::uint32_t> segment_ids() const override { return segment_; }

 private:
  BackendConfig config_;
  RasterOptions raster_;
  map::Gaussians params_;
  bool degree_fixed_ = false;
  SparseAdam adam_;
  std::vector<std::uint32_t> segment_;  // per Gaussian
  std::vector<std::uint8_t> frozen_;    // per Gaussian, from frozen_segments_
  std::set<std::uint32_t> frozen_segments_;
  // Per-render buffers kept between calls: their memory is recycled instead of faulted in.
  ForwardState<float> state_;
  BackwardScratch<float> backward_scratch_;
  GaussianGrads view_grads_;  // train_step: one view's gradients
  RenderImages images_;       // train_step, and render_gradients without `images`
};

}  // namespace rmgs::render::cpu
