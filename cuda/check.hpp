// Error checking for CUDA runtime calls. Every call goes through RMGS_CUDA_CHECK so a
// failure surfaces as an exception naming the call site and the runtime's message,
// instead of a silently wrong image several kernels later.
#pragma once

#include <cuda_runtime.h>

#include <stdexcept>
#include <string>

namespace rmgs::cuda::detail {

[[noreturn]] inline void throw_cuda_error(cudaError_t e, const char* call, const char* file,
                                          int line) {
  throw std::runtime_error(std::string("CUDA error at ") + file + ":" + std::to_string(line) +
                           ": " + call + ": " + cudaGetErrorName(e) + ": " + cudaGetErrorString(e));
}

}  // namespace rmgs::cuda::detail

#define RMGS_CUDA_CHECK(call)                                                            \
  do {                                                                                   \
    const cudaError_t rmgs_cuda_err_ = (call);                                           \
    if (rmgs_cuda_err_ != cudaSuccess)                                                   \
      ::rmgs::cuda::detail::throw_cuda_error(rmgs_cuda_err_, #call, __FILE__, __LINE__); \
  } while (0)

// After a kernel launch: launch-configuration errors are reported by cudaGetLastError;
// errors inside the kernel surface at the next synchronizing call (also checked).
#define RMGS_CUDA_CHECK_LAUNCH() RMGS_CUDA_CHECK(cudaGetLastError())
