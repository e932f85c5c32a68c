// INRIA 3D Gaussian Splatting PLY files (the format of graphdeco-inria/gaussian-splatting,
// read by most splat viewers), DESIGN.md §4 and §6.
//
// One element `vertex`, one row per Gaussian, float32 properties in this order:
//   x y z nx ny nz f_dc_0 f_dc_1 f_dc_2 f_rest_0 .. f_rest_{3(K-1)-1}
//   opacity scale_0 scale_1 scale_2 rot_0 rot_1 rot_2 rot_3
// with K = (degree + 1)² SH coefficients per channel. Values are pre-activation, exactly as
// map::Gaussians holds them: mean in metres, log-scale (scale = exp, metres), opacity logit,
// quaternion w,x,y,z (rot_0 = w; not required to be normalized). f_rest is channel-major:
//   f_rest_{c * (K - 1) + (k - 1)} = sh[(i * K + k) * 3 + c]   for channel c, coefficient k >= 1
// while f_dc_c = sh[(i * K) * 3 + c]. nx ny nz are written as 0 and are optional on read.
// The SH degree follows from the number of f_rest_* properties: 0, 9, 24, 45 -> 0, 1, 2, 3.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "map/gaussians.hpp"

namespace rmgs::storage {

// Reads a 3DGS PLY (binary_little_endian or ascii). Gaussian properties may be float or
// double (converted to float); other properties of any scalar type, and other elements,
// are skipped. Throws core::InputError naming the file and the problem: not a PLY, no
// vertex element, big-endian or unknown format, a missing property (named), an unsupported
// property type, a bad f_rest count, truncated data (expected N vertices, file ends at k),
// a non-finite value (vertex index and property named), a quaternion of zero norm.
map::Gaussians read_gaussian_ply(const std::string& path);

// Writes `g` as binary_little_endian in the INRIA layout above. Atomic: the data go to a
// temporary file beside `path`, which is flushed to disk and then renamed over `path`, so
// a reader never sees a partial file. Throws core::InputError if the file cannot be
// written, std::invalid_argument if `g` is inconsistent (see Gaussians::check_consistent)
// or holds a value the reader would reject (non-finite, zero-norm quaternion).
void write_gaussian_ply(const std::string& path, const map::Gaussians& g);

struct PlyInfo {
  std::size_t count = 0;                // number of Gaussians (vertices)
  int sh_degree = 0;                    // 0..3, from the f_rest_* count
  std::vector<std::string> properties;  // vertex property names, in file order
  std::string format;                   // "binary_little_endian" or "ascii"
};

// Whether `path` is a PLY whose vertex element carries scale_0 and rot_0, the marks of the
// INRIA layout, rather than a plain point cloud. Reads only the header (any format, CRLF
// line ends included); false for a file that is not PLY or whose header does not parse (a
// point cloud reader then says why). Throws core::InputError when the file cannot be read.
bool is_gaussian_ply(const std::string& path);

// Reads and checks only the header (and, for binary files, that the file is long enough);
// throws core::InputError for the same header problems as read_gaussian_ply.
PlyInfo inspect_gaussian_ply(const std::string& path);

}  // namespace rmgs::storage
