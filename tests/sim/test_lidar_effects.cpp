// The real-sensor artefacts of LidarModel (sim/lidar_effects.hpp), each against a scene
// made for it, seen by a LiDAR at rest (the small_loop trajectory's first 2.5 s are static).
#include <gtest/gtest.h>

#include <tbb/global_control.h>
#include <algorithm>
#include <cmath>
#include <memory>
#include <utility>

#include "core/error.hpp"
#include "sim/lidar_model.hpp"
#include "sim/presets.hpp"
#include "sim/realism.hpp"

namespace rmgs::sim {
namespace {

constexpr sensors::TimeNs kStart = 1'700'000'000'000'000'000;
constexpr double kDeg = M_PI / 180.0;

struct Rig {
  SimPreset preset = make_preset("small_loop");
  Trajectory traj{preset.trajectory};
  core::SE3 T_s_l = traj.pose_scene(0) * preset.T_imu_lidar;  // at rest until 2.5 s
};

const Rig& rig() {
  static const Rig r;
  return r;
}

// The small_loop campus, built once for the tests that need real signs and markings.
const Scene& campus() {
  static const Scene scene = [] {
    CampusLayout l = rig().preset.layout;
    l.road_centerline = rig().traj.curve().sample(rig().preset.road_sample_spacing_m);
    return build_campus(l);
  }();
  return scene;
}

Material grey(float reflectivity) {
  Material m;
  m.kind = SurfaceKind::kClutter;  // style 0: reflectivity ±15 % texture
  m.reflectivity = reflectivity;
  return m;
}

Material road_sign() {
  Material m = grey(0.9f);
  m.pattern_seed = 3;  // clutter style 3: a road sign (retro-reflective stripes)
  return m;
}

// A scene of rectangles facing the LiDAR, given in its frame L at rest.
struct Targets {
  Scene scene;
  // The rectangle x = `x`, y in [y0, y1], z in [z0, z1] (L frame, metres).
  void plate(double x, double y0, double y1, double z0, double z1, const Material& m) {
    const std::uint32_t mat = scene.add_material(m);
    const auto at = [&](double y, double z) { return rig().T_s_l * Eigen::Vector3d(x, y, z); };
    scene.add_quad(at(y0, z0), at(y1, z0), at(y1, z1), at(y0, z1), {0, 0}, {1, 0}, {1, 1}, {0, 1},
                   mat);
  }
};

sensors::LidarScan scan_of(const Scene& scene, const LidarEffects& fx, std::int64_t index,
                           bool noise_free = true) {
  const RayCaster caster(scene);
  LidarParams params = rig().preset.lidar;
  params.effects = fx;
  const LidarModel lidar(caster, params, rig().preset.T_imu_lidar, 7, noise_free);
  return lidar.scan(rig().traj, kStart, index);
}

// Scan `index` without effects and with `fx`, shot for shot (same size, same order).
std::pair<sensors::LidarScan, sensors::LidarScan> without_and_with(const Scene& scene,
                                                                   const LidarEffects& fx,
                                                                   std::int64_t index) {
  std::pair<sensors::LidarScan, sensors::LidarScan> p{scan_of(scene, {}, index),
                                                      scan_of(scene, fx, index)};
  EXPECT_EQ(p.first.points.size(), p.second.points.size());
  return p;
}

Eigen::Vector3d xyz(const sensors::LidarPoint& p) {
  return {p.x, p.y, p.z};
}
bool is_zero(const sensors::LidarPoint& p) {
  return p.x == 0.f && p.y == 0.f && p.z == 0.f;
}
void expect_identical(const sensors::LidarScan& a, const sensors::LidarScan& b) {
  ASSERT_EQ(a.points.size(), b.points.size());
  for (std::size_t k = 0; k < a.points.size(); ++k) {
    ASSERT_EQ(a.points[k].x, b.points[k].x);
    ASSERT_EQ(a.points[k].y, b.points[k].y);
    ASSERT_EQ(a.points[k].z, b.points[k].z);
    ASSERT_EQ(a.points[k].intensity, b.points[k].intensity);
  }
}
double elevation_deg(const Eigen::Vector3d& p) {
  return std::asin(p.normalized().z()) / kDeg;
}

TEST(LidarEffects, BeamAcrossADepthEdgeReturnsARangeBetweenTheSurfaces) {
  Targets t;
  t.plate(5, -20, 20, 0, 20, grey(0.5f));     // upper half at 5 m: its edge at elevation 0
  t.plate(10, -40, 40, -40, 40, grey(0.5f));  // behind it, 10 m
  LidarEffects fx;
  fx.beam_divergence_deg = 1.0;
  const auto [ray, beam] = without_and_with(t.scene, fx, 2);
  int mixed = 0, returns = 0;
  for (std::size_t k = 0; k < ray.points.size(); ++k) {
    if (is_zero(ray.points[k])) continue;
    ++returns;
    const double x_ray = ray.points[k].x, x_beam = beam.points[k].x;
    // A ray sees exactly one of the surfaces.
    ASSERT_TRUE(std::abs(x_ray - 5) < 1e-3 || std::abs(x_ray - 10) < 1e-3) << x_ray;
    const double el = elevation_deg(xyz(ray.points[k]));
    if (std::abs(el) > 0.45) {  // the footprint (±0.4° sampled) lies on one surface
      EXPECT_EQ(x_beam, x_ray) << "elevation " << el;
      continue;
    }
    if (x_beam > 5.05 && x_beam < 9.95) ++mixed;
    EXPECT_GT(x_beam, 5 - 1e-3);
    EXPECT_LT(x_beam, 10 + 1e-3);
  }
  EXPECT_GT(returns, 20000);
  EXPECT_GT(mixed, 50);  // a 0.8°-tall band across the field of view
}

TEST(LidarEffects, DarkTargetReadsLongByTheBiasAWhiteOneDoesNot) {
  Targets t;
  t.plate(5, 0, 20, -20, 20, grey(0.05f));  // left: dark (Livox reflectivity ~6)
  t.plate(5, -20, 0, -20, 20, grey(1.0f));  // right: white (≥ 100 near the axis)
  LidarEffects fx;
  fx.dark_range_bias_m = 0.5;
  const auto [exact, biased] = without_and_with(t.scene, fx, 1);
  int dark = 0, white = 0;
  for (std::size_t k = 0; k < exact.points.size(); ++k) {
    const sensors::LidarPoint &a = exact.points[k], &b = biased.points[k];
    if (is_zero(a)) continue;
    ASSERT_EQ(a.intensity, b.intensity);
    const double excess = xyz(b).norm() - xyz(a).norm();
    // Linear from 0.5 m at reflectivity 0 to 0 at 100 (the rounding of the reported
    // reflectivity leaves ±2.5 mm).
    EXPECT_NEAR(excess, 0.5 * std::max(0.0, 1 - a.intensity / 100.0), 3e-3) << a.intensity;
    if (a.y > 0) {
      ++dark;
      EXPECT_GT(excess, 0.45);
    } else if (a.intensity >= 101) {
      ++white;
      EXPECT_NEAR(excess, 0.0, 1e-5);
    }
  }
  EXPECT_GT(dark, 5000);
  EXPECT_GT(white, 1000);
}

// Angle (deg) from the L-frame direction of p to the rectangle |y|, |z| <= h at x = d.
double angle_off_plate(const Eigen::Vector3d& p, double d, double h) {
  const Eigen::Vector3d q = p * (d / p.x());
  const Eigen::Vector3d nearest(d, std::clamp(q.y(), -h, h), std::clamp(q.z(), -h, h));
  return std::acos(std::clamp(p.normalized().dot(nearest.normalized()), -1.0, 1.0)) / kDeg;
}

TEST(LidarEffects, RetroReflectorBloomsWithinTheRadiusAndNotBeyond) {
  Targets t;
  t.plate(5, -0.3, 0.3, -0.3, 0.3, road_sign());  // 6.9° across, at 5 m
  t.plate(12, -40, 40, -40, 40, grey(0.5f));
  const double radius = 1.5;
  for (const bool on : {false, true}) {
    LidarEffects fx;
    fx.blooming_radius_deg = on ? radius : 0;
    int halo = 0, sign = 0, bright = 0;
    double widest = 0;
    for (std::int64_t s = 0; s < 10; ++s)
      for (const sensors::LidarPoint& p : scan_of(t.scene, fx, s).points) {
        if (is_zero(p) || p.x > 8) continue;  // the wall
        const double off = angle_off_plate(xyz(p), 5, 0.3);
        if (off < 1e-3) {
          ++sign;
          // Retro-reflectors report 151..255 only while the effect is on (a shot on the
          // sign that dropped out blooms from its neighbours instead).
          bright += p.intensity >= 151;
          continue;
        }
        ++halo;
        widest = std::max(widest, off);
        EXPECT_NEAR(p.x, 5, 0.1);                  // at the reflector's range
        EXPECT_LE(off, radius + 0.01);             // never beyond the radius
        EXPECT_LT(p.intensity, 0.2 * 255 + 1e-3);  // dimmer than the reflector
      }
    EXPECT_GT(sign, 1000);
    if (!on) {
      EXPECT_EQ(bright, 0);
      EXPECT_EQ(halo, 0);
      continue;
    }
    EXPECT_GT(bright, 0.97 * sign);
    EXPECT_GT(halo, 500);
    EXPECT_GT(widest, 0.8 * radius);
  }
}

TEST(LidarEffects, ScanHasTheRequestedSpuriousPointsWithinTheRangeBand) {
  Targets t;
  t.plate(30, -100, 100, -100, 100, grey(0.5f));  // every shot sees it, at >= 30 m
  LidarEffects fx;
  fx.spurious_points_per_scan = 200;
  fx.spurious_max_range_m = 5;
  const double min_range = rig().preset.lidar.min_range_m;
  int total = 0;
  for (std::int64_t s = 0; s < 10; ++s) {
    const sensors::LidarScan scan = scan_of(t.scene, fx, s, /*noise_free=*/false);
    int near = 0;
    for (const sensors::LidarPoint& p : scan.points) {
      if (is_zero(p) || p.x > 20) continue;
      ++near;
      EXPECT_GE(xyz(p).norm(), min_range);
      EXPECT_LE(xyz(p).norm(), 5.0);
      EXPECT_GE(p.intensity, 2.f);
      EXPECT_LE(p.intensity, 10.f);
    }
    EXPECT_NEAR(near, 200, 70) << "scan " << s;  // Poisson-like: σ ≈ 14
    total += near;
    if (s == 3) {  // seeded per scan: the same scan again is the same
      expect_identical(scan, scan_of(t.scene, fx, s, false));
    }
  }
  EXPECT_NEAR(total, 2000, 150);  // σ ≈ 45
}

TEST(LidarEffects, BodyRegionReturnsAtTheBodyRangeAndNothingElseDoes) {
  Targets t;
  t.plate(4, -40, 40, -40, 40, grey(0.5f));
  LidarEffects fx;
  fx.body_max_elevation_deg = -20;
  fx.body_half_azimuth_deg = 15;
  fx.body_range_m = 0.6;
  const std::int64_t index = 4;
  const sensors::LidarScan scan = scan_of(t.scene, fx, index);
  const LivoxPattern pattern(rig().preset.lidar.pattern);
  int body = 0;
  for (std::size_t k = 0; k < scan.points.size(); ++k) {
    const Eigen::Vector3d d = pattern.direction(index * 24000 + k);
    const bool inside =
        std::asin(d.z()) < -20 * kDeg && std::abs(std::atan2(d.y(), d.x())) < 15 * kDeg;
    const sensors::LidarPoint& p = scan.points[k];
    if (inside) {
      ++body;
      ASSERT_FALSE(is_zero(p));
      EXPECT_NEAR(xyz(p).norm(), 0.6, 1e-5);
      EXPECT_EQ(p.intensity, static_cast<float>(kBodyReflectivity));
    } else if (!is_zero(p)) {
      EXPECT_GT(xyz(p).norm(), 3.9);
    }
  }
  EXPECT_GT(body, 300);
}

TEST(LidarEffects, EffectsThatAreOffLeaveTheScanBitIdentical) {
  const Scene& scene = campus();
  LidarEffects off;  // parameters set, but every effect's switch at 0
  off.spurious_max_range_m = 5;
  off.body_max_elevation_deg = -30;
  off.body_half_azimuth_deg = 10;
  const sensors::LidarScan a = scan_of(scene, LidarEffects{}, 30, false);
  const sensors::LidarScan b = scan_of(scene, off, 30, false);
  expect_identical(a, b);
  // The campus's signs, lane markings and pole bands become retro-reflectors with blooming.
  LidarEffects bloom;
  bloom.blooming_radius_deg = 0.3;
  const auto retro = [](const sensors::LidarScan& s) {
    return std::count_if(s.points.begin(), s.points.end(),
                         [](const sensors::LidarPoint& p) { return p.intensity >= 151; });
  };
  EXPECT_EQ(retro(a), 0);
  EXPECT_GT(retro(scan_of(scene, bloom, 30, false)), 20);
}

TEST(LidarEffects, ScanWithEveryEffectDoesNotDependOnTheThreadCount) {
  const Scene& scene = campus();
  const LidarEffects fx = realism_profile("harsh").lidar;  // every effect on
  const sensors::LidarScan many = scan_of(scene, fx, 40, false);
  sensors::LidarScan one;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = scan_of(scene, fx, 40, false);
  }
  expect_identical(many, one);
}

TEST(LidarEffects, InvalidValuesAreRejected) {
  Targets t;
  t.plate(5, -1, 1, -1, 1, grey(0.5f));
  const RayCaster caster(t.scene);
  const auto make = [&](const LidarEffects& fx) {
    LidarParams params = rig().preset.lidar;
    params.effects = fx;
    return LidarModel(caster, params, rig().preset.T_imu_lidar, 1, true);
  };
  LidarEffects fx;
  fx.dark_range_bias_m = -0.1;
  EXPECT_THROW(make(fx), core::InputError);
  fx = {};
  fx.spurious_points_per_scan = 10;  // no range band
  EXPECT_THROW(make(fx), core::InputError);
  fx.spurious_max_range_m = 5;
  EXPECT_NO_THROW(make(fx));
  fx.body_max_elevation_deg = std::nan("");
  EXPECT_THROW(make(fx), core::InputError);
}

}  // namespace
}  // namespace rmgs::sim
