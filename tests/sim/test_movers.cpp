// A world that moves (movers.hpp, mover_traffic.hpp): solids are hit where their track puts
// them at each ray's time; a walking pedestrian is at the same place in the LiDAR (each
// point at its firing time) and in a rolling-shutter camera (each row at its time); parked
// cars change between laps (out of the rig's sight) and between sessions; the same seed
// gives the same files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <variant>

#include "bag/bag_reader.hpp"
#include "core/error.hpp"
#include "sim/camera_model.hpp"
#include "sim/dataset_generator.hpp"
#include "sim/lidar_model.hpp"
#include "sim/movers.hpp"
#include "sim/presets.hpp"

namespace rmgs::sim {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector3d;
using Eigen::Vector3f;

// A pedestrian (one cylinder, magenta) walking +y at `speed` from (x, y0) at t = 0.
Mover walker(double x, double y0, double speed, double radius = 0.25) {
  Mover m;
  m.kind = "pedestrian";
  MoverPart p;
  p.kind = MoverPart::kCylinder;
  p.size = Vector3f(radius, radius, 1.8f);
  p.albedo = Vector3f(0.8f, 0.02f, 0.7f);
  p.reflectivity = 0.4f;
  m.parts = {p};
  m.step_s = 0.1;
  for (int k = 0; k <= 100; ++k) {
    MoverSample s;
    s.position = Vector3d(x, y0 + speed * 0.1 * k, 0);
    s.yaw = M_PI / 2;
    m.samples.push_back(s);
  }
  return m;
}

// A ground quad far larger than the test's field of view.
Scene ground_scene() {
  Scene s;
  Material g;
  g.kind = SurfaceKind::kGround;
  const std::uint32_t mat = s.add_material(g);
  s.add_quad({-200, -200, 0}, {200, -200, 0}, {200, 200, 0}, {-200, 200, 0}, {-200, -200},
             {200, -200}, {200, 200}, {-200, 200}, mat);
  return s;
}

TEST(Movers, RaysHitTheSolidWhereItIsAtTheRayTime) {
  const MovingWorld world({walker(5, -2, 1.0)});
  for (const double t : {0.0, 1.0, 2.05, 3.7}) {
    Ray r;
    r.origin = Vector3f(0, static_cast<float>(-2 + t), 1);  // level with the walker's middle
    r.direction = Vector3f::UnitX();
    r.time_s = t;
    Hit h;
    world.intersect(&r, 1, &h);
    ASSERT_TRUE(h.valid) << t;
    EXPECT_NEAR(h.distance, 5 - 0.25, 1e-4) << t;
    EXPECT_EQ(h.mover, 0);
    EXPECT_NEAR(h.normal.x(), -1, 1e-4);
    EXPECT_NEAR(h.u, 1.0, 1e-4);  // body-frame height of the hit
    EXPECT_TRUE(world.occludes(r));
    r.time_s = t + 0.5;  // half a metre on: the ray passes behind it
    Hit miss;
    world.intersect(&r, 1, &miss);
    EXPECT_FALSE(miss.valid) << t;
  }
  // A nearer static hit wins; outside its samples the mover is gone.
  Ray r;
  r.origin = Vector3f(0, -2, 1);
  r.direction = Vector3f::UnitX();
  Hit nearer;
  nearer.valid = true;
  nearer.distance = 3;
  world.intersect(&r, 1, &nearer);
  EXPECT_EQ(nearer.mover, -1);
  r.time_s = 20;
  r.origin.y() = 8;
  EXPECT_FALSE(world.occludes(r));
}

// Batched occlusion answers what the nearest-hit search finds within each ray's range,
// keeps the rays already marked blocked, and skips the rays with a negative range.
TEST(Movers, OcclusionIsTheNearestHitsValidityAndKeepsBlockedRays) {
  const MovingWorld world({walker(5, -2, 1.0), walker(6, 1, -0.5, 0.4), walker(3, 0.5, 0.0)});
  std::vector<Ray> rays;
  for (int i = 0; i < 100; ++i) {  // a fan at the walkers' middle height, over 1.5 s
    Ray r;
    const double a = -0.8 + 1.6 * i / 99.0;
    r.origin = Vector3f(0, 0, 1);
    r.direction = Vector3f(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0);
    r.max_range = i % 7 == 0 ? 4.0f : 30.0f;  // some stop short of the far walkers
    if (i % 11 == 0) r.max_range = -1;
    r.time_s = 0.015 * i;
    rays.push_back(r);
  }
  std::vector<Hit> hits(rays.size());
  world.intersect(rays.data(), rays.size(), hits.data());
  std::vector<std::uint8_t> out(rays.size(), 0);
  for (std::size_t i = 0; i < out.size(); i += 5)
    out[i] = 1;  // as if the static scene had blocked them
  world.occludes(rays.data(), rays.size(), out.data());
  int hit = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    hit += hits[i].valid;
    if (i % 5 == 0) {
      EXPECT_EQ(out[i], 1) << i;
    } else {
      EXPECT_EQ(out[i] != 0, hits[i].valid) << i;
      EXPECT_EQ(world.occludes(rays[i]), hits[i].valid) << i;
    }
    if (rays[i].max_range < 0) EXPECT_FALSE(hits[i].valid) << i;
  }
  EXPECT_GT(hit, 10);  // the fan both meets the walkers and misses them
  EXPECT_LT(hit, 90);
}

