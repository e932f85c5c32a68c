// Non-flat ground (issue 19 item 1, "Motion"): the hills' height field, the vehicle driving
// on it and over the speed humps, the campus mesh following it, and the kerb step the LiDAR
// sees.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <vector>

#include "core/error.hpp"
#include "sim/camera_renderer.hpp"
#include "sim/dataset_generator.hpp"
#include "sim/lidar_model.hpp"
#include "sim/presets.hpp"
#include "sim/ray_caster.hpp"
#include "sim/realism.hpp"
#include "sim/scene.hpp"
#include "sim/terrain.hpp"
#include "sim/trajectory.hpp"

namespace rmgs::sim {
namespace {

// A preset driven on the profile's terrain, as the generator does it.
SimPreset on_terrain(const std::string& name, const std::string& profile) {
  GeneratorOptions o;
  o.realism = realism_profile(profile);
  return apply_overrides(make_preset(name), o);
}

// The profile's hills and kerbs, without its speed humps.
TerrainEffects without_humps(const std::string& profile) {
  TerrainEffects e = realism_profile(profile).terrain;
  e.bump_height_m = e.bumps_per_km = 0;
  return e;
}

TEST(Terrain, LevelAtTheOriginWithAnExactGradient) {
  const Terrain t(without_humps("typical"), 3);
  EXPECT_EQ(t.height({0, 0}), 0.0);
  EXPECT_EQ(t.gradient({0, 0}).norm(), 0.0);
  EXPECT_LT(std::abs(t.height({1, 1})), 0.01);  // inside the level area
  double highest = 0;
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(40, 7), Eigen::Vector2d(-120, 66),
                                   Eigen::Vector2d(13, -210), Eigen::Vector2d(3, 4)}) {
    const double h = 1e-5;
    const Eigen::Vector2d fd(
        (t.height(p + Eigen::Vector2d(h, 0)) - t.height(p - Eigen::Vector2d(h, 0))) / (2 * h),
        (t.height(p + Eigen::Vector2d(0, h)) - t.height(p - Eigen::Vector2d(0, h))) / (2 * h));
    EXPECT_LT((t.gradient(p) - fd).norm(), 1e-8) << p.transpose();
    highest = std::max(highest, std::abs(t.height(p)));
  }
  EXPECT_GT(highest, 0.3);  // hills, not a plane at 0
}

TEST(Terrain, RefusesHillsWithoutAWavelengthAndTallKerbs) {
  EXPECT_THROW(Terrain({1.0, 0.0, 0.0}, 1), core::InputError);
  EXPECT_THROW(Terrain({1.0, 10.0, 0.0}, 1), core::InputError);
  EXPECT_THROW(Terrain({0.0, 0.0, 0.5}, 1), core::InputError);
  EXPECT_NO_THROW(Terrain({0.0, 0.0, 0.12}, 1));
  EXPECT_THROW(Terrain({0.0, 0.0, 0.0, 0.03, 10}, 1), core::InputError);  // no road
  const LoopCurve road = LoopCurve::fit(make_preset("small_loop").trajectory.waypoints);
  EXPECT_THROW(Terrain({0.0, 0.0, 0.0, 0.03, 0}, 1, road), core::InputError);
  EXPECT_THROW(Terrain({0.0, 0.0, 0.0, 0.3, 10}, 1, road), core::InputError);
  EXPECT_NO_THROW(Terrain({0.0, 0.0, 0.0, 0.03, 10}, 1, road));
}

// The road surface lies 2 cm above the ground plane (scene.hpp), the pavement a kerb above
// it; without kerbs the ground beside the road is the plane.
TEST(Terrain, ThePavementStandsAKerbAboveTheRoadSurface) {
  EXPECT_NEAR(Terrain({0.0, 0.0, 0.12}, 1).pavement_height(), 0.14, 1e-6);
  EXPECT_EQ(Terrain({1.0, 30.0, 0.0}, 1).pavement_height(), 0.0);
}

