// Keyframe images at the training resolution (mapper.hpp, train_scale): RGB by an area
// filter, depth by the nearest return of each source block (averaging depths would invent
// surfaces between a foreground edge and the background behind it).
#pragma once

#include <cstdint>
#include <vector>

namespace rmgs::mapping {

// `rgb` holds w × h × 3 bytes, row-major; returns w2 × h2 × 3. Equal sizes copy. Throws
// std::invalid_argument on a size mismatch or a non-positive size.
std::vector<std::uint8_t> resize_rgb8(const std::vector<std::uint8_t>& rgb, int w, int h, int w2,
                                      int h2);

// `depth` holds w × h values (m, 0 = none); each target pixel takes the smallest positive
// value among the source pixels it covers (0 when none). Equal sizes copy. Throws
// std::invalid_argument on a size mismatch or a non-positive size.
std::vector<float> resize_depth_nearest(const std::vector<float>& depth, int w, int h, int w2,
                                        int h2);

}  // namespace rmgs::mapping