TEST(Movers, TheCasterReturnsTheNearestOfSceneAndMovers) {
  const Scene scene = ground_scene();
  const MovingWorld world({walker(5, 0, 0.0)});
  const RayCaster caster(scene, &world);
  Ray down_through;  // aimed at the ground behind the walker: the walker is nearer
  down_through.origin = Vector3f(0, 0, 1.5f);
  down_through.direction = Vector3f(6, 0, -1.5f).normalized();
  const Hit h = caster.cast(down_through);
  ASSERT_TRUE(h.valid);
  EXPECT_EQ(h.mover, 0);
  EXPECT_NEAR(caster.surface(h).albedo.x(), 0.8f, 1e-6);
  EXPECT_NEAR(caster.surface(h).reflectivity, 0.4f, 1e-6);
  Ray past = down_through;  // the other way: the ground
  past.direction.x() = -past.direction.x();
  EXPECT_EQ(caster.cast(past).mover, -1);
  EXPECT_TRUE(caster.cast(past).valid);
}

// small_loop's rig standing still (the first 2.5 s), facing +x, and a pedestrian crossing
// its view 6 m ahead at 1.5 m/s.
struct CrossingScene {
  SimPreset preset = make_preset("small_loop");
  Trajectory trajectory{preset.trajectory};
  Scene scene = ground_scene();
  MovingWorld world{{walker(6, -3, 1.5)}};
  RayCaster caster{scene, &world};
};

