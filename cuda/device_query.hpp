// What CUDA devices this process can use. The CUDA render backend (render::Backend) is
// built on top of this target; `render.backend: auto` picks CUDA only when a device exists.
#pragma once

#include <string>
#include <vector>

namespace rmgs::cuda {

struct DeviceInfo {
  int index = 0;
  std::string name;
  int compute_major = 0, compute_minor = 0;
  std::size_t memory_bytes = 0;
  int multiprocessors = 0;
};

// Devices visible to the CUDA runtime; empty when there is no driver or no GPU (never
// throws: "no GPU" is a normal state on CPU machines).
std::vector<DeviceInfo> list_devices();

// The runtime's reason when list_devices() is empty (e.g. "no CUDA-capable device").
std::string no_device_reason();

// The oldest compute capability this build has GPU code for (major * 10 + minor; from
// RMGS_CUDA_ARCHITECTURES, cuda/sources.cmake); 0 when the list names no number ("native").
int min_compute_capability();

// "" when device 0, the one the backend uses, can run this build's kernels; else why not
// (no device with the runtime's words, or a compute capability below the build's).
std::string unusable_reason();

}  // namespace rmgs::cuda