TEST(Terrain, OnlyTheRoadPresetsAndOnlyWhenOn) {
  for (const std::string name : {"small_loop", "campus_loop", "long_drive", "drive_fast"}) {
    EXPECT_TRUE(on_terrain(name, "typical").trajectory.terrain) << name;
    EXPECT_FALSE(on_terrain(name, "ideal").trajectory.terrain) << name;
  }
  // Their own ground: a corridor, the identical facades, the hillside of `handheld`.
  for (const std::string name : {"corridor", "facades", "handheld"})
    EXPECT_FALSE(on_terrain(name, "harsh").trajectory.terrain) << name;
}

// Measured on the four road presets (their own seeds): steepest grades 5.0–7.2 % typical
// and 10–14 % harsh, heights within -4.6..4.6 m; printed for the docs.
TEST(Terrain, RoadGradesAreThoseOfRealHills) {
  for (const std::string profile : {"typical", "harsh"}) {
    for (const std::string name : {"small_loop", "campus_loop", "long_drive", "drive_fast"}) {
      const SimPreset p = on_terrain(name, profile);
      const Trajectory traj(p.trajectory);
      const nlohmann::json j = terrain_truth_json(p.trajectory.terrain.get(), traj);
      std::cout << "[ terrain  ] " << profile << " " << name << ": height "
                << j["road_height_range_m"].dump() << " m, grade " << j["road_max_grade"]
                << ", cross " << j["road_max_cross_slope"] << "\n";
      const double grade = j["road_max_grade"];
      EXPECT_GT(grade, profile == "typical" ? 0.02 : 0.05) << name;
      EXPECT_LT(grade, profile == "typical" ? 0.09 : 0.16) << name;
    }
  }
}

// The ground's height at p as the mesh was built for it: the hills, plus the kerb off the
// road (terrain.hpp).
double ground_z(const Terrain& t, const Eigen::Vector2d& p) {
  return t.height(p) + t.pavement_height();
}

struct TerrainWorld {
  SimPreset preset;
  std::unique_ptr<Trajectory> trajectory;
  Scene scene;
  std::unique_ptr<RayCaster> caster;
  explicit TerrainWorld(const std::string& name, const std::string& profile = "typical")
      : preset(on_terrain(name, profile)),
        trajectory(std::make_unique<Trajectory>(preset.trajectory)) {
    preset.layout = preset_layout(preset, *trajectory);
    scene = build_campus(preset.layout);
    caster = std::make_unique<RayCaster>(scene);
  }
};

TEST(TerrainDrive, HeightFollowsTheHillsAndTheBodyStandsOnThem) {
  SimPreset p = make_preset("campus_loop");
  p.trajectory.terrain = std::make_shared<const Terrain>(without_humps("typical"), p.seed);
  p.trajectory.pitch_amplitude_deg = p.trajectory.roll_amplitude_deg = 0;  // the road's only
  TrajectoryParams flat_params = p.trajectory;
  flat_params.terrain = nullptr;
  const Trajectory hills(p.trajectory), flat(flat_params);
  const Terrain& t = *p.trajectory.terrain;
  double climb = 0;
  for (double s = 0; s < p.duration_s; s += 0.37) {
    const core::SE3 a = hills.pose_scene(s), b = flat.pose_scene(s);
    const Eigen::Vector2d xy = a.translation().head<2>();
    EXPECT_LT((xy - b.translation().head<2>()).norm(), 1e-9) << s;
    EXPECT_NEAR(a.translation().z() - b.translation().z(), t.height(xy), 1e-9) << s;
    climb = std::max(climb, std::abs(t.height(xy)));
    // Body z on the ground's normal (pitch and roll follow grade and cross slope).
    const Eigen::Vector2d g = t.gradient(xy);
    const Eigen::Vector3d normal = Eigen::Vector3d(-g.x(), -g.y(), 1).normalized();
    EXPECT_LT((a.rotation().matrix().col(2) - normal).norm(), 1e-9) << s;
  }
  EXPECT_GT(climb, 1.0);  // campus_loop climbs ~2 m on typical hills
  // A level start: the first pose is the flat campus' (the identity, to rounding).
  EXPECT_LT((hills.pose_world(0).matrix() - flat.pose_world(0).matrix()).norm(), 1e-12);
}

