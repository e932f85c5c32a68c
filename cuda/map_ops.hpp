// Whole-map operations on the device state of the CUDA backend: compaction after a
// removal, rigid segment transforms, frozen flags, and the per-step visibility masks.
#pragma once

#include <cstddef>
#include <cstdint>

#include "cuda/device_buffer.hpp"
#include "cuda/rasterizer.hpp"

namespace rmgs::cuda {

// Destination index of each kept row (exclusive prefix sum of keep != 0) and the kept count.
std::size_t keep_indices(const std::uint8_t* keep, std::size_t n,
                         DeviceBuffer<std::uint32_t>& index, DeviceBuffer<unsigned char>& temp);

// Keeps the rows (of `width` elements) with keep[i] != 0, in order, shrinking `buf` to
// kept * width. `index` comes from keep_indices.
template <class T>
void compact_rows(DeviceBuffer<T>& buf, std::size_t n, int width, const std::uint8_t* keep,
                  const std::uint32_t* index, std::size_t kept);

// mean → R mean + t and q → q_T ⊗ q for the Gaussians of `segment` (R row-major, q_T w,x,y,z).
void transform_segment(DeviceGaussians& g, const std::uint32_t* segment_ids, std::uint32_t segment,
                       const float R[9], const float t[3], const float qT[4]);

// frozen[i] = value where segment_ids[i] == segment.
void set_frozen(std::uint8_t* frozen, const std::uint32_t* segment_ids, std::size_t n,
                std::uint32_t segment, std::uint8_t value);

// acc[i] |= add[i].
void or_into(std::uint8_t* acc, const std::uint8_t* add, std::size_t n);

// update[i] = visible[i] && !frozen[i]; returns the number of visible Gaussians.
std::size_t update_mask(const std::uint8_t* visible, const std::uint8_t* frozen, std::size_t n,
                        std::uint8_t* update, DeviceBuffer<unsigned long long>& counter);

}  // namespace rmgs::cuda
