// The CUDA render::Backend (DESIGN.md §5): parameters, Adam moments, segment tags and
// frozen flags in device memory; the GPU rasterizer of cuda/rasterizer.hpp, the GPU losses
// and sparse Adam, with the CPU reference backend's semantics operation by operation.
// Host memory is touched only at the interface (add uploads, render / snapshot download).
//
// BackendConfig::deterministic selects the backward pass's fixed-order reduction
// (bit-identical gradients from run to run; slower, more scratch memory). Without it the
// backward accumulates with float atomics, whose order varies at float rounding level.
// (The loss values are sums of double atomics in either mode: reproducible to far below
// float precision, not bit for bit.)
#pragma once

#include <set>

#include "cuda/losses.hpp"
#include "cuda/rasterizer.hpp"
#include "cuda/sparse_adam.hpp"
#include "render/backend.hpp"

namespace rmgs::cuda {

class CudaBackend final : public render::Backend {
 public:
  // Uses CUDA device 0; throws std::runtime_error when it cannot be initialized.
  explicit CudaBackend(const render::BackendConfig& config);

  std::string name() const override { return "cuda"; }
  std::size_t size() const override { return params_.n; }
  void add(const map::Gaussians& g, std::uint32_t segment) override;
  void remove(const std::vector<std::uint8_t>& remove) override;
  void transform_segment(std::uint32_t segment, const core::SE3& T) override;
  void set_segment_frozen(std::uint32_t segment, bool frozen) override;
  render::RenderImages render(const render::Camera& camera) override;
  void render_gradients(const render::Camera& camera, const render::ImageGrads& dL_dimages,
                        render::GaussianGrads& out, render::RenderImages* images) override;
  render::TrainStepStats train_step(const std::vector<const render::TrainingView*>& views) override;
  map::Gaussians snapshot() const override;
  std::vector<std::uint32_t> segment_ids() const override;

 private:
  // Projection, binning and compositing of the current map into frame_.
  void forward(const ViewParams& view);
  render::RenderImages download_images() const;
  // Backward of frame_ (the last forward) into grads_ (+=) and, when given, means2d (+=).
  void backward(const ViewParams& view, const float* dl_rgb, const float* dl_depth,
                const float* dl_alpha, float* means2d);

  render::BackendConfig config_;
  float background_[3];
  DeviceGaussians params_;
  bool degree_fixed_ = false;
  AdamDeviceState adam_;
  DeviceBuffer<std::uint32_t> segment_;  // per Gaussian
  DeviceBuffer<std::uint8_t> frozen_;    // per Gaussian, from frozen_segments_
  std::set<std::uint32_t> frozen_segments_;

  // Scratch reused between calls.
  ProjectedDevice proj_;
  TileBinsDevice bins_;
  FrameDevice frame_;
  DeviceBuffer<float> screen_grads_;
  DeviceGaussians grads_;
  DeviceBuffer<float> means2d_grads_;
  DeviceBuffer<float> dl_rgb_, dl_depth_, dl_alpha_, target_rgb_, target_depth_;
  DeviceBuffer<std::uint8_t> view_mask_, support_, mask_, visible_any_, update_;
  DeviceBuffer<unsigned long long> counter_;
  DeviceBuffer<std::uint32_t> index_;
  DeviceBuffer<unsigned char> temp_;
  LossScratch loss_;
  FixedOrderScratch fixed_order_;
};

}  // namespace rmgs::cuda
