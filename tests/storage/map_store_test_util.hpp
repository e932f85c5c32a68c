// Shared helpers for the map store tests: a per-test temporary folder, synthetic Gaussians,
// keyframes and edges, exact comparisons.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "map/gaussians.hpp"
#include "map/keyframe.hpp"
#include "storage/map_store.hpp"

namespace rmgs_store_test {

namespace fs = std::filesystem;
using rmgs::map::Gaussians;
using rmgs::map::Keyframe;
namespace core = rmgs::core;
namespace storage = rmgs::storage;

// A fresh folder per test, removed afterwards.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("rmgs_store_" + std::to_string(::getpid()) + "_" +
                                        info->test_suite_name() + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string db_path() const { return path("rmgs.db"); }

  fs::path dir_;
};

// Random values everywhere (distinct per field, so a permuted layout shows up).
inline Gaussians random_gaussians(int degree, std::size_t n, unsigned seed) {
  Gaussians g(degree);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<float> sh(g.sh_coeffs() * 3);
    for (float& v : sh)
      v = u(rng) * 0.5f;
    g.push_back({u(rng) * 20, u(rng) * 20, u(rng) * 3}, {u(rng) - 3, u(rng) - 3, u(rng) - 3},
                {1.0f + u(rng) * 0.5f, u(rng), u(rng), u(rng)}, u(rng) * 4, sh);
  }
  return g;
}

inline core::SE3 random_pose(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return core::SE3(core::SO3::from_wxyz(u(rng), u(rng), u(rng), u(rng)),
                   core::Vec3(u(rng) * 50, u(rng) * 50, u(rng) * 5));
}

// A smooth image (JPEG-friendly) with a little noise, depth with holes.
inline Keyframe make_keyframe(std::uint64_t id, std::uint64_t segment, int w = 40, int h = 30,
                              bool with_depth = true) {
  std::mt19937 rng(static_cast<unsigned>(1000 + id));
  Keyframe k;
  k.id = id;
  k.frame_id = 10 * id + 3;
  k.stamp = 1'700'000'000'000'000'000 + static_cast<core::TimeNs>(id) * 100'000'003;
  k.T_world_imu = random_pose(rng);
  k.T_world_camera = random_pose(rng);
  k.width = w;
  k.height = h;
  k.rgb.resize(3 * k.pixels());
  std::uniform_int_distribution<int> noise(-2, 2);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const int v = 30 + x * 150 / w + y * 40 / h + 20 * c + static_cast<int>(id % 8);
        k.rgb[(y * w + x) * 3 + c] = static_cast<std::uint8_t>(v + noise(rng));
      }
  if (with_depth) {
    std::uniform_real_distribution<float> d(0.5f, 80.f);
    k.depth.resize(k.pixels());
    for (std::size_t i = 0; i < k.depth.size(); ++i)
      k.depth[i] = i % 7 == 0 ? 0.f : d(rng);
  }
  k.segment_id = segment;
  k.is_loopframe = id % 4 == 0;
  k.held_out = !k.is_loopframe && id % 5 == 3;
  return k;
}

inline storage::SegmentRecord make_segment(std::uint64_t id, int degree, std::size_t n,
                                           unsigned seed) {
  storage::SegmentRecord s;
  s.id = id;
  s.gaussians = random_gaussians(degree, n, seed);
  s.opened_by = 4 * id;
  if (id % 2 == 0) s.closed_by = 4 * id + 4;
  s.intrinsics = storage::Pinhole{300.5, 301.25, 20.0, 15.5};
  return s;
}

inline storage::PoseGraphEdge make_edge(std::uint64_t from, std::uint64_t to,
                                        storage::EdgeKind kind) {
  std::mt19937 rng(static_cast<unsigned>(from * 31 + to));
  storage::PoseGraphEdge e;
  e.from = from;
  e.to = to;
  e.kind = kind;
  e.T_from_to = random_pose(rng);
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c)
      e.information(r, c) = r * 10 + c + 0.125;
  return e;
}

// Bit-exact equality of two Gaussian sets.
inline ::testing::AssertionResult same_gaussians(const Gaussians& a, const Gaussians& b) {
  if (a.sh_degree != b.sh_degree)
    return ::testing::AssertionFailure() << "degree " << a.sh_degree << " vs " << b.sh_degree;
  if (a.size() != b.size())
    return ::testing::AssertionFailure() << "count " << a.size() << " vs " << b.size();
  const auto eq = [](const void* x, const void* y, std::size_t bytes) {
    return bytes == 0 || std::memcmp(x, y, bytes) == 0;
  };
  const std::size_t n = a.size();
  if (n == 0) return ::testing::AssertionSuccess();
  if (!eq(a.means.data(), b.means.data(), n * 12)) return ::testing::AssertionFailure() << "means";
  if (!eq(a.log_scales.data(), b.log_scales.data(), n * 12))
    return ::testing::AssertionFailure() << "log_scales";
  if (!eq(a.rotations.data(), b.rotations.data(), n * 16))
    return ::testing::AssertionFailure() << "rotations";
  if (!eq(a.opacity_logits.data(), b.opacity_logits.data(), n * 4))
    return ::testing::AssertionFailure() << "opacity";
  if (a.sh.size() != b.sh.size() || !eq(a.sh.data(), b.sh.data(), a.sh.size() * 4))
    return ::testing::AssertionFailure() << "sh";
  return ::testing::AssertionSuccess();
}

inline void expect_same_pose(const core::SE3& a, const core::SE3& b, const std::string& what) {
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(a.translation()[i], b.translation()[i]) << what;
  const auto qa = a.rotation().wxyz(), qb = b.rotation().wxyz();
  // Bit-exact but for ~1 in 30000 rotations, off by 1 ulp (see detail::stored_wxyz).
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(qa[i], qb[i], 4e-16) << what;
}

}  // namespace rmgs_store_test
