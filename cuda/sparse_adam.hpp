// Sparse Adam on device memory, with the semantics of render/sparse_adam.hpp (the CPU
// reference): only Gaussians with update[i] != 0 step; everything of the others is left
// untouched ("lazy" Adam); bias correction by the PER-GAUSSIAN step counter t_i (see that
// header for why); a Gaussian whose gradient holds a NaN or infinity is skipped and
// counted; powers β^t in double.
#pragma once

#include <cstddef>
#include <cstdint>

#include "cuda/device_buffer.hpp"
#include "cuda/rasterizer.hpp"

namespace rmgs::cuda {

// render::AdamConfig's values (that header pulls Eigen, which stays out of nvcc's way).
struct AdamHyper {
  float lr_means, lr_log_scales, lr_rotations, lr_opacity, lr_sh_dc, lr_sh_rest;
  float beta1, beta2, eps;
};

struct AdamCounts {
  std::size_t updated = 0;            // Gaussians stepped
  std::size_t skipped_nonfinite = 0;  // update[i] set but a gradient was NaN / infinite
};

struct AdamDeviceState {
  DeviceGaussians m, v;                       // moments, the parameters' layout
  DeviceBuffer<std::uint32_t> steps;          // t_i
  DeviceBuffer<unsigned long long> counters;  // scratch: updated, skipped
};

// One step over params.n Gaussians; `update` is a device array of n bytes.
AdamCounts sparse_adam_step(DeviceGaussians& params, const DeviceGaussians& grads,
                            const std::uint8_t* update, AdamDeviceState& state,
                            const AdamHyper& config);

}  // namespace rmgs::cuda
