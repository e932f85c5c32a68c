// Unaligned reads and writes of trivially copyable values in byte buffers, in the host's
// byte order (little-endian on every platform RMGS builds for; the blob and tile formats
// are little-endian). The caller guarantees sizeof(T) bytes at `at`.
#pragma once

#include <cstdint>
#include <cstring>

namespace rmgs::storage {

template <class T>
void put_bytes(std::uint8_t* at, T v) {
  std::memcpy(at, &v, sizeof(T));
}

template <class T>
T get_bytes(const std::uint8_t* at) {
  T v;
  std::memcpy(&v, at, sizeof(T));
  return v;
}

}  // namespace rmgs::storage
