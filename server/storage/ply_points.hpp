// The points of any PLY file (point clouds and meshes as PCL, Open3D, MeshLab, CloudCompare
// and others write them), for registration and other uses that need only positions.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace rmgs::storage {

// The x y z of every row of the `vertex` element, in file order and as stored (non-finite
// values included; the caller decides what to drop). Formats: ascii, binary_little_endian
// and binary_big_endian. x, y and z may have any scalar type (char .. double, also under
// their sized names int8 .. float64); other vertex properties, list properties and other
// elements (a `face` element before or after the vertices) are skipped. Throws
// core::InputError("<path>: ...") naming the header line, or the element, row and property,
// for: a file that cannot be read, a malformed header, no vertex element, a missing or
// list-typed x/y/z, a number that does not parse, a bad list count, and data that end
// before the vertex element does.
std::vector<Eigen::Vector3d> read_ply_points(const std::string& path);

}  // namespace rmgs::storage
