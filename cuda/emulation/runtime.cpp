// The emulated CUDA runtime API (include/cuda_runtime.h): one device, host memory behind
// the checks of memory.hpp, synchronous everything.
#include <cuda_runtime.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "cuda/emulation/fault.hpp"
#include "cuda/emulation/memory.hpp"
#include "cuda/emulation/runtime_state.hpp"

struct CUevent_st {
  std::chrono::steady_clock::time_point at;
  bool recorded = false;
};

namespace rmgs::cuda::emulation {
namespace {

cudaError_t g_last = cudaSuccess;
cudaError_t g_detail_code = cudaSuccess;
std::string g_detail;

using Lock = std::lock_guard<std::recursive_mutex>;

// A failed call's error: returned by the call and also the last error, as the runtime does.
cudaError_t fail(cudaError_t e, const std::string& call, const std::string& why) {
  return raise_error(e, call + ": " + why);
}

}  // namespace

cudaError_t raise_error(cudaError_t e, const std::string& message) {
  g_last = e;
  g_detail_code = e;
  g_detail = message;
  std::fprintf(stderr, "RMGS CUDA emulation: %s\n", message.c_str());
  return e;
}

}  // namespace rmgs::cuda::emulation

using namespace rmgs::cuda::emulation;

cudaError_t cudaGetDeviceCount(int* count) {
  if (!count) return fail(cudaErrorInvalidValue, "cudaGetDeviceCount", "null count");
  *count = 1;
  return cudaSuccess;
}

cudaError_t cudaGetDeviceProperties(cudaDeviceProp* prop, int device) {
  if (!prop) return fail(cudaErrorInvalidValue, "cudaGetDeviceProperties", "null prop");
  if (device != 0)
    return fail(cudaErrorInvalidDevice, "cudaGetDeviceProperties",
                "device " + std::to_string(device) + " (the emulator has device 0 only)");
  *prop = cudaDeviceProp{};
  std::snprintf(prop->name, sizeof prop->name, "RMGS CUDA emulation on the CPU");
  // 9.0 (an H100's), or RMGS_CUDA_EMULATION_CC="major.minor" to try the backend's
  // device check with another.
  prop->major = 9;
  prop->minor = 0;
  if (const char* cc = std::getenv("RMGS_CUDA_EMULATION_CC")) {
    int major = 0, minor = 0;
    if (std::sscanf(cc, "%d.%d", &major, &minor) != 2 || major < 1 || minor < 0 || minor > 9)
      return fail(cudaErrorInvalidDevice, "cudaGetDeviceProperties",
                  std::string("RMGS_CUDA_EMULATION_CC='") + cc + "' is not major.minor");
    prop->major = major;
    prop->minor = minor;
  }
  prop->totalGlobalMem = std::size_t(16) << 30;
  prop->multiProcessorCount = 1;
  return cudaSuccess;
}

cudaError_t cudaSetDevice(int device) {
  if (device != 0)
    return fail(cudaErrorInvalidDevice, "cudaSetDevice", "device " + std::to_string(device));
  return cudaSuccess;
}

cudaError_t cudaMalloc(void** ptr, std::size_t bytes) {
  const Lock lock(runtime_mutex());
  if (!ptr) return fail(cudaErrorInvalidValue, "cudaMalloc", "null pointer argument");
  *ptr = nullptr;
  if (bytes == 0) return cudaSuccess;
  install_fault_handler();
  *ptr = device_allocate(bytes);
  if (!*ptr) return fail(cudaErrorMemoryAllocation, "cudaMalloc", std::to_string(bytes) + " bytes");
  return cudaSuccess;
}

cudaError_t cudaFree(void* ptr) {
  const Lock lock(runtime_mutex());
  if (!ptr) return cudaSuccess;
  if (!device_free(ptr))
    return fail(cudaErrorInvalidValue, "cudaFree", "not the start of a live allocation");
  return cudaSuccess;
}

