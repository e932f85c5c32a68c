// INRIA 3DGS PLY import/export: the real Mip-Splatting donut, synthetic round trips at every
// SH degree (checking the channel-major f_rest_* order byte by byte), double, extra and
// ascii properties. Bad files: test_gaussian_ply_errors.cpp.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "gaussian_ply_test_util.hpp"
#include "storage/gaussian_ply.hpp"

using namespace rmgs_ply_test;
using rmgs::core::InputError;
using namespace rmgs::storage;

namespace {

// A float32 binary PLY as the test sees it, parsed independently of the library.
struct RawPly {
  std::vector<std::string> header_lines;
  std::vector<std::string> props;
  std::size_t count = 0;
  std::vector<float> body;
  float at(std::size_t i, const std::string& name) const {
    for (std::size_t p = 0; p < props.size(); ++p)
      if (props[p] == name) return body[i * props.size() + p];
    ADD_FAILURE() << "no property " << name;
    return 0;
  }
};

RawPly parse_raw(const std::string& path) {
  const std::string bytes = slurp(path);
  const std::size_t end = bytes.find("end_header\n");
  EXPECT_NE(end, std::string::npos);
  RawPly r;
  std::istringstream hs(bytes.substr(0, end + 10));
  for (std::string line; std::getline(hs, line);) {
    r.header_lines.push_back(line);
    std::istringstream ls(line);
    std::string kw, a, b;
    ls >> kw >> a >> b;
    if (kw == "element") r.count = std::stoul(b);
    if (kw == "property") {
      EXPECT_EQ(a, "float") << line;
      r.props.push_back(b);
    }
  }
  const std::size_t body = end + 11;
  EXPECT_EQ(bytes.size() - body, r.count * r.props.size() * sizeof(float));
  r.body.resize((bytes.size() - body) / sizeof(float));
  std::memcpy(r.body.data(), bytes.data() + body, r.body.size() * sizeof(float));
  return r;
}

// The INRIA order, typed out independently of the library.
std::vector<std::string> inria_props(int degree) {
  std::vector<std::string> p = {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"};
  for (int j = 0; j < 3 * ((degree + 1) * (degree + 1) - 1); ++j)
    p.push_back("f_rest_" + std::to_string(j));
  p.insert(p.end(), kProps0.begin() + 6, kProps0.end());
  return p;
}

void expect_bit_identical(const Gaussians& a, const Gaussians& b) {
  ASSERT_EQ(a.sh_degree, b.sh_degree);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.sh.size(), b.sh.size());
  const auto same = [](const auto& x, const auto& y) {  // bitwise, so NaN payloads and -0 count
    return x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0;
  };
  EXPECT_TRUE(same(a.means, b.means) && same(a.log_scales, b.log_scales) &&
              same(a.rotations, b.rotations) && same(a.opacity_logits, b.opacity_logits) &&
              same(a.sh, b.sh));
}

TEST_F(GaussianPly, DonutLoads) {
  if (!fs::exists(kDonut)) GTEST_SKIP() << "test data absent: " << kDonut;
  const auto t0 = std::chrono::steady_clock::now();
  const Gaussians g = read_gaussian_ply(kDonut);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("donut_3dgs.ply: %zu Gaussians read in %.1f ms\n", g.size(), ms);
  ASSERT_EQ(g.size(), 45624u);
  EXPECT_EQ(g.sh_degree, 0);
  EXPECT_NO_THROW(g.check_consistent());
  Eigen::Vector3f lo = g.means[0], hi = g.means[0];
  for (std::size_t i = 0; i < g.size(); ++i) {
    ASSERT_TRUE(g.means[i].allFinite()) << i;
    lo = lo.cwiseMin(g.means[i]);
    hi = hi.cwiseMax(g.means[i]);
    for (int c = 0; c < 3; ++c) {
      const float s = std::exp(g.log_scales[i][c]);
      ASSERT_GT(s, 1e-6f) << i;
      ASSERT_LT(s, 10.0f) << i;
      ASSERT_TRUE(std::isfinite(g.sh_of(i)[c])) << i;
    }
    ASSERT_TRUE(std::isfinite(g.opacity_logits[i])) << i;
    ASSERT_GT(g.rotations[i].norm(), 0.0f) << i;
  }
  const Eigen::Vector3f extent = hi - lo;
  std::printf("donut bounding box: [%g %g %g] .. [%g %g %g]\n", lo.x(), lo.y(), lo.z(), hi.x(),
              hi.y(), hi.z());
  EXPECT_GT(extent.minCoeff(), 1e-3f);
  EXPECT_LT(extent.maxCoeff(), 1000.0f);

  const PlyInfo info = inspect_gaussian_ply(kDonut);
  EXPECT_EQ(info.count, 45624u);
  EXPECT_EQ(info.sh_degree, 0);
  EXPECT_EQ(info.format, "binary_little_endian");
  EXPECT_EQ(info.properties, kProps0);
}

TEST_F(GaussianPly, DonutExportIsInriaAndBitIdentical) {
  if (!fs::exists(kDonut)) GTEST_SKIP() << "test data absent: " << kDonut;
  const Gaussians g = read_gaussian_ply(kDonut);
  const std::string out = file("donut_out.ply");
  write_gaussian_ply(out, g);
  expect_bit_identical(g, read_gaussian_ply(out));

  const RawPly raw = parse_raw(out);
  ASSERT_GE(raw.header_lines.size(), 3u);
  EXPECT_EQ(raw.header_lines[0], "ply");
  EXPECT_EQ(raw.header_lines[1], "format binary_little_endian 1.0");
  EXPECT_EQ(raw.header_lines[2], "element vertex 45624");
  EXPECT_EQ(raw.header_lines.back(), "end_header");
  EXPECT_EQ(raw.props, inria_props(0));
  EXPECT_EQ(raw.count, 45624u);
  for (std::size_t i = 0; i < g.size(); i += 997) {
    EXPECT_EQ(raw.at(i, "nx"), 0.0f);
    EXPECT_EQ(raw.at(i, "y"), g.means[i].y());
    EXPECT_EQ(raw.at(i, "rot_0"), g.rotations[i][0]);  // w first
    EXPECT_EQ(raw.at(i, "opacity"), g.opacity_logits[i]);
  }
  // Atomic write: no temporary left beside the output.
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir_))
    files += e.is_regular_file();
  EXPECT_EQ(files, 1u);
}

