// Files around a registration: point clouds (PLY, PCD) and 4x4 rigid transforms.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/se3.hpp"

namespace rmgs::loop {

// The x y z of every point of a .ply or .pcd file (by extension, case-insensitive), in the
// file's frame (metres). PLY: storage::read_ply_points (ascii or binary of either byte
// order, coordinates of any scalar type, other properties and elements such as faces
// skipped). PCD: PCL's reader (ascii, binary, binary_compressed), coordinates of any field
// type, other fields (normals, packed rgb, `_` padding) skipped. Points with a non-finite
// coordinate (the NaN points of organized clouds) and points at exactly (0, 0, 0) (a driver's
// missing return) are dropped. Throws core::InputError("<path>: ...") for an unreadable
// file, an unknown extension, a malformed header (PLY: its line), missing x/y/z, data that
// do not parse or end early (PLY: the element and row), or no point left.
std::vector<Eigen::Vector3d> read_point_cloud(const std::string& path);

// A rigid transform as text: 16 numbers (4x4, row-major; the last row must be 0 0 0 1) or
// 12 (the top 3x4), separated by whitespace or commas; '#' starts a comment. The rotation
// block must be orthonormal within 1e-4 (it is then projected exactly onto SO(3)). Throws
// core::InputError("<path>: ...") naming the problem.
core::SE3 read_transform(const std::string& path);
core::SE3 parse_transform(const std::string& text, const std::string& what);

// The 16 numbers of T row-major, separated by single spaces, with 9 significant digits.
std::string format_transform_row_major(const core::SE3& T);

// Rotation angle (degrees) and translation norm (metres) of a⁻¹ b: how far b is from a.
double rotation_error_deg(const core::SE3& a, const core::SE3& b);
double translation_error_m(const core::SE3& a, const core::SE3& b);

}  // namespace rmgs::loop
