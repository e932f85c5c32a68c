#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "sim/procedural_texture.hpp"
#include "sim/ray_caster.hpp"

namespace rmgs::sim {
namespace {

using Eigen::Vector3f;

Scene unit_box_scene() {
  Scene scene;
  scene.add_material(Material{});
  scene.add_box({0.0, 0.0, 0.0}, {2.0, 2.0, 2.0}, 0.0, 0);  // x, y in [-1, 1], z in [0, 2]
  return scene;
}

// Distance from p to triangle abc (closest point by region tests, Ericson 5.1.5).
float point_triangle_distance(const Vector3f& p, const Vector3f& a, const Vector3f& b,
                              const Vector3f& c) {
  const Eigen::Vector3d P = p.cast<double>(), A = a.cast<double>(), B = b.cast<double>(),
                        C = c.cast<double>();
  const Eigen::Vector3d ab = B - A, ac = C - A, ap = P - A;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return static_cast<float>((P - A).norm());
  const Eigen::Vector3d bp = P - B;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return static_cast<float>((P - B).norm());
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0)
    return static_cast<float>((P - (A + d1 / (d1 - d3) * ab)).norm());
  const Eigen::Vector3d cp = P - C;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return static_cast<float>((P - C).norm());
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0)
    return static_cast<float>((P - (A + d2 / (d2 - d6) * ac)).norm());
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
    return static_cast<float>((P - (B + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (C - B))).norm());
  }
  const double denom = 1.0 / (va + vb + vc);
  return static_cast<float>((P - (A + ab * vb * denom + ac * vc * denom)).norm());
}

std::vector<Ray> random_campus_rays(const CampusLayout& layout, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 gen(seed);
  auto uni = [&] { return static_cast<float>((gen() >> 11) * 0x1.0p-53); };
  const RoadCenterline road(layout.road_centerline);
  std::vector<Ray> rays(n);
  for (auto& r : rays) {
    const auto c = road.at(uni() * road.length());
    r.origin = Vector3f(c.point.x(), c.point.y(), 0.5f + 1.5f * uni());
    Vector3f d;
    do
      d = Vector3f(2 * uni() - 1, 2 * uni() - 1, 2 * uni() - 1);
    while (d.norm() > 1 || d.norm() < 0.1f);
    r.direction = d.normalized();
    r.max_range = 100.0f;
  }
  return rays;
}

CampusLayout campus_layout() {
  CampusLayout layout;
  layout.road_centerline = rounded_rectangle_centerline(160.0, 100.0, 25.0, 2.0);
  layout.seed = 21;
  return layout;
}

TEST(RayCaster, HitsBoxFacesAtExactDistance) {
  const Scene scene = unit_box_scene();
  const RayCaster caster(scene);
  struct Case {
    Vector3f o, d, n;
    float dist;
  };
  const Case cases[] = {
      {{-5.0f, 0.3f, 1.2f}, {1, 0, 0}, {-1, 0, 0}, 4.0f},
      {{5.0f, -0.2f, 0.7f}, {-1, 0, 0}, {1, 0, 0}, 4.0f},
      {{0.1f, 3.5f, 1.9f}, {0, -1, 0}, {0, 1, 0}, 2.5f},
      {{0.2f, 0.1f, 10.0f}, {0, 0, -1}, {0, 0, 1}, 8.0f},
      {{0.0f, 0.0f, 1.0f}, {1, 0, 0}, {-1, 0, 0}, 1.0f},  // from inside: normal faces origin
  };
  for (const Case& c : cases) {
    const Hit h = caster.cast({c.o, c.d});
    ASSERT_TRUE(h.valid);
    EXPECT_NEAR(h.distance, c.dist, 1e-5f);
    EXPECT_NEAR((h.point - (c.o + c.dist * c.d)).norm(), 0.0f, 1e-5f);
    EXPECT_NEAR((h.normal - c.n).norm(), 0.0f, 1e-6f);
  }
  EXPECT_FALSE(caster.cast({{-5.0f, 3.0f, 1.0f}, {1, 0, 0}}).valid);        // passes beside
  EXPECT_FALSE(caster.cast({{-5.0f, 0.0f, 1.0f}, {1, 0, 0}, 3.9f}).valid);  // out of range
  EXPECT_TRUE(caster.cast({{-5.0f, 0.0f, 1.0f}, {1, 0, 0}, 4.1f}).valid);
}

TEST(RayCaster, HitsRotatedBox) {
  Scene scene;
  scene.add_material(Material{});
  const double yaw = 0.5;
  scene.add_box({3.0, -1.0, 0.0}, {2.0, 1.0, 1.0}, yaw, 0);
  const RayCaster caster(scene);
  // Along the box's local -x axis from outside, towards its centre: hits the +x face.
  const Vector3f ax(std::cos(yaw), std::sin(yaw), 0), centre(3.0f, -1.0f, 0.5f);
  const Hit h = caster.cast({centre + 10.0f * ax, -ax});
  ASSERT_TRUE(h.valid);
  EXPECT_NEAR(h.distance, 9.0f, 1e-5f);
  EXPECT_NEAR((h.normal - ax).norm(), 0.0f, 1e-5f);
}

