// Emulated device memory: every cudaMalloc is its own mapping, placed so that the buffer
// ends (rounded up to 16 bytes) right before an inaccessible guard page, and the whole
// buffer is inaccessible except while a kernel, a copy or a CUB call runs (DeviceAccess).
// So both a kernel that runs past the end of a buffer and host code that dereferences a
// device pointer crash with a message (fault.hpp) instead of passing unnoticed, as the
// same bugs would fault on a GPU. One process-wide table; the runtime serializes its users.
#pragma once

#include <cstddef>
#include <mutex>
#include <string>

namespace rmgs::cuda::emulation {

// Held by every emulated runtime call and launch: the emulator (its memory table, the
// kernels' __shared__ statics, the thread indices) serves one caller at a time.
std::recursive_mutex& runtime_mutex();

// nullptr when the mapping fails. bytes > 0. The contents are all-ones bytes, not zeros, so
// that a kernel reading memory nobody wrote shows it.
void* device_allocate(std::size_t bytes);
// False when ptr is not the start of a live allocation.
bool device_free(void* ptr);

// True when ptr points into any live allocation.
bool is_device_pointer(const void* ptr);
// "" when [ptr, ptr + bytes) lies in one live allocation (or bytes == 0), else what is wrong with
// it
// ("`what` ... is not device memory" / "... runs N bytes past its allocation").
std::string check_device_range(const void* ptr, std::size_t bytes, const char* what);

// While one exists, every allocation is readable and writable. Nests.
class DeviceAccess {
 public:
  DeviceAccess();
  ~DeviceAccess();
  DeviceAccess(const DeviceAccess&) = delete;
  DeviceAccess& operator=(const DeviceAccess&) = delete;
};

}  // namespace rmgs::cuda::emulation
