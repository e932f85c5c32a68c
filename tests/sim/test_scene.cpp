#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <set>

#include "sim/ray_caster.hpp"
#include "sim/scene.hpp"

namespace rmgs::sim {
namespace {

CampusLayout test_layout(std::uint64_t seed) {
  CampusLayout layout;
  layout.road_centerline = rounded_rectangle_centerline(180.0, 120.0, 25.0, 2.0);
  layout.seed = seed;
  return layout;
}

TEST(Scene, AddBoxIsClosedAndCounterClockwise) {
  Scene scene;
  scene.add_material(Material{});
  scene.add_box({1.0, 2.0, 0.5}, {2.0, 4.0, 3.0}, 0.3, 0);
  ASSERT_EQ(scene.triangle_count(), 12u);
  ASSERT_EQ(scene.uvs.size(), scene.vertices.size());
  // Every face normal (from the CCW winding) points away from the box centre.
  const Eigen::Vector3f centre(1.0f, 2.0f, 2.0f);
  for (const auto& t : scene.triangles) {
    const Eigen::Vector3f a = scene.vertices[t[0]], b = scene.vertices[t[1]],
                          c = scene.vertices[t[2]];
    const Eigen::Vector3f n = (b - a).cross(c - a);
    EXPECT_GT(n.dot((a + b + c) / 3.0f - centre), 0.0f);
  }
}

TEST(Scene, RoundedRectangleCenterline) {
  const auto pts = rounded_rectangle_centerline(100.0, 60.0, 10.0, 1.0);
  const RoadCenterline road(pts);
  const double expected = 2 * 80.0 + 2 * 40.0 + 2 * M_PI * 10.0;
  EXPECT_NEAR(road.length(), expected, 0.05);
  for (const auto& p : pts) {  // all points on the rounded rectangle's boundary
    EXPECT_LE(std::abs(p.x()), 50.0 + 1e-9);
    EXPECT_LE(std::abs(p.y()), 30.0 + 1e-9);
  }
  EXPECT_NEAR(road.distance({0.0, 0.0}), 30.0, 1e-9);
  const auto s = road.at(road.length() + 5.0);  // wraps
  EXPECT_NEAR(s.point.y(), -30.0, 1e-9);
  EXPECT_NEAR(s.tangent.x(), 1.0, 1e-9);
  EXPECT_NEAR(s.left.y(), 1.0, 1e-9);
}

TEST(Scene, BuildCampusRejectsBadLayouts) {
  CampusLayout layout;
  layout.road_centerline = {{0, 0}, {10, 0}};
  EXPECT_THROW(build_campus(layout), std::invalid_argument);
  layout = test_layout(1);
  layout.road_half_width = 0;
  EXPECT_THROW(build_campus(layout), std::invalid_argument);
}

TEST(Scene, BuildCampusIsDeterministic) {
  const Scene a = build_campus(test_layout(7));
  const Scene b = build_campus(test_layout(7));
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (std::size_t i = 0; i < a.vertices.size(); ++i)
    ASSERT_EQ(a.vertices[i], b.vertices[i]) << i;
  for (std::size_t i = 0; i < a.triangles.size(); ++i)
    ASSERT_EQ(a.triangles[i], b.triangles[i]);
  EXPECT_EQ(a.triangle_material, b.triangle_material);
  for (std::size_t i = 0; i < a.materials.size(); ++i) {
    EXPECT_EQ(a.materials[i].pattern_seed, b.materials[i].pattern_seed);
  }
  const Scene c = build_campus(test_layout(8));
  const bool same = c.vertices.size() == a.vertices.size() &&
                    std::equal(a.vertices.begin(), a.vertices.end(), c.vertices.begin());
  EXPECT_FALSE(same);
}

TEST(Scene, CampusHasAllKindsAndModestSize) {
  const Scene scene = build_campus(test_layout(3));
  EXPECT_LT(scene.triangle_count(), 500000u);
  EXPECT_GT(scene.triangle_count(), 5000u);
  std::set<SurfaceKind> kinds;
  for (const auto m : scene.triangle_material)
    kinds.insert(scene.materials[m].kind);
  EXPECT_EQ(kinds.size(), 6u);
  // Buildings are 6-20 m tall (rooftop units add at most 2.5 m).
  float top = 0;
  for (const auto& v : scene.vertices)
    top = std::max(top, v.z());
  EXPECT_LE(top, 22.5f + 1e-3f);
  EXPECT_GE(top, 6.0f);
}

// Nothing but the road surface lies within road_half_width of the centreline (the
// trajectory drives there at 0-2 m): every vertex above the kerb is clear of the corridor,
// and vertical rays over the whole corridor hit the road surface first.
class RoadCorridor : public ::testing::TestWithParam<double> {};

TEST_P(RoadCorridor, IsFree) {
  // Parameter: corner radius; 3 m is tighter than the road half-width (folding offsets).
  CampusLayout layout = test_layout(5);
  layout.road_centerline = rounded_rectangle_centerline(120.0, 80.0, GetParam(), 1.5);
  const Scene scene = build_campus(layout);
  const RoadCenterline road(layout.road_centerline);
  const double hw = layout.road_half_width;
  for (const auto& v : scene.vertices) {
    if (v.z() <= 0.13f) continue;  // ground, road and kerbs
    ASSERT_GE(road.distance(v.head<2>().cast<double>()), hw + 0.1) << v.transpose();
  }
  const RayCaster caster(scene);
  for (double s = 0; s < road.length(); s += 1.0) {
    const auto c = road.at(s);
    for (double l = -hw + 0.05; l <= hw - 0.05; l += (hw - 0.05) / 4) {
      const Eigen::Vector2d p = c.point + l * c.left;
      const Hit down =
          caster.cast({Eigen::Vector3f(p.x(), p.y(), 50.0f), -Eigen::Vector3f::UnitZ()});
      ASSERT_TRUE(down.valid);
      EXPECT_EQ(scene.materials[down.material].kind, SurfaceKind::kRoad) << "s=" << s << " l=" << l;
      EXPECT_NEAR(down.point.z(), kRoadSurfaceHeight, 1e-4);
      const Hit up = caster.cast({Eigen::Vector3f(p.x(), p.y(), 1.0f), Eigen::Vector3f::UnitZ()});
      EXPECT_FALSE(up.valid) << "overhead geometry at s=" << s;
    }
    // Horizontally at 1 m height, nothing within the half-width on either side.
    for (const double side : {1.0, -1.0}) {
      const Eigen::Vector2d d = side * c.left;
      const Hit h =
          caster.cast({Eigen::Vector3f(c.point.x(), c.point.y(), 1.0f),
                       Eigen::Vector3f(d.x(), d.y(), 0.0f), static_cast<float>(hw - 0.01)});
      EXPECT_FALSE(h.valid) << "s=" << s;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(CornerRadii, RoadCorridor, ::testing::Values(25.0, 8.0, 3.0));

// A 70 x 77 degree LiDAR on the road sees structures (not only ground) within 100 m.
TEST(Scene, LidarSeesStructuresAlongTheRoad) {
  const CampusLayout layout = test_layout(11);
  const Scene scene = build_campus(layout);
  const RayCaster caster(scene);
  const RoadCenterline road(layout.road_centerline);
  for (double s = 0; s < road.length(); s += 25.0) {
    const auto c = road.at(s);
    const Eigen::Vector3f o(c.point.x(), c.point.y(), 1.5f);
    const Eigen::Vector3f fwd(c.tangent.x(), c.tangent.y(), 0), left(c.left.x(), c.left.y(), 0);
    int structure = 0, total = 0;
    std::set<SurfaceKind> kinds;
    for (double az = -35; az <= 35; az += 2.5) {
      for (double el = -38.5; el <= 38.5; el += 2.5) {
        const double a = az * M_PI / 180, e = el * M_PI / 180;
        const Eigen::Vector3f d = (std::cos(e) * (std::cos(a) * fwd + std::sin(a) * left) +
                                   std::sin(e) * Eigen::Vector3f::UnitZ())
                                      .normalized();
        const Hit h = caster.cast({o, d, 100.0f});
        ++total;
        if (!h.valid) continue;
        const SurfaceKind k = scene.materials[h.material].kind;
        if (k != SurfaceKind::kGround && k != SurfaceKind::kRoad && h.point.z() > 0.13f) {
          ++structure;
          kinds.insert(k);
        }
      }
    }
    EXPECT_GT(structure, total / 20) << "s=" << s;
    EXPECT_GE(kinds.size(), 2u) << "s=" << s;
  }
}

}  // namespace
}  // namespace rmgs::sim
