#include "mapping/sky_shell.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <utility>

#include "core/config_node.hpp"
#include "core/error.hpp"

namespace rmgs::mapping {
namespace {

constexpr double kC0 = 0.28209479177387814;  // SH DC basis: colour = C0 sh + 0.5
constexpr int kW = 40, kH = 32;

CameraIntrinsics intrinsics() {
  return {20.0, 22.0, 19.5, 15.5};
}

core::SE3 pose() {
  return core::SE3(core::SO3::exp(Eigen::Vector3d(0.2, -0.3, 0.4)), Eigen::Vector3d(1, -2, 0.5));
}

std::uint8_t red(int x, int y) {
  return std::uint8_t(5 * x + y);
}
std::uint8_t green(int, int y) {
  return std::uint8_t(200 - 3 * y);
}
std::uint8_t blue(int x, int y) {
  return std::uint8_t((x * y) % 256);
}

// A keyframe whose LiDAR returns cover rows [first_return_row, kH).
map::Keyframe keyframe(int first_return_row, const core::SE3& T = pose()) {
  map::Keyframe k;
  k.width = kW;
  k.height = kH;
  k.T_world_camera = T;
  k.T_world_imu = T;
  k.rgb.resize(3 * k.pixels());
  k.depth.assign(k.pixels(), 0.f);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const std::size_t i = std::size_t(y) * kW + x;
      k.rgb[3 * i] = red(x, y);
      k.rgb[3 * i + 1] = green(x, y);
      k.rgb[3 * i + 2] = blue(x, y);
      if (y >= first_return_row) k.depth[i] = 7.f;
    }
  return k;
}

SkyShellConfig config() {
  SkyShellConfig c;
  c.radius_m = 300.0;
  c.stride_px = 4;
  c.clear_radius_px = 2;
  c.opacity = 0.8;
  c.size_factor = 0.5;
  return c;
}

TEST(SkyShell, GaussiansOnTheShellAlongTheRaysOfTheSkyPixels) {
  const SkyShellConfig c = config();
  const CameraIntrinsics in = intrinsics();
  const map::Keyframe k = keyframe(16);
  ProximityIndex shell(sky_spacing_m(c, in));
  const map::Gaussians g = sky_gaussians(k, in, c, 0, shell);

  // Samples at x, y = 2, 6, 10, ...; returns from row 16, cleared within 2 rows: rows 14 and
  // below are near a return, so the sky samples are rows 2, 6, 10 × 10 columns.
  std::set<std::pair<int, int>> expected;
  for (int y = 2; y < 14; y += 4)
    for (int x = 2; x < kW; x += 4)
      expected.insert({x, y});
  ASSERT_EQ(g.size(), expected.size());
  EXPECT_EQ(shell.size(), g.size());

  const core::SE3 T_cw = k.T_world_camera.inverse();
  const double f = 0.5 * (in.fx + in.fy);
  const float log_s = float(std::log(c.size_factor * c.radius_m * c.stride_px / f));
  const float logit = float(std::log(c.opacity / (1 - c.opacity)));
  std::set<std::pair<int, int>> seen;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const Eigen::Vector3d p = g.means[i].cast<double>();
    EXPECT_NEAR((p - k.T_world_camera.translation()).norm(), c.radius_m, 1e-3);
    const Eigen::Vector3d pc = T_cw * p;
    ASSERT_GT(pc.z(), 0);
    const double u = in.fx * pc.x() / pc.z() + in.cx, v = in.fy * pc.y() / pc.z() + in.cy;
    const int x = int(std::lround(u)), y = int(std::lround(v));
    EXPECT_NEAR(u, x, 1e-3);
    EXPECT_NEAR(v, y, 1e-3);
    EXPECT_TRUE(expected.count({x, y})) << "pixel " << x << "," << y;
    seen.insert({x, y});
    EXPECT_NEAR(g.sh[3 * i], (red(x, y) / 255.0 - 0.5) / kC0, 1e-5);
    EXPECT_NEAR(g.sh[3 * i + 1], (green(x, y) / 255.0 - 0.5) / kC0, 1e-5);
    EXPECT_NEAR(g.sh[3 * i + 2], (blue(x, y) / 255.0 - 0.5) / kC0, 1e-5);
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(g.log_scales[i][a], log_s, 1e-5);
    EXPECT_NEAR(g.opacity_logits[i], logit, 1e-5);
    EXPECT_EQ(g.rotations[i], Eigen::Vector4f(1, 0, 0, 0));
  }
  EXPECT_EQ(seen, expected) << "one Gaussian per sky sample";
}

TEST(SkyShell, CountIsAboutPixelsOverStrideSquaredWithoutReturns) {
  SkyShellConfig c = config();
  c.stride_px = 2;
  const CameraIntrinsics in = intrinsics();
  ProximityIndex shell(sky_spacing_m(c, in));
  const map::Gaussians g = sky_gaussians(keyframe(kH), in, c, 0, shell);  // no return at all
  EXPECT_EQ(g.size(), std::size_t(kW / 2) * (kH / 2));
}