class GaussianPlyDegree : public GaussianPly, public ::testing::WithParamInterface<int> {};

TEST_P(GaussianPlyDegree, RoundTripChannelMajorRest) {
  const int degree = GetParam();
  const Gaussians g = synthetic(degree, 37, degree + 7);
  const std::string out = file("deg.ply");
  write_gaussian_ply(out, g);

  const RawPly raw = parse_raw(out);
  EXPECT_EQ(raw.props, inria_props(degree));
  const std::size_t k = g.sh_coeffs();
  for (std::size_t i = 0; i < g.size(); ++i) {
    for (std::size_t c = 0; c < 3; ++c) {
      EXPECT_EQ(raw.at(i, "f_dc_" + std::to_string(c)), g.sh[(i * k + 0) * 3 + c]);
      for (std::size_t j = 1; j < k; ++j)
        EXPECT_EQ(raw.at(i, "f_rest_" + std::to_string(c * (k - 1) + (j - 1))),
                  g.sh[(i * k + j) * 3 + c])
            << "vertex " << i << " channel " << c << " coefficient " << j;
    }
    EXPECT_EQ(raw.at(i, "scale_2"), g.log_scales[i].z());
    EXPECT_EQ(raw.at(i, "rot_3"), g.rotations[i][3]);
  }
  const Gaussians back = read_gaussian_ply(out);
  expect_bit_identical(g, back);
  const PlyInfo info = inspect_gaussian_ply(out);
  EXPECT_EQ(info.sh_degree, degree);
  EXPECT_EQ(info.count, 37u);
  EXPECT_EQ(info.properties, inria_props(degree));
}

INSTANTIATE_TEST_SUITE_P(Degrees, GaussianPlyDegree, ::testing::Values(0, 1, 2, 3));

TEST_F(GaussianPly, EmptyRoundTripAndOverwrite) {
  const std::string out = file("empty.ply");
  spit(out, "old contents");
  write_gaussian_ply(out, Gaussians(2));
  const Gaussians back = read_gaussian_ply(out);
  EXPECT_EQ(back.size(), 0u);
  EXPECT_EQ(back.sh_degree, 2);
}

