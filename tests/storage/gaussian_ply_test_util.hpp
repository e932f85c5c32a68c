// Shared helpers for the Gaussian PLY tests: files in a per-test temporary folder, a PLY
// builder for hand-made (good and bad) files, synthetic Gaussians.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "storage/gaussian_ply.hpp"

namespace rmgs_ply_test {

namespace fs = std::filesystem;
using rmgs::map::Gaussians;

inline const std::string kDonut = std::string(RMGS_SHARED_DATA) + "/real/splat_ply/donut_3dgs.ply";

// Degree-0 properties without normals (as Mip-Splatting writes them) and one valid row.
inline const std::vector<std::string> kProps0 = {
    "x",       "y",       "z",       "f_dc_0", "f_dc_1", "f_dc_2", "opacity",
    "scale_0", "scale_1", "scale_2", "rot_0",  "rot_1",  "rot_2",  "rot_3"};
inline const std::vector<float> kRow0 = {1, 2, 3, 0.1f, 0.2f, 0.3f, -1, -4, -4.5f, -5, 1, 0, 0, 0};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void spit(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Distinct values everywhere, so any permutation of the SH layout shows up.
inline Gaussians synthetic(int degree, std::size_t n, unsigned seed = 1) {
  Gaussians g(degree);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<float> sh(g.sh_coeffs() * 3);
    for (std::size_t j = 0; j < sh.size(); ++j)
      sh[j] = static_cast<float>(i) + 0.001f * static_cast<float>(j);
    g.push_back({u(rng) * 5, u(rng) * 5, u(rng)}, {u(rng) - 3, u(rng) - 3, u(rng) - 3},
                {1.0f + u(rng) * 0.5f, u(rng), u(rng), u(rng)}, u(rng) * 4, sh);
  }
  return g;
}

// Builds a PLY file: header lines (after "ply") then a body given as raw bytes.
inline std::string ply(const std::string& format, const std::vector<std::string>& props,
                       std::size_t count, const std::string& body,
                       const std::string& prop_type = "float") {
  std::string h = "ply\nformat " + format + " 1.0\nelement vertex " + std::to_string(count) + "\n";
  for (const auto& p : props)
    h += "property " + prop_type + " " + p + "\n";
  return h + "end_header\n" + body;
}

inline std::string floats(const std::vector<float>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
}

class GaussianPly : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = info->name();
    for (char& c : name)
      if (c == '/') c = '_';  // parameterized names hold a '/'
    dir_ = fs::temp_directory_path() / ("rmgs_ply_" + name + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }

  // Expects read_gaussian_ply to throw InputError whose message holds every piece.
  void expect_read_error(const std::string& path, const std::vector<std::string>& pieces) {
    try {
      rmgs::storage::read_gaussian_ply(path);
      ADD_FAILURE() << "no error for " << path;
    } catch (const rmgs::core::InputError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      for (const auto& p : pieces)
        EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' not in: " << msg;
    }
  }

  fs::path dir_;
};

}  // namespace rmgs_ply_test
