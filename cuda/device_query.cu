#include <cuda_runtime.h>

#include "device_query.hpp"

#ifndef RMGS_CUDA_MIN_COMPUTE
#error "RMGS_CUDA_MIN_COMPUTE comes from cuda/sources.cmake"
#endif

namespace rmgs::cuda {

std::vector<DeviceInfo> list_devices() {
  std::vector<DeviceInfo> out;
  int n = 0;
  if (cudaGetDeviceCount(&n) != cudaSuccess) {
    cudaGetLastError();  // clear the sticky error so later calls start clean
    return out;
  }
  for (int i = 0; i < n; ++i) {
    cudaDeviceProp p{};
    if (cudaGetDeviceProperties(&p, i) != cudaSuccess) continue;
    out.push_back({i, p.name, p.major, p.minor, p.totalGlobalMem, p.multiProcessorCount});
  }
  return out;
}

std::string no_device_reason() {
  int n = 0;
  const cudaError_t e = cudaGetDeviceCount(&n);
  cudaGetLastError();
  if (e != cudaSuccess) return cudaGetErrorString(e);
  return n == 0 ? "no CUDA-capable device" : "";
}

int min_compute_capability() {
  return RMGS_CUDA_MIN_COMPUTE;
}

std::string unusable_reason() {
  const std::vector<DeviceInfo> devices = list_devices();
  if (devices.empty()) {
    const std::string why = no_device_reason();
    return why.empty() ? "no CUDA-capable device" : why;
  }
  const DeviceInfo& d = devices.front();
  const int cc = 10 * d.compute_major + d.compute_minor, min = min_compute_capability();
  if (cc < min)
    return "device 0 (" + d.name + ") has compute capability " + std::to_string(d.compute_major) +
           "." + std::to_string(d.compute_minor) + "; this build has GPU code for " +
           std::to_string(min / 10) + "." + std::to_string(min % 10) +
           " and newer (RMGS_CUDA_ARCHITECTURES)";
  return "";
}

}  // namespace rmgs::cuda