// The state's derivatives against central differences of the state itself, on harsh hills:
// the worst error of each over a lap of drive_fast.
TEST(TerrainDrive, RatesAndAccelerationsAreThePosesDerivatives) {
  const SimPreset p = on_terrain("drive_fast", "harsh");
  const Trajectory traj(p.trajectory);
  const double h = 2e-5;  // the humps' 25 m/s² at 12 m/s: truncation error ∝ h²
  double dv = 0, da = 0, dw = 0, dalpha = 0;
  int on_humps = 0;
  for (double s = 2.0; s < 50; s += 0.111) {
    double u, du, ddu, dddu;
    traj.path_parameter(s, u, du, ddu, dddu);
    on_humps += p.trajectory.terrain->bump_height(u) > 0;
    const TrajectoryState a = traj.state(s - h), m = traj.state(s), b = traj.state(s + h);
    const core::SO3 turn = a.T_world_imu.rotation().inverse() * b.T_world_imu.rotation();
    dv = std::max(
        dv, ((b.T_world_imu.translation() - a.T_world_imu.translation()) / (2 * h) - m.velocity)
                .norm());
    da = std::max(da, ((b.velocity - a.velocity) / (2 * h) - m.acceleration).norm());
    dw = std::max(dw, (turn.log() / (2 * h) - m.angular_velocity).norm());
    dalpha = std::max(
        dalpha,
        ((b.angular_velocity - a.angular_velocity) / (2 * h) - m.angular_acceleration).norm());
  }
  EXPECT_LT(dv, 1e-6);
  EXPECT_LT(da, 1e-5);
  EXPECT_LT(dw, 1e-6);
  EXPECT_LT(dalpha, 1e-4);
  EXPECT_GT(on_humps, 10);  // the humps' derivatives were checked too
}

// Over each speed hump of small_loop the vehicle rises by the hump's height, pitches with
// its slope, and the IMU feels it; the road mesh under it has the hump too.
TEST(TerrainDrive, HumpsLiftAndPitchTheVehicle) {
  const TerrainWorld w("small_loop");
  const Terrain& t = *w.preset.trajectory.terrain;
  ASSERT_FALSE(t.bumps().empty());
  SimPreset smooth = w.preset;
  smooth.trajectory.terrain =
      std::make_shared<const Terrain>(without_humps("typical"), smooth.seed);
  const Trajectory road(smooth.trajectory);
  double lift = 0, pitch = 0, force = 0, crest = 0;
  for (double s = 0; s < w.preset.duration_s; s += 0.002) {
    const TrajectoryState a = w.trajectory->state(s), b = road.state(s);
    const double dz = a.T_world_imu.translation().z() - b.T_world_imu.translation().z();
    if (dz > lift) lift = dz, crest = s;
    pitch = std::max(pitch,
                     (a.T_world_imu.rotation().inverse() * b.T_world_imu.rotation()).log().norm());
    force = std::max(force, std::abs(a.acceleration.z() - b.acceleration.z()));
  }
  EXPECT_NEAR(lift, t.effects().bump_height_m, 1e-4);
  EXPECT_GT(pitch, 1.0 * M_PI / 180);  // 1.9° at the steepest (terrain.hpp)
  EXPECT_GT(force, 0.2);               // m/s²: 4 b (π / L)² v² ≈ 0.35 at ~2 m/s
  // The LiDAR's and camera's road has the same hump under the crest.
  TrajectoryParams flat_params = w.preset.trajectory;
  flat_params.terrain = nullptr;
  const Eigen::Vector3d o = w.trajectory->pose_scene(crest).translation();
  const Hit hit = w.caster->cast(Ray{o.cast<float>(), -Eigen::Vector3f::UnitZ()});
  ASSERT_TRUE(hit.valid);
  EXPECT_NEAR(hit.distance,
              Trajectory(flat_params).pose_scene(crest).translation().z() - kRoadSurfaceHeight,
              0.005);
}

TEST(TerrainDrive, KerbsAloneLeaveThePathBitIdentical) {
  TrajectoryParams p = make_preset("long_drive").trajectory, kerbs = p;
  kerbs.terrain = std::make_shared<const Terrain>(TerrainEffects{0, 0, 0.12}, 3);
  const Trajectory a(p), b(kerbs);
  for (double s : {0.0, 4.1, 77.7, 250.3})
    EXPECT_EQ(a.state(s).T_world_imu.matrix(), b.state(s).T_world_imu.matrix()) << s;
}