TEST(RayCaster, RejectsInconsistentScene) {
  Scene scene = unit_box_scene();
  scene.triangles[3][1] = 10000;
  EXPECT_THROW(RayCaster{scene}, std::invalid_argument);
  scene = unit_box_scene();
  scene.triangle_material[0] = 5;
  EXPECT_THROW(RayCaster{scene}, std::invalid_argument);
}

TEST(RayCaster, NormalsFaceOriginAndPointsLieOnTriangles) {
  const CampusLayout layout = campus_layout();
  const Scene scene = build_campus(layout);
  const RayCaster caster(scene);
  const auto rays = random_campus_rays(layout, 20000, 1);
  int hits = 0;
  for (const Ray& r : rays) {
    const Hit h = caster.cast(r);
    if (!h.valid) continue;
    ++hits;
    EXPECT_LT(h.normal.dot(r.direction), 0.0f);
    EXPECT_NEAR(h.normal.norm(), 1.0f, 1e-5f);
    EXPECT_LE(h.distance, r.max_range);
    const auto& t = scene.triangles[h.triangle];
    const float d = point_triangle_distance(h.point, scene.vertices[t[0]], scene.vertices[t[1]],
                                            scene.vertices[t[2]]);
    ASSERT_LT(d, 1e-4f) << "triangle " << h.triangle << " at range " << h.distance;
    EXPECT_EQ(h.material, scene.triangle_material[h.triangle]);
  }
  EXPECT_GT(hits, 10000);
}

TEST(RayCaster, BatchedEqualsSingleAndIsThreadSafe) {
  const CampusLayout layout = campus_layout();
  const Scene scene = build_campus(layout);
  const RayCaster caster(scene);
  for (const std::size_t n : {std::size_t{37}, std::size_t{20000}}) {  // serial and parallel paths
    const auto rays = random_campus_rays(layout, n, 2 + n);
    std::vector<Hit> batch(n);
    caster.cast(rays.data(), n, batch.data());
    std::vector<Hit> concurrent(n);
    tbb::parallel_for(std::size_t{0}, n,
                      [&](std::size_t i) { concurrent[i] = caster.cast(rays[i]); });
    for (std::size_t i = 0; i < n; ++i) {
      const Hit single = caster.cast(rays[i]);
      ASSERT_EQ(batch[i].valid, single.valid) << i;
      ASSERT_EQ(concurrent[i].valid, single.valid) << i;
      if (!single.valid) continue;
      EXPECT_NEAR(batch[i].distance, single.distance, 1e-5f * (1 + single.distance));
      EXPECT_EQ(concurrent[i].triangle, single.triangle);
      EXPECT_EQ(concurrent[i].distance, single.distance);
      if (batch[i].triangle != single.triangle) {  // only on a shared edge: same point
        EXPECT_NEAR((batch[i].point - single.point).norm(), 0.0f, 1e-4f);
      }
    }
  }
}

TEST(RayCaster, OccludedAgreesWithCast) {
  const Scene scene = unit_box_scene();
  const RayCaster caster(scene);
  EXPECT_TRUE(caster.occluded({{-5.0f, 0.0f, 1.0f}, {1, 0, 0}}));
  EXPECT_FALSE(caster.occluded({{-5.0f, 0.0f, 1.0f}, {1, 0, 0}, 3.5f}));
  EXPECT_FALSE(caster.occluded({{-5.0f, 0.0f, 1.0f}, {-1, 0, 0}}));
}

TEST(RayCaster, SurfaceTexturesAreBoundedAndMarkingsReflective) {
  const CampusLayout layout = campus_layout();
  const Scene scene = build_campus(layout);
  const RayCaster caster(scene);
  for (const Ray& r : random_campus_rays(layout, 5000, 9)) {
    const Hit h = caster.cast(r);
    if (!h.valid) continue;
    const Vector3f a = caster.albedo(h);
    const float refl = caster.reflectivity(h);
    EXPECT_TRUE((a.array() >= 0).all() && (a.array() <= 1).all());
    EXPECT_GE(refl, 0.0f);
    EXPECT_LE(refl, 1.0f);
  }
  Material road;
  road.kind = SurfaceKind::kRoad;
  road.base_rgb = Vector3f::Constant(0.1f);
  road.reflectivity = 0.1f;
  road.road_half_width = 4.0f;
  const Vector3f up = Vector3f::UnitZ();
  const SurfaceSample dash = sample_surface(road, {1.5f, 0.0f}, up, 0.0f);
  const SurfaceSample gap = sample_surface(road, {4.5f, 0.0f}, up, 0.0f);
  const SurfaceSample edge = sample_surface(road, {4.5f, 3.62f}, up, 0.0f);
  const SurfaceSample asphalt = sample_surface(road, {1.5f, 2.0f}, up, 0.0f);
  EXPECT_GT(dash.reflectivity, 0.5f);
  EXPECT_GT(edge.reflectivity, 0.5f);
  EXPECT_LT(gap.reflectivity, 0.2f);
  EXPECT_LT(asphalt.reflectivity, 0.2f);
  EXPECT_GT(dash.albedo.mean(), 3 * asphalt.albedo.mean());
}

}  // namespace
}  // namespace rmgs::sim