TEST(Movers, APedestrianIsWhereTheLidarAndTheCameraSeeIt) {
  CrossingScene w;
  // LiDAR: every point of scan 13 (1.3-1.4 s) near the walker lies on its surface at the
  // point's own firing time, and 50 ms off it would not (7.5 cm of walk).
  const LidarModel lidar(w.caster, w.preset.lidar, w.preset.T_imu_lidar, 1, true);
  LidarScanStats st;
  const sensors::LidarScan scan = lidar.scan(w.trajectory, 0, 13, &st);
  const Mover& m = w.world.movers()[0];
  int on = 0;
  double err_true = 0, err_off = 0;
  for (const sensors::LidarPoint& p : scan.points) {
    if (p.x == 0 && p.y == 0 && p.z == 0) continue;
    const double t = 1.3 + 1e-9 * p.offset_ns;
    const Vector3d q = w.trajectory.pose_scene(t) * w.preset.T_imu_lidar * Vector3d(p.x, p.y, p.z);
    Vector3d c, c_off;
    double yaw = 0;
    ASSERT_TRUE(m.pose(t, c, yaw));
    ASSERT_TRUE(m.pose(t + 0.05, c_off, yaw));
    if ((q - c).head<2>().norm() > 0.5 || q.z() < 1e-3) continue;  // the ground
    ++on;
    const double r = (q - c).head<2>().norm(), r_off = (q - c_off).head<2>().norm();
    const bool cap = std::abs(q.z() - 1.8) < 1e-3;
    err_true = std::max(err_true, cap ? 0.0 : std::abs(r - 0.25));
    err_off += std::abs(r_off - 0.25);
  }
  ASSERT_GT(on, 50);
  EXPECT_EQ(static_cast<std::size_t>(on), st.movers);
  EXPECT_LT(err_true, 2e-3);
  EXPECT_GT(err_off / on, 0.02);

  // Camera, rolling shutter (30 ms readout): the walker's axis projects, at the time of the
  // row it lands on, onto pixels of its colour; at the image's first-row time it would not.
  CameraParams cp = w.preset.camera;
  cp.effects.rolling_shutter_readout_ms = 30;
  CameraModel camera(w.caster, cp, w.preset.T_imu_camera);
  CameraRenderer projector(w.caster, cp.intrinsics);
  const double t_image = 1.3;
  const cv::Mat rgb = camera.develop(w.trajectory, t_image);
  const int H = static_cast<int>(cp.intrinsics.height);
  const auto pixel_at = [&](double t) {
    Vector3d c;
    double yaw = 0;
    EXPECT_TRUE(m.pose(t, c, yaw));
    const core::SE3 T_cw = (w.trajectory.pose_scene(t) * w.preset.T_imu_camera).inverse();
    Eigen::Vector2d px;
    EXPECT_TRUE(projector.project(T_cw * (c + Vector3d(0, 0, 1.2)), px));
    return px;
  };
  Eigen::Vector2d px = pixel_at(t_image);
  for (int it = 0; it < 3; ++it)  // the row's own time
    px = pixel_at(t_image + 0.030 * std::round(px.y()) / H);
  const cv::Vec3b c =
      rgb.at<cv::Vec3b>(static_cast<int>(std::round(px.y())), static_cast<int>(std::round(px.x())));
  EXPECT_GT(c[0], 2 * c[1] + 20) << px.transpose();  // magenta: R and B well above G
  EXPECT_GT(c[2], 2 * c[1] + 20) << px.transpose();
  // Down to its row the walker moved f · 1.5 m/s · (row / H) 30 ms / 6 m: a few pixels.
  const Eigen::Vector2d px_first = pixel_at(t_image);
  EXPECT_GT(std::abs(px_first.x() - px.x()), 1.0);
}

// Parked cars of campus_loop (two laps): (bay position, lap) of each.
std::set<std::pair<long, int>> parked(const Trajectory& traj, const CampusLayout& layout,
                                      double session, std::vector<Mover>* cars = nullptr) {
  MoverEffects fx;
  fx.parked_cars_per_100m = 5;
  fx.session = session;
  std::set<std::pair<long, int>> out;
  for (const Mover& m : make_movers(fx, layout, traj, 120, 1)) {
    EXPECT_EQ(m.kind, "parked_car");
    const double mid = m.start_s + 0.5 * m.step_s;
    double u, du, ddu, dddu;
    traj.path_parameter(mid, u, du, ddu, dddu);
    const long bay =
        std::lround(m.samples[0].position.x()) * 100000 + std::lround(m.samples[0].position.y());
    out.insert({bay, static_cast<int>(std::floor(u))});
    if (cars) cars->push_back(m);
  }
  return out;
}

TEST(Movers, ParkedCarsDifferBetweenLapsAndSessionsAndChangeOutOfSight) {
  const SimPreset preset = make_preset("campus_loop");
  const Trajectory traj(preset.trajectory);
  const CampusLayout layout = preset_layout(preset, traj);
  std::vector<Mover> cars;
  const auto s1 = parked(traj, layout, 1, &cars), s2 = parked(traj, layout, 2);
  ASSERT_GT(s1.size(), 4u);
  EXPECT_NE(s1, s2);
  EXPECT_EQ(s1, parked(traj, layout, 1));  // deterministic
  std::set<long> lap0, lap1;
  for (const auto& [bay, lap] : s1)
    (lap == 0 ? lap0 : lap1).insert(bay);
  EXPECT_NE(lap0, lap1);
  // A car comes and goes while the rig is on the far side of the loop (half of its ~160 m
  // away; across the loop's inner blocks, > 20 m in a straight line).
  for (const Mover& m : cars) {
    for (const double t : {m.start_s, m.start_s + m.step_s}) {
      if (t <= 0 || t >= 120) continue;
      const Vector3d rig = traj.pose_scene(t).translation();
      EXPECT_GT((rig - m.samples[0].position).head<2>().norm(), 20) << m.id << " at " << t;
    }
  }
}

