// The emulated runtime's error state (runtime.cpp), shared with the launcher (grid.cpp) and
// the CUB emulation (include/cub/cub.cuh).
#pragma once

#include <cuda_runtime.h>

#include <string>

namespace rmgs::cuda::emulation {

// Makes e the last error (cudaGetLastError) with a detailed message (cudaGetErrorString),
// and prints the message to stderr: a failing launch is then visible even where the caller
// only sees the code. Returns e.
cudaError_t raise_error(cudaError_t e, const std::string& message);

}  // namespace rmgs::cuda::emulation