TEST(TerrainScene, TheVehicleRidesOnTheRoadSurface) {
  const TerrainWorld w("campus_loop");
  TrajectoryParams flat_params = w.preset.trajectory;
  flat_params.terrain = nullptr;
  const Trajectory flat(flat_params);
  for (double s = 0; s < w.preset.duration_s; s += 1.3) {
    const Eigen::Vector3d o = w.trajectory->pose_scene(s).translation();
    const Hit hit = w.caster->cast(Ray{o.cast<float>(), -Eigen::Vector3f::UnitZ()});
    ASSERT_TRUE(hit.valid) << s;
    EXPECT_EQ(w.scene.materials[hit.material].kind, SurfaceKind::kRoad) << s;
    // As high above the road as on the flat campus: the road mesh is on the hills.
    const double expected = flat.pose_scene(s).translation().z() - kRoadSurfaceHeight;
    EXPECT_NEAR(hit.distance, expected, 0.005) << s;
  }
}

// On the hills a building moves up as a whole: its roof stays level (the lowest hill under
// its footprint lifts it, the uphill side stands deeper in the ground).
TEST(TerrainScene, BuildingsStayLevelBoxes) {
  const TerrainWorld w("campus_loop", "harsh");
  int flat = 0;
  for (std::size_t i = 0; i < w.scene.triangles.size(); ++i) {
    if (w.scene.materials[w.scene.triangle_material[i]].kind != SurfaceKind::kFacade) continue;
    const Eigen::Vector3i& t = w.scene.triangles[i];
    const Eigen::Vector3f a = w.scene.vertices[t[0]], b = w.scene.vertices[t[1]],
                          c = w.scene.vertices[t[2]];
    if (std::abs((b - a).cross(c - a).normalized().z()) < 0.99) continue;  // walls
    ++flat;
    EXPECT_LT(std::max({a.z(), b.z(), c.z()}) - std::min({a.z(), b.z(), c.z()}), 1e-3) << i;
  }
  // Every box: 2 roof and 2 base triangles of its 12.
  const auto facades = std::count_if(
      w.scene.triangle_material.begin(), w.scene.triangle_material.end(),
      [&](std::uint32_t m) { return w.scene.materials[m].kind == SurfaceKind::kFacade; });
  EXPECT_GT(flat, 40);
  EXPECT_EQ(3 * flat, facades);
}

// Every wall's base reaches into the ground all along it, so no wall stands on its corners
// over a dip.
TEST(TerrainScene, BuildingsStandInTheGround) {
  const TerrainWorld w("long_drive");
  const Terrain& t = *w.preset.trajectory.terrain;
  int walls = 0;
  for (std::size_t i = 0; i < w.scene.triangles.size(); ++i) {
    if (w.scene.materials[w.scene.triangle_material[i]].kind != SurfaceKind::kFacade) continue;
    std::array<Eigen::Vector3d, 3> v;
    for (int k = 0; k < 3; ++k)
      v[k] = w.scene.vertices[w.scene.triangles[i][k]].cast<double>();
    if (std::abs((v[1] - v[0]).cross(v[2] - v[0]).normalized().z()) > 0.01) continue;  // roofs
    std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.z() < b.z(); });
    // A bottom edge: two low vertices apart horizontally (a top one is >= 6 m higher).
    if ((v[1] - v[0]).head<2>().norm() < 0.5 || v[1].z() - v[0].z() > 3) continue;
    ++walls;
    for (double f = 0; f <= 1.0; f += 0.1) {
      const Eigen::Vector3d q = v[0] + f * (v[1] - v[0]);
      EXPECT_LT(q.z(), ground_z(t, q.head<2>()) - 0.2) << q.transpose();
    }
  }
  // Every box (12 facade triangles) showed its four bottom edges.
  const auto facades = std::count_if(
      w.scene.triangle_material.begin(), w.scene.triangle_material.end(),
      [&](std::uint32_t m) { return w.scene.materials[m].kind == SurfaceKind::kFacade; });
  EXPECT_GT(walls, 100);
  EXPECT_EQ(3 * walls, facades);
}