// Every preset the profiles are meant for gets movers at typical and harsh, cars only on
// a road (small_loop is a footpath), and nothing walks or drives through the rig: every
// mover's origin stays > 0.9 m from it over the whole stream.
TEST(Movers, EveryPresetGetsMoversThatNeverHitTheRigAndOptionsAreChecked) {
  for (const char* name : {"small_loop", "campus_loop", "long_drive", "handheld", "drive_fast"}) {
    const SimPreset preset = make_preset(name);
    const Trajectory traj(preset.trajectory);
    const CampusLayout layout = preset_layout(preset, traj);
    for (const char* profile : {"typical", "harsh"}) {
      const std::vector<Mover> movers = make_movers(realism_profile(profile).movers, layout, traj,
                                                    preset.duration_s, preset.seed);
      std::map<std::string, int> kinds;
      for (const Mover& m : movers)
        ++kinds[m.kind];
      EXPECT_GT(kinds["pedestrian"], 0) << name << " " << profile;
      const bool road = layout.road_half_width >= 3;
      EXPECT_EQ(kinds["car"] > 0, road) << name << " " << profile;
      EXPECT_EQ(kinds["parked_car"] > 0, road) << name << " " << profile;
      if (road) {
        EXPECT_GT(kinds["crossing_pedestrian"], 0) << name << " " << profile;
      }
      for (double t = 0; t < preset.duration_s; t += 0.05) {
        const Vector3d rig = traj.pose_scene(t).translation();
        for (const Mover& m : movers) {
          Vector3d c;
          double yaw = 0;
          if (!m.pose(t, c, yaw)) continue;
          ASSERT_GT((rig - c).head<2>().norm(), 0.9) << name << " " << m.kind << " " << t;
        }
      }
    }
  }
  MoverEffects bad;
  bad.pedestrians_per_100m = 2;  // no speed
  EXPECT_THROW(validate_mover_effects(bad), core::InputError);
  bad.pedestrian_speed_mps = 1;
  EXPECT_NO_THROW(validate_mover_effects(bad));
  bad.session = 1.5;
  EXPECT_THROW(validate_mover_effects(bad), core::InputError);
  bad.session = 0;
  bad.cars_per_100m = 20;
  bad.car_speed_mps = 8;
  EXPECT_THROW(validate_mover_effects(bad), core::InputError);
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// A LiDAR-only run of `duration_s` into a fresh directory `name` under the build tree.
GeneratorOptions lidar_run(const std::string& name, double duration_s, RealismProfile realism) {
  GeneratorOptions o;
  o.out_dir =
      (fs::path(RMGS_BINARY_DIR) / "test-sim-out" / (std::to_string(::getpid()) + "-" + name))
          .string();
  fs::remove_all(o.out_dir);
  o.duration_s = duration_s;
  o.camera = false;
  o.realism = std::move(realism);
  return o;
}

nlohmann::json read_manifest(const fs::path& dir) {
  return nlohmann::json::parse(read_file(dir / "manifest.json"));
}

// small_loop is a footpath: cars asked for place no mover, so neither mover file is
// written, and the manifest, which still says the effect was on, names neither.
TEST(Movers, NoMoverPlacedMeansNoMoverFilesAndNoneNamedInTheManifest) {
  const GeneratorOptions o =
      lidar_run("no-movers", 0.3, only_effects(realism_profile("typical"), {"traffic"}));
  const fs::path dir = o.out_dir;
  ASSERT_TRUE(any_movers(o.realism.movers));
  const GeneratorSummary sum = generate_dataset(make_preset("small_loop"), o);
  EXPECT_EQ(sum.lidar_mover_points, 0u);
  EXPECT_FALSE(fs::exists(dir / "movers.csv"));
  EXPECT_FALSE(fs::exists(dir / "mover_tracks.csv"));
  const nlohmann::json truth = read_manifest(dir)["realism"]["truth"]["movers"];
  EXPECT_TRUE(truth["movers"].empty());
  EXPECT_EQ(truth["lidar_points"], 0);
  EXPECT_FALSE(truth.contains("tracks"));
  EXPECT_FALSE(truth.contains("per_scan"));
  fs::remove_all(dir);
}

// The rows of a CSV file below its header (checked), each split at its commas.
std::vector<std::vector<std::string>> csv_rows(const fs::path& path, const std::string& header) {
  std::istringstream lines(read_file(path));
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, header) << path;
  std::vector<std::vector<std::string>> rows;
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    rows.emplace_back();
    for (std::string f; std::getline(fields, f, ',');)
      rows.back().push_back(f);
  }
  return rows;
}

