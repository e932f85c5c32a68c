// An owning, typed device allocation (RAII around cudaMalloc / cudaFree). Plain C++: host
// code (the backend, the tests) includes it as well as the .cu files.
//
// Sizes only grow the allocation: resize() to a smaller size keeps the memory, so per-frame
// buffers (images, tile lists) stop allocating after the first few frames. resize() does
// NOT keep the contents (most buffers are rewritten each frame); grow_keep() does.
#pragma once

#include <cuda_runtime.h>

#include <cstddef>
#include <utility>
#include <vector>

#include "cuda/check.hpp"

namespace rmgs::cuda {

template <class T>
class DeviceBuffer {
 public:
  DeviceBuffer() = default;
  explicit DeviceBuffer(std::size_t n) { resize(n); }
  ~DeviceBuffer() {
    if (ptr_) cudaFree(ptr_);  // no throw from a destructor; nothing useful to do on failure
  }
  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;
  DeviceBuffer(DeviceBuffer&& o) noexcept
      : ptr_(std::exchange(o.ptr_, nullptr)),
        size_(std::exchange(o.size_, 0)),
        capacity_(std::exchange(o.capacity_, 0)) {}
  DeviceBuffer& operator=(DeviceBuffer&& o) noexcept {
    if (this != &o) {
      if (ptr_) cudaFree(ptr_);
      ptr_ = std::exchange(o.ptr_, nullptr);
      size_ = std::exchange(o.size_, 0);
      capacity_ = std::exchange(o.capacity_, 0);
    }
    return *this;
  }

  T* data() { return ptr_; }
  const T* data() const { return ptr_; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }

  // n elements, contents undefined.
  void resize(std::size_t n) {
    if (n > capacity_) {
      T* p = nullptr;
      RMGS_CUDA_CHECK(cudaMalloc(reinterpret_cast<void**>(&p), n * sizeof(T)));
      if (ptr_) cudaFree(ptr_);
      ptr_ = p;
      capacity_ = n;
    }
    size_ = n;
  }
  // n elements, the first min(size(), n) kept.
  void grow_keep(std::size_t n) {
    if (n > capacity_) {
      T* p = nullptr;
      RMGS_CUDA_CHECK(cudaMalloc(reinterpret_cast<void**>(&p), n * sizeof(T)));
      if (size_ > 0)
        RMGS_CUDA_CHECK(cudaMemcpy(p, ptr_, size_ * sizeof(T), cudaMemcpyDeviceToDevice));
      if (ptr_) cudaFree(ptr_);
      ptr_ = p;
      capacity_ = n;
    }
    size_ = n;
  }
  void zero() {
    if (size_ > 0) RMGS_CUDA_CHECK(cudaMemset(ptr_, 0, size_ * sizeof(T)));
  }
  // Copies host values into elements [offset, offset + n) (which must exist).
  void upload_at(std::size_t offset, const T* src, std::size_t n) {
    if (n > 0)
      RMGS_CUDA_CHECK(cudaMemcpy(ptr_ + offset, src, n * sizeof(T), cudaMemcpyHostToDevice));
  }
  void upload(const T* src, std::size_t n) {
    resize(n);
    upload_at(0, src, n);
  }
  void upload(const std::vector<T>& v) { upload(v.data(), v.size()); }
  void download(T* dst, std::size_t n) const {
    if (n > 0) RMGS_CUDA_CHECK(cudaMemcpy(dst, ptr_, n * sizeof(T), cudaMemcpyDeviceToHost));
  }
  // Copies elements [offset, offset + n) to the host.
  void download_range(T* dst, std::size_t offset, std::size_t n) const {
    if (n > 0)
      RMGS_CUDA_CHECK(cudaMemcpy(dst, ptr_ + offset, n * sizeof(T), cudaMemcpyDeviceToHost));
  }
  std::vector<T> to_host() const {
    std::vector<T> v(size_);
    download(v.data(), size_);
    return v;
  }

 private:
  T* ptr_ = nullptr;
  std::size_t size_ = 0, capacity_ = 0;
};

}  // namespace rmgs::cuda