TEST_F(GaussianPly, DoublesAndUnknownPropertiesAreRead) {
  // Gaussian properties as double, an extra uchar and an extra int between them, no normals.
  std::string h =
      "ply\nformat binary_little_endian 1.0\ncomment made by a test\n"
      "element vertex 2\n";
  std::string body;
  for (int i = 0; i < 2; ++i) {
    for (std::size_t p = 0; p < kRow0.size(); ++p) {
      const double d = kRow0[p] + i;
      body.append(reinterpret_cast<const char*>(&d), 8);
      if (p == 2) body.push_back(static_cast<char>(7));  // the uchar
      if (p == 9) body.append("\x01\x02\x03\x04", 4);    // the int
    }
  }
  for (std::size_t p = 0; p < kRow0.size(); ++p) {
    h += "property double " + kProps0[p] + "\n";
    if (p == 2) h += "property uchar filter_3D\n";
    if (p == 9) h += "property int flags\n";
  }
  h += "end_header\n";
  const std::string path = file("doubles.ply");
  spit(path, h + body);
  const Gaussians g = read_gaussian_ply(path);
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g.means[1], Eigen::Vector3f(2, 3, 4));
  EXPECT_EQ(g.sh_of(1)[2], static_cast<float>(double{0.3f} + 1));
  EXPECT_EQ(g.log_scales[0], Eigen::Vector3f(-4, -4.5f, -5));
  EXPECT_EQ(g.rotations[1], Eigen::Vector4f(2, 1, 1, 1));
  EXPECT_EQ(g.opacity_logits[0], -1.0f);
}

TEST_F(GaussianPly, AsciiIsRead) {
  const std::string path = file("ascii.ply");
  std::string body =
      "1 2 3 0.1 0.2 0.3 -1 -4 -4.5 -5 1 0 0 0 9\n"
      "4 5 6 0.4 0.5 0.6 2 -3 -3 -3 0 0 0 1 9\r\n"
      "3 0 1 2\n";  // a face
  std::vector<std::string> props = kProps0;
  props.push_back("extra");
  std::string text = ply("ascii", props, 2, "");
  text.insert(text.find("end_header"), "element face 1\nproperty list uchar int vertex_indices\n");
  spit(path, text + body);
  const Gaussians g = read_gaussian_ply(path);
  ASSERT_EQ(g.size(), 2u);
  EXPECT_EQ(g.means[1], Eigen::Vector3f(4, 5, 6));
  EXPECT_EQ(g.sh_of(0)[1], 0.2f);
  EXPECT_EQ(g.opacity_logits[1], 2.0f);
  EXPECT_EQ(g.rotations[1], Eigen::Vector4f(0, 0, 0, 1));
  EXPECT_EQ(inspect_gaussian_ply(path).format, "ascii");

  spit(path, ply("ascii", kProps0, 2, "1 2 3 0.1 0.2 0.3 -1 -4 -4.5 -5 1 0 0 0\n4 5\n"));
  expect_read_error(path, {"expected 2 vertices", "ends at vertex 1"});
  spit(path, ply("ascii", kProps0, 1, "1 2 3 0.1 0.2 0.3 nan -4 -4.5 -5 1 0 0 0\n"));
  expect_read_error(path, {"vertex 0", "opacity", "not finite"});
  spit(path, ply("ascii", kProps0, 1, "1 2 3 0.1 0.2 0.3 x -4 -4.5 -5 1 0 0 0\n"));
  expect_read_error(path, {"opacity", "cannot parse 'x'"});
}

// Timing on a synthetic 1M-Gaussian degree-3 map (~260 MB on disk). Not run by default:
//   test_storage --gtest_also_run_disabled_tests --gtest_filter='*Million*'
TEST_F(GaussianPly, DISABLED_MillionDegree3Timing) {
  const Gaussians g = synthetic(3, 1000000);
  const std::string out = file("million.ply");
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  write_gaussian_ply(out, g);
  const auto t1 = clock::now();
  const Gaussians back = read_gaussian_ply(out);
  const auto t2 = clock::now();
  const auto ms = [](auto d) { return std::chrono::duration<double, std::milli>(d).count(); };
  std::printf("1M degree-3 (%.0f MB): write %.0f ms, read %.0f ms\n", fs::file_size(out) / 1e6,
              ms(t1 - t0), ms(t2 - t1));
  expect_bit_identical(g, back);
}

}  // namespace
