// CPU emulation of the CUB device-wide algorithms cuda/ uses, with CUB's calling convention
// (a first call with null temp storage asks for its size) and its result: a STABLE radix sort
// on the key bits [begin_bit, end_bit) only, scans as std::inclusive/exclusive_scan. Each
// call checks what CUB leaves undefined or rejects: temp storage smaller than asked for, and
// input or output ranges that are not device memory of num_items elements.
#pragma once

#include <cuda_runtime.h>

#include <algorithm>
#include <cstdint>
#include <iterator>
#include <numeric>
#include <string>
#include <type_traits>
#include <vector>

#include "cuda/emulation/memory.hpp"
#include "cuda/emulation/runtime_state.hpp"

namespace cub {
namespace emulation_detail {

namespace emu = ::rmgs::cuda::emulation;

// The size the first call reports; the second must pass at least this much.
inline std::size_t temp_bytes(int num_items, std::size_t per_item) {
  return 256 + std::size_t(num_items < 0 ? 0 : num_items) * per_item;
}

// cudaSuccess, or the error for the first check that fails (also the last error).
inline cudaError_t check(const char* call, void* temp, std::size_t bytes, std::size_t needed,
                         int num_items,
                         std::initializer_list<std::pair<const void*, std::size_t>> ranges) {
  std::string why;
  if (num_items < 0) why = "num_items " + std::to_string(num_items) + " < 0";
  if (why.empty() && bytes < needed)
    why = "temp storage of " + std::to_string(bytes) + " bytes, " + std::to_string(needed) +
          " needed (the size query's answer)";
  if (why.empty()) why = emu::check_device_range(temp, needed, "the temp storage");
  int k = 0;
  for (const auto& [ptr, size] : ranges) {
    if (!why.empty()) break;
    const std::string what = "array " + std::to_string(k++);
    why = emu::check_device_range(ptr, size, what.c_str());
  }
  if (why.empty()) return cudaSuccess;
  return emu::raise_error(cudaErrorInvalidValue, std::string("cub::") + call + ": " + why);
}

}  // namespace emulation_detail

struct DeviceRadixSort {
  template <class Key, class Value>
  static cudaError_t SortPairs(void* temp, std::size_t& temp_bytes, const Key* keys_in,
                               Key* keys_out, const Value* values_in, Value* values_out,
                               int num_items, int begin_bit = 0, int end_bit = int(sizeof(Key) * 8),
                               cudaStream_t = nullptr) {
    static_assert(std::is_unsigned_v<Key>, "the emulation sorts unsigned integer keys");
    namespace d = emulation_detail;
    const std::size_t needed = d::temp_bytes(num_items, sizeof(Key) + sizeof(Value));
    if (!temp) {
      temp_bytes = needed;
      return cudaSuccess;
    }
    const std::lock_guard<std::recursive_mutex> lock(d::emu::runtime_mutex());
    if (begin_bit < 0 || end_bit > int(sizeof(Key) * 8) || begin_bit >= end_bit)
      return d::emu::raise_error(cudaErrorInvalidValue,
                                 "cub::DeviceRadixSort::SortPairs: bits [" +
                                     std::to_string(begin_bit) + ", " + std::to_string(end_bit) +
                                     ") of a " + std::to_string(sizeof(Key) * 8) + "-bit key");
    const std::size_t n = std::size_t(num_items < 0 ? 0 : num_items);
    const cudaError_t e =
        d::check("DeviceRadixSort::SortPairs", temp, temp_bytes, needed, num_items,
                 {{keys_in, n * sizeof(Key)},
                  {keys_out, n * sizeof(Key)},
                  {values_in, n * sizeof(Value)},
                  {values_out, n * sizeof(Value)}});
    if (e != cudaSuccess) return e;
    const d::emu::DeviceAccess access;
    const int width = end_bit - begin_bit;
    const Key mask = width >= int(sizeof(Key) * 8) ? Key(~Key(0)) : Key((Key(1) << width) - 1);
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t(0));
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return Key(keys_in[a] >> begin_bit & mask) < Key(keys_in[b] >> begin_bit & mask);
    });
    std::vector<Key> keys(n);
    std::vector<Value> values(n);
    for (std::size_t k = 0; k < n; ++k) {
      keys[k] = keys_in[order[k]];
      values[k] = values_in[order[k]];
    }
    std::copy(keys.begin(), keys.end(), keys_out);
    std::copy(values.begin(), values.end(), values_out);
    return cudaSuccess;
  }
};

struct DeviceScan {
  template <class In, class Out>
  static cudaError_t InclusiveSum(void* temp, std::size_t& temp_bytes, In in, Out out,
                                  int num_items, cudaStream_t = nullptr) {
    return scan(true, temp, temp_bytes, in, out, num_items);
  }
  template <class In, class Out>
  static cudaError_t ExclusiveSum(void* temp, std::size_t& temp_bytes, In in, Out out,
                                  int num_items, cudaStream_t = nullptr) {
    return scan(false, temp, temp_bytes, in, out, num_items);
  }

 private:
  template <class T, class U>
  static cudaError_t scan(bool inclusive, void* temp, std::size_t& temp_bytes, const T* in, U* out,
                          int num_items) {
    namespace d = emulation_detail;
    const std::size_t needed = d::temp_bytes(0, 0);
    if (!temp) {
      temp_bytes = needed;
      return cudaSuccess;
    }
    const std::lock_guard<std::recursive_mutex> lock(d::emu::runtime_mutex());
    const std::size_t n = std::size_t(num_items < 0 ? 0 : num_items);
    const cudaError_t e =
        d::check(inclusive ? "DeviceScan::InclusiveSum" : "DeviceScan::ExclusiveSum", temp,
                 temp_bytes, needed, num_items, {{in, n * sizeof(T)}, {out, n * sizeof(U)}});
    if (e != cudaSuccess) return e;
    const d::emu::DeviceAccess access;
    std::vector<U> result(n);
    U acc{};
    for (std::size_t k = 0; k < n; ++k) {  // in and out may be the same array
      if (inclusive) acc = U(acc + in[k]);
      result[k] = acc;
      if (!inclusive) acc = U(acc + in[k]);
    }
    std::copy(result.begin(), result.end(), out);
    return cudaSuccess;
  }
};

}  // namespace cub