cudaError_t cudaMemcpy(void* dst, const void* src, std::size_t bytes, cudaMemcpyKind kind) {
  const Lock lock(runtime_mutex());
  if (bytes == 0) return cudaSuccess;
  if (!dst || !src) return fail(cudaErrorInvalidValue, "cudaMemcpy", "null pointer");
  if (kind != cudaMemcpyHostToDevice && kind != cudaMemcpyDeviceToHost &&
      kind != cudaMemcpyDeviceToDevice)
    return fail(cudaErrorInvalidValue, "cudaMemcpy", "kind " + std::to_string(int(kind)));
  const bool dst_dev = kind == cudaMemcpyHostToDevice || kind == cudaMemcpyDeviceToDevice;
  const bool src_dev = kind == cudaMemcpyDeviceToHost || kind == cudaMemcpyDeviceToDevice;
  std::string why;
  if (dst_dev) why = check_device_range(dst, bytes, "the destination");
  if (why.empty() && src_dev) why = check_device_range(src, bytes, "the source");
  if (why.empty() && !dst_dev && is_device_pointer(dst))
    why = "the destination is device memory, the kind says host";
  if (why.empty() && !src_dev && is_device_pointer(src))
    why = "the source is device memory, the kind says host";
  if (!why.empty())
    return fail(cudaErrorInvalidValue, "cudaMemcpy of " + std::to_string(bytes) + " bytes", why);
  const DeviceAccess access;
  std::memmove(dst, src, bytes);
  return cudaSuccess;
}

cudaError_t cudaMemset(void* ptr, int value, std::size_t bytes) {
  const Lock lock(runtime_mutex());
  if (bytes == 0) return cudaSuccess;
  const std::string why = check_device_range(ptr, bytes, "the buffer");
  if (!why.empty())
    return fail(cudaErrorInvalidValue, "cudaMemset of " + std::to_string(bytes) + " bytes", why);
  const DeviceAccess access;
  std::memset(ptr, value, bytes);
  return cudaSuccess;
}

cudaError_t cudaGetLastError() {
  const cudaError_t e = g_last;
  g_last = cudaSuccess;
  return e;
}

const char* cudaGetErrorName(cudaError_t e) {
  switch (e) {
    case cudaSuccess:
      return "cudaSuccess";
    case cudaErrorInvalidValue:
      return "cudaErrorInvalidValue";
    case cudaErrorMemoryAllocation:
      return "cudaErrorMemoryAllocation";
    case cudaErrorInvalidConfiguration:
      return "cudaErrorInvalidConfiguration";
    case cudaErrorInvalidDevice:
      return "cudaErrorInvalidDevice";
    case cudaErrorLaunchFailure:
      return "cudaErrorLaunchFailure";
  }
  return "cudaErrorUnknown";
}

const char* cudaGetErrorString(cudaError_t e) {
  if (e != cudaSuccess && e == g_detail_code && !g_detail.empty()) return g_detail.c_str();
  switch (e) {
    case cudaSuccess:
      return "no error";
    case cudaErrorInvalidValue:
      return "invalid argument";
    case cudaErrorMemoryAllocation:
      return "out of memory";
    case cudaErrorInvalidConfiguration:
      return "invalid configuration argument";
    case cudaErrorInvalidDevice:
      return "invalid device ordinal";
    case cudaErrorLaunchFailure:
      return "unspecified launch failure";
  }
  return "unknown error";
}

cudaError_t cudaEventCreate(cudaEvent_t* event) {
  if (!event) return fail(cudaErrorInvalidValue, "cudaEventCreate", "null event");
  *event = new CUevent_st;
  return cudaSuccess;
}

cudaError_t cudaEventDestroy(cudaEvent_t event) {
  delete event;
  return cudaSuccess;
}

cudaError_t cudaEventRecord(cudaEvent_t event, cudaStream_t) {
  if (!event) return fail(cudaErrorInvalidValue, "cudaEventRecord", "null event");
  event->at = std::chrono::steady_clock::now();
  event->recorded = true;
  return cudaSuccess;
}

cudaError_t cudaEventSynchronize(cudaEvent_t event) {
  if (!event) return fail(cudaErrorInvalidValue, "cudaEventSynchronize", "null event");
  return cudaSuccess;
}

cudaError_t cudaEventElapsedTime(float* ms, cudaEvent_t start, cudaEvent_t end) {
  if (!ms || !start || !end || !start->recorded || !end->recorded)
    return fail(cudaErrorInvalidValue, "cudaEventElapsedTime", "an event was not recorded");
  *ms = std::chrono::duration<float, std::milli>(end->at - start->at).count();
  return cudaSuccess;
}
