// The `facades` preset: a street of identical buildings, one bay like the next.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "sim/presets.hpp"
#include "sim/ray_caster.hpp"
#include "sim/scene.hpp"
#include "sim/trajectory.hpp"

namespace rmgs::sim {
namespace {

struct FacadeWorld {
  SimPreset preset = make_preset("facades");
  Trajectory trajectory{preset.trajectory};
  CampusLayout layout;
  Scene scene;
  std::unique_ptr<RayCaster> caster;
  FacadeWorld() {
    layout = preset_layout(preset, trajectory);
    scene = build_campus(layout);
    caster = std::make_unique<RayCaster>(scene);
  }
};

const FacadeWorld& world() {
  static const FacadeWorld w;
  return w;
}

TEST(FacadesPreset, IsListedAndOnlyItHasAFacadeStreet) {
  const auto names = preset_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "facades"), names.end());
  for (const auto& name : names)
    EXPECT_EQ(make_preset(name).layout.facade_street.bay_m > 0, name == "facades") << name;
}

TEST(FacadesPreset, LinesBothStraightsWithIdenticalBuildings) {
  const FacadeWorld& w = world();
  // One material for every building: count its boxes (12 triangles each).
  std::uint32_t facade = 0;
  std::size_t facade_materials = 0;
  for (std::uint32_t i = 0; i < w.scene.materials.size(); ++i) {
    if (w.scene.materials[i].kind == SurfaceKind::kFacade) facade = i, ++facade_materials;
  }
  ASSERT_EQ(facade_materials, 1u);
  const auto triangles = static_cast<std::size_t>(
      std::count(w.scene.triangle_material.begin(), w.scene.triangle_material.end(), facade));
  EXPECT_EQ(triangles % 12, 0u);
  // Two 42 m straights, 7 bays of 6 m each, both sides: at least 24 buildings.
  EXPECT_GE(triangles / 12, 24u);
}

TEST(FacadesPreset, OneBayOnLooksTheSameToTheLidarAndCamera) {
  const FacadeWorld& w = world();
  const double bay =
      facade_bay_pitch(w.layout.facade_street, RoadCenterline(w.layout.road_centerline).length());
  EXPECT_NEAR(bay, w.layout.facade_street.bay_m, 0.2);
  // The start lies half-way along a straight, heading along it.
  const core::SE3 T0 = w.trajectory.pose_scene(0.0);
  const Eigen::Vector3d p0 = T0.translation();
  Eigen::Vector3d heading = T0.rotation().matrix().col(0);
  heading.z() = 0;
  heading.normalize();
  const Eigen::Vector3d left = Eigen::Vector3d::UnitZ().cross(heading);
  int compared = 0, buildings = 0;
  for (int i = 0; i < 72; ++i) {
    for (const double elevation_deg : {-20.0, 3.0, 15.0, 40.0}) {
      const double az = (i + 0.5) * 2 * M_PI / 72, el = elevation_deg * M_PI / 180;
      const Eigen::Vector3d d = std::cos(el) * (std::cos(az) * heading + std::sin(az) * left) +
                                std::sin(el) * Eigen::Vector3d::UnitZ();
      // Sideways rays only (ahead, the street ends in a bend); elevations off the brick
      // courses' edges (an edge would flip with the rounding of the hit point).
      if (std::abs(d.dot(heading)) > 0.5 * std::cos(el)) continue;
      Ray r0{p0.cast<float>(), d.cast<float>(), 15.0f};
      Ray r1 = r0;
      r1.origin = (p0 + bay * heading).cast<float>();
      const Hit h0 = w.caster->cast(r0), h1 = w.caster->cast(r1);
      ASSERT_EQ(h0.valid, h1.valid) << "azimuth " << az << " elevation " << el;
      if (!h0.valid) continue;
      ++compared;
      buildings += w.scene.materials[h0.material].kind == SurfaceKind::kFacade;
      EXPECT_EQ(h0.material, h1.material);
      EXPECT_NEAR(h0.distance, h1.distance, 0.02);
      const SurfaceSample s0 = w.caster->surface(h0), s1 = w.caster->surface(h1);
      EXPECT_LT((s0.albedo - s1.albedo).cwiseAbs().maxCoeff(), 0.02f) << h0.point.transpose();
      EXPECT_NEAR(s0.reflectivity, s1.reflectivity, 0.02f);
    }
  }
  EXPECT_GT(compared, 60);
  EXPECT_GT(buildings, 20);
}

TEST(FacadesPreset, IsDeterministic) {
  const FacadeWorld& w = world();
  const Scene again = build_campus(w.layout);
  EXPECT_EQ(again.vertices, w.scene.vertices);
  EXPECT_EQ(again.uvs, w.scene.uvs);
  EXPECT_EQ(again.triangle_material, w.scene.triangle_material);
}

}  // namespace
}  // namespace rmgs::sim
