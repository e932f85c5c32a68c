// read_point_cloud on PLY and PCD files as other tools write them: PCL's own writers (PLY
// binary and ascii; PCD ascii, binary and binary_compressed; padding fields, packed rgb,
// organized clouds with NaN points), and the PLY shapes of Open3D, MeshLab and CloudCompare
// (double coordinates, normals, colours, a face element after the vertices, comment and
// obj_info lines, sized type names, CRLF header) and big-endian PLY. Bad files fail with an
// error naming the file, the element or line, and the problem.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "loop/registration_io.hpp"

namespace rmgs::loop {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path temp_dir() {
  const fs::path d =
      fs::temp_directory_path() / ("rmgs_cloud_files_" + std::to_string(::getpid()) + "_" +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(d);
  return d;
}

// Point i of the test clouds: off-integer coordinates, none at the origin.
Eigen::Vector3d expected_point(int i) {
  return {0.5 + 0.25 * i, -1.0 - 0.125 * i, 2.0 + 0.0625 * i};
}

constexpr int kPoints = 7;

pcl::PointCloud<pcl::PointXYZRGBNormal> colored_cloud() {
  pcl::PointCloud<pcl::PointXYZRGBNormal> c;
  for (int i = 0; i < kPoints; ++i) {
    pcl::PointXYZRGBNormal p;
    const Eigen::Vector3d e = expected_point(i);
    p.x = static_cast<float>(e.x());
    p.y = static_cast<float>(e.y());
    p.z = static_cast<float>(e.z());
    p.r = static_cast<std::uint8_t>(10 * i);
    p.g = 200;
    p.b = 7;
    p.normal_x = 0;
    p.normal_y = 0;
    p.normal_z = 1;
    p.curvature = 0.01f;
    c.push_back(p);
  }
  return c;
}

void expect_points(const std::vector<Eigen::Vector3d>& got, int n = kPoints) {
  ASSERT_EQ(got.size(), static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    EXPECT_LT((got[i] - expected_point(i)).norm(), 1e-6) << "point " << i;
}

// The InputError message of read_point_cloud(path), or "" when it reads.
std::string read_error(const std::string& path) {
  try {
    read_point_cloud(path);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

// A little-endian (or big-endian) binary body: values appended in their PLY types.
class Body {
 public:
  explicit Body(bool big_endian = false) : big_(big_endian) {}
  template <class T>
  Body& put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    if (big_) std::reverse(b, b + sizeof(T));
    bytes_.append(b, sizeof(T));
    return *this;
  }
  const std::string& bytes() const { return bytes_; }

 private:
  bool big_;
  std::string bytes_;
};

std::string write_file(const std::string& name, const std::string& bytes) {
  const std::string path = (temp_dir() / name).string();
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

TEST(PointCloudFiles, PclPlyBinaryAndAscii) {
  const auto cloud = colored_cloud();
  const std::string bin = (temp_dir() / "pcl_binary.ply").string();
  const std::string asc = (temp_dir() / "pcl_ascii.ply").string();
  ASSERT_EQ(pcl::io::savePLYFileBinary(bin, cloud), 0);
  ASSERT_EQ(pcl::io::savePLYFileASCII(asc, cloud), 0);
  expect_points(read_point_cloud(bin));
  expect_points(read_point_cloud(asc));
}

TEST(PointCloudFiles, PclPcdAsciiBinaryAndCompressed) {
  const auto cloud = colored_cloud();  // rgb packed in a float, padding fields, normals
  const fs::path d = temp_dir();
  ASSERT_EQ(pcl::io::savePCDFileASCII((d / "a.pcd").string(), cloud), 0);
  ASSERT_EQ(pcl::io::savePCDFileBinary((d / "b.pcd").string(), cloud), 0);
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed((d / "c.pcd").string(), cloud), 0);
  for (const char* name : {"a.pcd", "b.pcd", "c.pcd"}) {
    SCOPED_TRACE(name);
    expect_points(read_point_cloud((d / name).string()));
  }
}

TEST(PointCloudFiles, PclOrganizedCloudWithNanPoints) {
  pcl::PointCloud<pcl::PointXYZI> cloud(4, 3);  // width 4, height 3: organized
  const float nan = std::numeric_limits<float>::quiet_NaN();
  int next = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    auto& p = cloud[i];
    if (i % 3 == 1) {
      p.x = p.y = p.z = nan;  // no return
    } else {
      const Eigen::Vector3d e = expected_point(next++);
      p.x = static_cast<float>(e.x());
      p.y = static_cast<float>(e.y());
      p.z = static_cast<float>(e.z());
    }
    p.intensity = static_cast<float>(i);
  }
  cloud.is_dense = false;
  const fs::path d = temp_dir();
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed((d / "organized.pcd").string(), cloud), 0);
  ASSERT_EQ(pcl::io::savePCDFileASCII((d / "organized_ascii.pcd").string(), cloud), 0);
  expect_points(read_point_cloud((d / "organized.pcd").string()), next);
  expect_points(read_point_cloud((d / "organized_ascii.pcd").string()), next);
}

// PCL writes whatever fields a PCLPointCloud2 holds: here x y z as float64.
TEST(PointCloudFiles, PcdWithDoubleCoordinates) {
  pcl::PCLPointCloud2 blob;
  blob.width = kPoints;
  blob.height = 1;
  blob.point_step = 24;
  blob.row_step = 24 * kPoints;
  for (int k = 0; k < 3; ++k) {
    pcl::PCLPointField f;
    f.name = std::string(1, "xyz"[k]);
    f.offset = 8 * k;
    f.datatype = pcl::PCLPointField::FLOAT64;
    f.count = 1;
    blob.fields.push_back(f);
  }
  Body body;
  for (int i = 0; i < kPoints; ++i)
    body.put(expected_point(i).x()).put(expected_point(i).y()).put(expected_point(i).z());
  blob.data.assign(body.bytes().begin(), body.bytes().end());
  const std::string path = (temp_dir() / "double.pcd").string();
  ASSERT_EQ(pcl::io::savePCDFile(path, blob, Eigen::Vector4f::Zero(),
                                 Eigen::Quaternionf::Identity(), true),
            0);
  expect_points(read_point_cloud(path));
}

// Open3D's point cloud PLY: double x y z and normals, uchar colours.
std::string open3d_header(const char* format) {
  return std::string("ply\nformat ") + format + " 1.0\ncomment Created by Open3D\nelement vertex " +
         std::to_string(kPoints) +
         "\nproperty double x\nproperty double y\nproperty double z\nproperty double nx\n"
         "property double ny\nproperty double nz\nproperty uchar red\nproperty uchar green\n"
         "property uchar blue\nend_header\n";
}

TEST(PointCloudFiles, Open3dShapedPly) {
  Body body;
  std::string ascii;
  for (int i = 0; i < kPoints; ++i) {
    const Eigen::Vector3d e = expected_point(i);
    body.put(e.x()).put(e.y()).put(e.z()).put(0.0).put(0.0).put(1.0);
    body.put<std::uint8_t>(255).put<std::uint8_t>(128).put<std::uint8_t>(0);
    ascii += std::to_string(e.x()) + " " + std::to_string(e.y()) + " " + std::to_string(e.z()) +
             " 0 0 1 255 128 0\n";
  }
  expect_points(read_point_cloud(
      write_file("o3d_bin.ply", open3d_header("binary_little_endian") + body.bytes())));
  expect_points(read_point_cloud(write_file("o3d_ascii.ply", open3d_header("ascii") + ascii)));
}

// MeshLab's mesh PLY (VCG): float vertices with colour and alpha, then a face element
// with a list property; sized type names as some writers use them.
std::string mesh_header(const char* format, const char* float_name, const char* uchar_name) {
  return std::string("ply\nformat ") + format + " 1.0\ncomment VCGLIB generated\nelement vertex " +
         std::to_string(kPoints) + "\nproperty " + float_name + " x\nproperty " + float_name +
         " y\nproperty " + float_name + " z\nproperty " + uchar_name + " red\nproperty " +
         uchar_name + " green\nproperty " + uchar_name + " blue\nproperty " + uchar_name +
         " alpha\nelement face 2\nproperty list " + uchar_name +
         " int vertex_indices\nend_header\n";
}

TEST(PointCloudFiles, MeshLabShapedPlyWithFaces) {
  for (const auto& [f, u] : {std::pair{"float", "uchar"}, std::pair{"float32", "uint8"}}) {
    SCOPED_TRACE(f);
    Body body;
    std::string ascii;
    for (int i = 0; i < kPoints; ++i) {
      const Eigen::Vector3d e = expected_point(i);
      body.put(static_cast<float>(e.x())).put(static_cast<float>(e.y()));
      body.put(static_cast<float>(e.z())).put<std::uint32_t>(0xff00ff80u);  // r g b a bytes
      ascii += std::to_string(e.x()) + " " + std::to_string(e.y()) + " " + std::to_string(e.z()) +
               " 128 255 0 255\n";
    }
    for (int t = 0; t < 2; ++t)
      body.put<std::uint8_t>(3).put<std::int32_t>(t).put<std::int32_t>(t + 1).put<std::int32_t>(t +
                                                                                                2);
    ascii += "3 0 1 2\n3 1 2 3\n";
    expect_points(read_point_cloud(
        write_file("mesh_bin.ply", mesh_header("binary_little_endian", f, u) + body.bytes())));
    expect_points(
        read_point_cloud(write_file("mesh_ascii.ply", mesh_header("ascii", f, u) + ascii)));
  }
}

// CloudCompare: obj_info and comment lines, a scalar field; here saved with CRLF line ends.
TEST(PointCloudFiles, CloudCompareShapedPlyWithCrlfHeader) {
  std::string header =
      "ply\r\nformat binary_little_endian 1.0\r\ncomment Author: CloudCompare (TELECOM "
      "PARISTECH/EDF R&D)\r\nobj_info Generated by CloudCompare!\r\nelement vertex " +
      std::to_string(kPoints) +
      "\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\nproperty uchar red\r\n"
      "property uchar green\r\nproperty uchar blue\r\nproperty float scalar_Intensity\r\n"
      "end_header\r\n";
  Body body;
  for (int i = 0; i < kPoints; ++i) {
    const Eigen::Vector3d e = expected_point(i);
    body.put(static_cast<float>(e.x())).put(static_cast<float>(e.y()));
    body.put(static_cast<float>(e.z())).put<std::uint8_t>(1).put<std::uint8_t>(2);
    body.put<std::uint8_t>(3).put(0.5f * i);
  }
  expect_points(read_point_cloud(write_file("cc.ply", header + body.bytes())));
}

TEST(PointCloudFiles, BigEndianPly) {
  Body body(true);
  for (int i = 0; i < kPoints; ++i) {
    const Eigen::Vector3d e = expected_point(i);
    body.put(static_cast<float>(e.x())).put(static_cast<float>(e.y()));
    body.put(static_cast<float>(e.z()));
  }
  const std::string header = "ply\nformat binary_big_endian 1.0\nelement vertex " +
                             std::to_string(kPoints) +
                             "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  expect_points(read_point_cloud(write_file("big.ply", header + body.bytes())));
}

TEST(PointCloudFiles, BadFilesNameTheFileAndTheProblem) {
  const std::string vertex3 = "ply\nformat binary_little_endian 1.0\nelement vertex 3\n";
  const std::string xyz = "property float x\nproperty float y\nproperty float z\nend_header\n";
  const std::string ascii2 = "ply\nformat ascii 1.0\nelement vertex 2\n" + xyz;
  const std::string pcd =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
      "COUNT 1 1 1\nWIDTH 4\nHEIGHT 1\nPOINTS 4\nDATA ";
  struct Case {
    std::string extension, bytes, expect;
  };
  int n = 0;
  for (const Case& c : std::vector<Case>{
           {".ply", vertex3 + xyz + std::string(20, '\0'),
            "truncated: element 'vertex' has 3 rows, the data end in row 1"},
           {".ply", vertex3 + "propety float x\n" + xyz,
            "header line 4: unknown keyword 'propety'"},
           {".ply",
            vertex3 + "property float x\nproperty float y\nend_header\n" + std::string(24, '\0'),
            "the vertex element has no 'z' property"},
           {".ply", "solid cube\nfacet normal 0 0 1\n", "not a PLY file"},
           {".ply", ascii2 + "1 2 3\n4 abc 6\n",
            "element 'vertex' row 1, property 'y': cannot parse 'abc'"},
           {".ply",
            "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\n"
            "element vertex 1\n" +
                xyz + "2.5 0 1 2\n1 2 3\n",
            "element 'face' row 0, property 'vertex_indices': bad list count '2.5'"},
           {".ply",
            "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\n"
            "end_header\n3 0 1 2\n",
            "no 'vertex' element (elements: face)"},
           {".pcd",
            "# .PCD v0.7\nVERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\n"
            "HEIGHT 1\nPOINTS 1\nDATA ascii\n1 2\n",
            "no 'z' field (fields: x y)"},
           {".pcd", pcd + "binary\n" + std::string(20, '\0'),
            "truncated: binary data of 4 points need 48 bytes after the header, the file has 20"},
           {".pcd",
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\n"
            "HEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n",
            "malformed PCD header"},
           {".pcd", "VERSION 0.7\nFIELDS x y z\nDATA sideways\n", "the header declares no points"},
       }) {
    const std::string path = write_file("bad" + std::to_string(n++) + c.extension, c.bytes);
    SCOPED_TRACE(path);
    const std::string msg = read_error(path);
    EXPECT_THAT(msg, HasSubstr(path + ": "));
    EXPECT_THAT(msg, HasSubstr(c.expect));
  }
}

}  // namespace
}  // namespace rmgs::loop
