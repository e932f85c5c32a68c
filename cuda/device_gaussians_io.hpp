// Copies between map::Gaussians (host, Eigen vectors) and DeviceGaussians, whose arrays hold
// exactly the host vectors' bytes. Plain C++: the backend and the tests use it; the .cu
// files, which nvcc compiles, never see Eigen.
#pragma once

#include <cstddef>
#include <vector>

#include "cuda/rasterizer.hpp"
#include "map/gaussians.hpp"

namespace rmgs::cuda {

// A vector of fixed-size Eigen vectors as its floats.
template <class V>
const float* floats(const std::vector<V>& v) {
  return reinterpret_cast<const float*>(v.data());
}
template <class V>
float* floats(std::vector<V>& v) {
  return reinterpret_cast<float*>(v.data());
}

// Writes g into Gaussians [first, first + g.size()) of d, which must exist and have g's SH
// degree.
void upload_at(DeviceGaussians& d, std::size_t first, const map::Gaussians& g);

// Overwrites `out` with d (its storage is reused when it already has this shape).
void download(const DeviceGaussians& d, map::Gaussians& out);

}  // namespace rmgs::cuda
