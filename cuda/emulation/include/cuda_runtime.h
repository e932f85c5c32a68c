// CPU emulation of the part of the CUDA runtime API that cuda/ uses (see cuda/emulation/
// README in grid.hpp): same names and signatures, so cuda/'s host code and kernels compile
// unchanged with g++ against this header instead of the toolkit's. "Device" memory is host
// memory the emulator owns (memory.hpp): outside kernels and copies it is unreadable, so host
// code that touches a device pointer crashes here as it would fault on a GPU.
//
// Only for the emulated test build (target rmgs_cuda_emulated); never linked into tools.
#pragma once

#include <cstddef>

// Vector types (CUDA's vector_types.h): same members and alignment.
struct uint3 {
  unsigned x, y, z;
};
struct dim3 {
  unsigned x, y, z;
  constexpr dim3(unsigned vx = 1, unsigned vy = 1, unsigned vz = 1) : x(vx), y(vy), z(vz) {}
};
struct alignas(8) float2 {
  float x, y;
};
struct alignas(16) float4 {
  float x, y, z, w;
};
inline float2 make_float2(float x, float y) {
  return {x, y};
}
inline float4 make_float4(float x, float y, float z, float w) {
  return {x, y, z, w};
}

// The toolkit's codes for the errors the emulator reports.
enum cudaError_t {
  cudaSuccess = 0,
  cudaErrorInvalidValue = 1,
  cudaErrorMemoryAllocation = 2,
  cudaErrorInvalidConfiguration = 9,
  cudaErrorInvalidDevice = 101,
  cudaErrorLaunchFailure = 719,
};

enum cudaMemcpyKind {
  cudaMemcpyHostToDevice = 1,
  cudaMemcpyDeviceToHost = 2,
  cudaMemcpyDeviceToDevice = 3,
};

struct CUstream_st;
using cudaStream_t = CUstream_st*;  // only the default stream (null) exists
struct CUevent_st;
using cudaEvent_t = CUevent_st*;

struct cudaDeviceProp {
  char name[256];
  std::size_t totalGlobalMem;
  int major, minor;
  int multiProcessorCount;
};

cudaError_t cudaGetDeviceCount(int* count);
cudaError_t cudaGetDeviceProperties(cudaDeviceProp* prop, int device);
cudaError_t cudaSetDevice(int device);

cudaError_t cudaMalloc(void** ptr, std::size_t bytes);
cudaError_t cudaFree(void* ptr);
cudaError_t cudaMemcpy(void* dst, const void* src, std::size_t bytes, cudaMemcpyKind kind);
cudaError_t cudaMemset(void* ptr, int value, std::size_t bytes);

// Launch errors, as the runtime: cudaGetLastError returns and clears them.
cudaError_t cudaGetLastError();
const char* cudaGetErrorName(cudaError_t e);
// For an error the emulator raised, its detailed message (which kernel, block, thread and
// what went wrong) while that error is the latest; else the toolkit's generic text.
const char* cudaGetErrorString(cudaError_t e);

cudaError_t cudaEventCreate(cudaEvent_t* event);
cudaError_t cudaEventDestroy(cudaEvent_t event);
cudaError_t cudaEventRecord(cudaEvent_t event, cudaStream_t stream = nullptr);
cudaError_t cudaEventSynchronize(cudaEvent_t event);
cudaError_t cudaEventElapsedTime(float* ms, cudaEvent_t start, cudaEvent_t end);
