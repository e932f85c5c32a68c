// Sparse Adam kernel (cuda/sparse_adam.hpp): one thread per Gaussian, all of its
// parameters, so the finite check and the step counter are per Gaussian as on the CPU.
#include <cuda_runtime.h>

#include "cuda/device_math.cuh"
#include "cuda/sparse_adam.hpp"

namespace rmgs::cuda {
namespace {

using detail::blocks_for;
using detail::kThreads;

struct AdamArgs {
  std::size_t n;
  int K3;  // SH values per Gaussian
  float *p_means, *p_scales, *p_rot, *p_op, *p_sh;
  const float *g_means, *g_scales, *g_rot, *g_op, *g_sh;
  float *m_means, *m_scales, *m_rot, *m_op, *m_sh;
  float *v_means, *v_scales, *v_rot, *v_op, *v_sh;
  std::uint32_t* steps;
  const std::uint8_t* update;
  AdamHyper c;
  unsigned long long* counters;  // [0] updated, [1] skipped (non-finite)
};

__device__ bool finite_all(const float* g, int k) {
  for (int j = 0; j < k; ++j)
    if (!isfinite(g[j])) return false;
  return true;
}

__device__ inline void warp_count(bool b, unsigned long long* dst) {
  const unsigned votes = __ballot_sync(0xffffffffu, b);
  if ((threadIdx.x & 31u) == 0 && votes) atomicAdd(dst, (unsigned long long)__popc(votes));
}

__global__ void adam_kernel(const AdamArgs a) {
  const std::size_t i = std::size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  bool updated = false, skipped = false;
  if (i < a.n && a.update[i]) {
    const float* gsh = a.g_sh + i * a.K3;
    if (!finite_all(a.g_means + 3 * i, 3) || !finite_all(a.g_scales + 3 * i, 3) ||
        !finite_all(a.g_rot + 4 * i, 4) || !finite_all(a.g_op + i, 1) || !finite_all(gsh, a.K3)) {
      skipped = true;
    } else {
      const AdamHyper& c = a.c;
      const std::uint32_t t = ++a.steps[i];
      // Double for the powers: β2^t for small t is 1 − small, where float loses digits.
      const double bc1 = 1.0 - pow(double(c.beta1), double(t));
      const double bc2 = 1.0 - pow(double(c.beta2), double(t));
      const float step1 = float(1.0 / bc1), inv_sqrt_bc2 = float(1.0 / sqrt(bc2));
      const auto adam = [&](float& p, float& m, float& v, float g, float lr) {
        m = c.beta1 * m + (1.f - c.beta1) * g;
        v = c.beta2 * v + (1.f - c.beta2) * g * g;
        p -= lr * (m * step1) / (sqrtf(v) * inv_sqrt_bc2 + c.eps);
      };
      for (int d = 0; d < 3; ++d) {
        adam(a.p_means[3 * i + d], a.m_means[3 * i + d], a.v_means[3 * i + d], a.g_means[3 * i + d],
             c.lr_means);
        adam(a.p_scales[3 * i + d], a.m_scales[3 * i + d], a.v_scales[3 * i + d],
             a.g_scales[3 * i + d], c.lr_log_scales);
      }
      for (int d = 0; d < 4; ++d)
        adam(a.p_rot[4 * i + d], a.m_rot[4 * i + d], a.v_rot[4 * i + d], a.g_rot[4 * i + d],
             c.lr_rotations);
      adam(a.p_op[i], a.m_op[i], a.v_op[i], a.g_op[i], c.lr_opacity);
      float* p = a.p_sh + i * a.K3;
      float* m = a.m_sh + i * a.K3;
      float* v = a.v_sh + i * a.K3;
      for (int j = 0; j < a.K3; ++j)  // j < 3: the DC term, channels RGB
        adam(p[j], m[j], v[j], gsh[j], j < 3 ? c.lr_sh_dc : c.lr_sh_rest);
      updated = true;
    }
  }
  warp_count(updated, a.counters);
  warp_count(skipped, a.counters + 1);
}

}  // namespace

AdamCounts sparse_adam_step(DeviceGaussians& params, const DeviceGaussians& grads,
                            const std::uint8_t* update, AdamDeviceState& state,
                            const AdamHyper& config) {
  AdamCounts stats;
  const std::size_t n = params.n;
  if (n == 0) return stats;
  state.counters.resize(2);
  state.counters.zero();
  AdamArgs a{n,
             params.sh_coeffs() * 3,
             params.means.data(),
             params.log_scales.data(),
             params.rotations.data(),
             params.opacity.data(),
             params.sh.data(),
             grads.means.data(),
             grads.log_scales.data(),
             grads.rotations.data(),
             grads.opacity.data(),
             grads.sh.data(),
             state.m.means.data(),
             state.m.log_scales.data(),
             state.m.rotations.data(),
             state.m.opacity.data(),
             state.m.sh.data(),
             state.v.means.data(),
             state.v.log_scales.data(),
             state.v.rotations.data(),
             state.v.opacity.data(),
             state.v.sh.data(),
             state.steps.data(),
             update,
             config,
             state.counters.data()};
  RMGS_LAUNCH(adam_kernel, blocks_for(n), kThreads)(a);
  RMGS_CUDA_CHECK_LAUNCH();
  const auto c = state.counters.to_host();
  stats.updated = std::size_t(c[0]);
  stats.skipped_nonfinite = std::size_t(c[1]);
  return stats;
}

}  // namespace rmgs::cuda