// movers.csv has one row per LiDAR scan of the bag, with its stamp and its number of
// returns, and its mover returns add up to the manifest's; mover_tracks.csv holds the
// manifest's movers, each from its first to its last present time.
void expect_mover_records_match(const fs::path& dir, const std::string& bag_name) {
  const nlohmann::json manifest = read_manifest(dir);
  const nlohmann::json& truth = manifest["realism"]["truth"]["movers"];
  bag::DatasetConfig lidar_only = sim_dataset_config();
  lidar_only.camera_topic.clear();  // a bag without images
  bag::BagReader reader((dir / bag_name).string(), lidar_only);
  const auto scans = csv_rows(dir / "movers.csv", "stamp_ns,returns,mover_returns,fraction");
  std::size_t k = 0;
  std::uint64_t returns = 0, mover_returns = 0;
  while (auto p = reader.next()) {
    const auto* scan = std::get_if<sensors::LidarScan>(&*p);
    if (!scan) continue;
    ASSERT_LT(k, scans.size());
    const auto& row = scans[k++];
    ASSERT_EQ(row.size(), 4u);
    EXPECT_EQ(std::stoll(row[0]), scan->stamp) << k;
    // Shots without a return are written as zero points (LidarParams).
    const auto real = std::count_if(scan->points.begin(), scan->points.end(),
                                    [](const sensors::LidarPoint& q) { return q.x || q.y || q.z; });
    EXPECT_EQ(std::stoll(row[1]), real) << k;
    const double fraction = static_cast<double>(std::stoull(row[2])) / std::stoull(row[1]);
    EXPECT_NEAR(std::stod(row[3]), fraction, 1e-6) << k;
    returns += std::stoull(row[1]);
    mover_returns += std::stoull(row[2]);
  }
  EXPECT_EQ(k, scans.size());
  EXPECT_EQ(k, manifest["counts"]["lidar"].get<std::size_t>());
  EXPECT_EQ(returns, manifest["counts"]["lidar_points"].get<std::uint64_t>());
  EXPECT_EQ(mover_returns, truth["lidar_points"].get<std::uint64_t>());
  EXPECT_GT(mover_returns, 0u);

  std::map<std::uint32_t, std::pair<double, double>> present;  // id: first and last t
  for (const auto& row : csv_rows(dir / "mover_tracks.csv", "id,t_s,x,y,z,yaw_rad")) {
    ASSERT_EQ(row.size(), 6u);
    const double t = std::stod(row[1]);
    const auto [it, fresh] =
        present.try_emplace(static_cast<std::uint32_t>(std::stoul(row[0])), t, t);
    if (!fresh) it->second.second = t;
  }
  ASSERT_EQ(present.size(), truth["movers"].size());
  for (const nlohmann::json& m : truth["movers"]) {
    const auto it = present.find(m["id"].get<std::uint32_t>());
    ASSERT_NE(it, present.end()) << m["id"];
    EXPECT_NEAR(it->second.first, m["present_s"][0].get<double>(), 1e-4) << m["id"];
    EXPECT_NEAR(it->second.second, m["present_s"][1].get<double>(), 1e-4) << m["id"];
  }
}

TEST(Movers, SameSeedSameFilesAndTheMoverRecordsMatchTheBagAndTheManifest) {
  std::string first_bag, first_csv;
  for (int run = 0; run < 2; ++run) {
    const GeneratorOptions o = lidar_run(
        "movers-" + std::to_string(run), 1.0,
        only_effects(realism_profile("harsh"), {"pedestrians", "traffic", "parked_cars"}));
    const fs::path dir = o.out_dir;
    generate_dataset(make_preset("campus_loop"), o);
    const std::string bag = read_file(dir / "campus_loop.bag"), csv = read_file(dir / "movers.csv");
    if (run == 0) {
      expect_mover_records_match(dir, "campus_loop.bag");
      first_bag = bag;
      first_csv = csv;
    } else {
      EXPECT_TRUE(bag == first_bag);
      EXPECT_EQ(csv, first_csv);
    }
    fs::remove_all(dir);
  }
}

}  // namespace
}  // namespace rmgs::sim