// The median height above the hills of scene points on the carriageway and on the pavement.
std::pair<double, double> road_and_pavement_heights(const TerrainWorld& w,
                                                    const std::vector<Eigen::Vector3d>& points) {
  const RoadCenterline road(w.preset.layout.road_centerline);
  const double hw = w.preset.layout.road_half_width;
  const Terrain* t = w.preset.trajectory.terrain.get();
  std::vector<double> on_road, on_pavement;
  for (const Eigen::Vector3d& p : points) {
    const double d = road.distance(p.head<2>());
    const double z = p.z() - (t ? t->height(p.head<2>()) : 0.0);
    if (z > 0.5) continue;  // objects, not the ground
    if (d < hw - 0.4) on_road.push_back(z);
    if (d > hw + 0.4 && d < hw + kPavementWidth - 0.4) on_pavement.push_back(z);
  }
  EXPECT_GT(on_road.size(), 500u);
  EXPECT_GT(on_pavement.size(), 100u);
  if (on_road.empty() || on_pavement.empty()) return {0, 0};
  auto median = [](std::vector<double>& v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  return {median(on_road), median(on_pavement)};
}

// A noise-free LiDAR scan's points in the scene frame, each from the pose at its own time.
std::vector<Eigen::Vector3d> lidar_points(const TerrainWorld& w, std::int64_t scan) {
  const LidarModel lidar(*w.caster, w.preset.lidar, w.preset.T_imu_lidar, 1, true);
  const sensors::LidarScan s = lidar.scan(*w.trajectory, 0, scan);
  std::vector<Eigen::Vector3d> out;
  for (const sensors::LidarPoint& pt : s.points) {
    if (pt.x == 0 && pt.y == 0 && pt.z == 0) continue;  // no return
    const double time = core::to_seconds(s.stamp + pt.offset_ns);
    out.push_back(w.trajectory->pose_scene(time) * w.preset.T_imu_lidar *
                  Eigen::Vector3d(pt.x, pt.y, pt.z));
  }
  return out;
}

// The camera's depth image at trajectory time t, back-projected to scene points.
std::vector<Eigen::Vector3d> camera_points(const TerrainWorld& w, double t) {
  const CameraRenderer renderer(*w.caster, w.preset.camera.intrinsics);
  const core::SE3 T = w.trajectory->pose_scene(t) * w.preset.T_imu_camera;
  cv::Mat depth;
  renderer.render(T, ShadingParams{}, &depth);
  std::vector<Eigen::Vector3d> out;
  for (int r = 0; r < depth.rows; r += 2)
    for (int c = 0; c < depth.cols; c += 2) {
      const float z = depth.at<float>(r, c);
      const Eigen::Vector3f& ray = renderer.pixel_ray(c, r);
      if (z > 0 && ray.z() > 0) out.push_back(T * (ray.cast<double>() * (z / ray.z())));
    }
  return out;
}

TEST(TerrainScene, TheLidarSeesTheKerbStep) {
  const TerrainWorld w("small_loop");
  const double kerb = w.preset.trajectory.terrain->effects().kerb_height_m;
  for (const std::int64_t scan : {10, 80, 200}) {  // standing, then driving on the hills
    const auto [road, pavement] = road_and_pavement_heights(w, lidar_points(w, scan));
    EXPECT_NEAR(road, kRoadSurfaceHeight, 0.005) << scan;
    EXPECT_NEAR(pavement - road, kerb, 0.01) << scan;
  }
  // On the flat campus the ground beside the road is level with it (the kerb is a 20 cm
  // stone), so the step is the terrain's.
  const TerrainWorld flat("small_loop", "ideal");
  const auto [road, pavement] = road_and_pavement_heights(flat, lidar_points(flat, 80));
  EXPECT_NEAR(pavement - road, -kRoadSurfaceHeight, 0.005);
}

// The camera's depth (the same scene, ray cast per pixel) puts the pavement the kerb above
// the road too.
TEST(TerrainScene, TheCameraSeesTheKerbStep) {
  const TerrainWorld w("small_loop");
  const double kerb = w.preset.trajectory.terrain->effects().kerb_height_m;
  for (const double t : {1.0, 8.0, 20.0}) {
    const auto [road, pavement] = road_and_pavement_heights(w, camera_points(w, t));
    EXPECT_NEAR(road, kRoadSurfaceHeight, 0.005) << t;
    EXPECT_NEAR(pavement - road, kerb, 0.01) << t;
  }
}

}  // namespace
}  // namespace rmgs::sim