TEST(SkyShell, ARepeatedViewAddsNoneAndAMovedOneOnlyTheNewSky) {
  const SkyShellConfig c = config();
  const CameraIntrinsics in = intrinsics();
  ProximityIndex shell(sky_spacing_m(c, in));
  const std::size_t first = sky_gaussians(keyframe(16), in, c, 0, shell).size();
  ASSERT_GT(first, 0u);
  EXPECT_EQ(sky_gaussians(keyframe(16), in, c, 0, shell).size(), 0u);
  // A camera 0.2 m away sees the same directions (the shell is 300 m out): still none.
  const core::SE3 moved = pose() * core::SE3(core::SO3(), Eigen::Vector3d(0.2, 0, 0));
  EXPECT_EQ(sky_gaussians(keyframe(16, moved), in, c, 0, shell).size(), 0u);
  // With returns only from row 24, rows 14 and 18 become sky (row 22 is cleared). Row 14 lies
  // one stride from the shell's row 10, closer than the spacing (the chord of one stride is
  // a little shorter), so it counts as covered; row 18 is new: 10 more.
  EXPECT_EQ(sky_gaussians(keyframe(24), in, c, 0, shell).size(), 10u);
  EXPECT_EQ(shell.size(), first + 10u);
}

TEST(SkyShell, NoDepthOrDisabledGivesNone) {
  SkyShellConfig c = config();
  const CameraIntrinsics in = intrinsics();
  ProximityIndex shell(sky_spacing_m(c, in));
  map::Keyframe k = keyframe(16);
  k.depth.clear();
  EXPECT_EQ(sky_gaussians(k, in, c, 0, shell).size(), 0u);
  c.enabled = false;
  EXPECT_EQ(sky_gaussians(keyframe(16), in, c, 0, shell).size(), 0u);
  EXPECT_EQ(shell.size(), 0u);
}

TEST(SkyShell, HigherShDegreeKeepsTheRestZero) {
  const SkyShellConfig c = config();
  const CameraIntrinsics in = intrinsics();
  ProximityIndex shell(sky_spacing_m(c, in));
  const map::Gaussians g = sky_gaussians(keyframe(16), in, c, 2, shell);
  ASSERT_GT(g.size(), 0u);
  EXPECT_EQ(g.sh_degree, 2);
  g.check_consistent();
  for (std::size_t i = 0; i < g.size(); ++i)
    for (int k = 1; k < 9; ++k)
      for (int ch = 0; ch < 3; ++ch)
        EXPECT_EQ(g.sh_of(i)[3 * k + ch], 0.f);
}

TEST(SkyShell, SpacingIsRadiusTimesStrideOverFocal) {
  const SkyShellConfig c = config();
  EXPECT_DOUBLE_EQ(sky_spacing_m(c, intrinsics()), 300.0 * 4 / 21.0);
}

TEST(SkyShellConfig, ParsesAndRejectsWithTheKeyNamed) {
  const SkyShellConfig c = parse_sky_shell_config(core::ConfigNode::from_string(
      "enabled: false\nradius_m: 50\nstride_px: 8\nclear_radius_px: 0\nopacity: 0.5\n"
      "size_factor: 2\n",
      "t.yaml"));
  EXPECT_FALSE(c.enabled);
  EXPECT_DOUBLE_EQ(c.radius_m, 50);
  EXPECT_EQ(c.stride_px, 8);
  EXPECT_EQ(c.clear_radius_px, 0);
  EXPECT_DOUBLE_EQ(c.opacity, 0.5);
  EXPECT_DOUBLE_EQ(c.size_factor, 2);
  const auto rejects = [](const std::string& yaml, const std::string& key) {
    try {
      parse_sky_shell_config(core::ConfigNode::from_string(yaml, "t.yaml"));
      ADD_FAILURE() << yaml << " was accepted";
    } catch (const core::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  rejects("radius_m: 0.5\n", "radius_m");
  rejects("stride_px: 0\n", "stride_px");
  rejects("stride_px: 65\n", "stride_px");
  rejects("clear_radius_px: -1\n", "clear_radius_px");
  rejects("opacity: 1\n", "opacity");
  rejects("size_factor: 5\n", "size_factor");
  rejects("radius: 10\n", "radius");
  SkyShellConfig bad;
  bad.stride_px = 0;
  EXPECT_THROW(bad.check(), std::invalid_argument);
  bad = SkyShellConfig{};
  bad.opacity = 1.0;
  EXPECT_THROW(bad.check(), std::invalid_argument);
  EXPECT_NO_THROW(SkyShellConfig{}.check());
}

}  // namespace
}  // namespace rmgs::mapping
