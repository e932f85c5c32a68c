#include <gtest/gtest.h>

#include <tbb/global_control.h>
#include <algorithm>
#include <cmath>
#include <memory>
#include <set>

#include "sim/lidar_model.hpp"
#include "sim/presets.hpp"

namespace rmgs::sim {
namespace {

// One small_loop world shared by the tests of this file (building it is the slow part).
struct World {
  SimPreset preset = make_preset("small_loop");
  Trajectory traj{preset.trajectory};
  Scene scene;
  std::unique_ptr<RayCaster> caster;
  World() {
    preset.layout.road_centerline = traj.curve().sample(preset.road_sample_spacing_m);
    scene = build_campus(preset.layout);
    caster = std::make_unique<RayCaster>(scene);
  }
};

const World& world() {
  static const World w;
  return w;
}

constexpr sensors::TimeNs kStart = 1'700'000'000'000'000'000;

TEST(LivoxPattern, CoversTheAviaFieldOfViewAndKeepsFillingIt) {
  const LivoxPattern pattern;
  const int per_scan = 24000;
  // 20 x 20 histogram of the normalized angle-space disc.
  int hist[20][20] = {};
  double max_h = 0, max_v = 0;
  for (int n = 0; n < per_scan; ++n) {
    const Eigen::Vector2d p = pattern.normalized(n);
    ASSERT_LE(p.norm(), 1.0 + 1e-12);
    const Eigen::Vector3d d = pattern.direction(n);
    ASSERT_NEAR(d.norm(), 1.0, 1e-12);
    ASSERT_GT(d.x(), 0.0);
    max_h = std::max(max_h, std::abs(std::atan2(d.y(), d.x())) * 180 / M_PI);
    max_v = std::max(max_v, std::abs(std::asin(d.z())) * 180 / M_PI);
    ++hist[std::min(19, static_cast<int>((p.x() + 1) * 10))]
          [std::min(19, static_cast<int>((p.y() + 1) * 10))];
  }
  EXPECT_NEAR(max_h, 70.4 / 2, 1.0);
  EXPECT_NEAR(max_v, 77.2 / 2, 1.0);
  // Every cell well inside the disc is hit in one 100 ms scan.
  int inside = 0;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j) {
      const double x = (i + 0.5) / 10 - 1, y = (j + 0.5) / 10 - 1;
      if (std::hypot(x, y) > 0.9) continue;
      ++inside;
      EXPECT_GT(hist[i][j], 5) << "cell " << i << "," << j;
    }
  }
  EXPECT_GT(inside, 200);
  // Non-repetitive: ten scans cover far more fine (0.5°) cells than one.
  const auto fine_cells = [&](int scans) {
    std::set<std::pair<int, int>> cells;
    for (int n = 0; n < scans * per_scan; ++n) {
      const Eigen::Vector2d p = pattern.normalized(n);
      cells.emplace(static_cast<int>(std::floor(p.x() * 70)),
                    static_cast<int>(std::floor(p.y() * 77)));
    }
    return cells.size();
  };
  EXPECT_GT(fine_cells(10), 1.5 * fine_cells(1));
  EXPECT_EQ(pattern.line(6 * 17 + 4), 4);
}

// A no-return shot, written as the Livox driver writes it.
bool is_zero(const sensors::LidarPoint& p) {
  return p.x == 0.f && p.y == 0.f && p.z == 0.f;
}

TEST(LidarModel, ScanHas24kShotsWithOffsetsOverTheScanAndAllLines) {
  const World& w = world();
  const LidarModel lidar(*w.caster, w.preset.lidar, w.preset.T_imu_lidar, 1, false);
  EXPECT_EQ(lidar.points_per_scan(), 24000);
  LidarScanStats st;
  const sensors::LidarScan scan = lidar.scan(w.traj, kStart, 40, &st);
  EXPECT_EQ(scan.stamp, kStart + 40 * 100'000'000LL);
  EXPECT_EQ(st.shots, 24000u);
  EXPECT_EQ(st.no_hit + st.dropped + st.returned, st.shots);
  EXPECT_GT(st.returned, 12000u);  // part of the upper field of view sees sky
  EXPECT_GT(st.dropped, 0u);
  // Every shot is in the message, no-returns as zero points with reflectivity 0.
  ASSERT_EQ(scan.points.size(), 24000u);
  std::size_t zeros = 0;
  for (const auto& p : scan.points)
    if (is_zero(p)) {
      ++zeros;
      EXPECT_EQ(p.intensity, 0.f);
    }
  EXPECT_EQ(zeros, st.no_hit + st.dropped);
  LidarParams without = w.preset.lidar;
  without.zero_points_for_no_return = false;
  const LidarModel sparse(*w.caster, without, w.preset.T_imu_lidar, 1, false);
  EXPECT_EQ(sparse.scan(w.traj, kStart, 40).points.size(), st.returned);
  std::uint32_t min_off = UINT32_MAX, max_off = 0;
  std::set<int> lines;
  float min_i = 255, max_i = 0;
  for (const auto& p : scan.points) {
    min_off = std::min(min_off, p.offset_ns);
    max_off = std::max(max_off, p.offset_ns);
    lines.insert(p.ring);
    min_i = std::min(min_i, p.intensity);
    max_i = std::max(max_i, p.intensity);
    ASSERT_GE(p.intensity, 0.f);
    ASSERT_LE(p.intensity, 255.f);
  }
  EXPECT_LT(min_off, 1'000'000u);
  EXPECT_GT(max_off, 99'000'000u);
  EXPECT_LT(max_off, 100'000'000u);
  EXPECT_EQ(lines.size(), 6u);
  EXPECT_GT(max_i - min_i, 30.f);  // reflectivity varies with the surfaces
}

TEST(LidarModel, NoiseFreePointsLieOnTheSceneAtTheirOwnTimes) {
  const World& w = world();
  const LidarModel lidar(*w.caster, w.preset.lidar, w.preset.T_imu_lidar, 1, true);
  const std::int64_t k = 45;  // moving at ~2 m/s
  const sensors::LidarScan scan = lidar.scan(w.traj, kStart, k);
  ASSERT_GT(scan.points.size(), 10000u);
  int checked = 0, distorted = 0;
  const core::SE3 T_start =
      w.traj.pose_scene(core::to_seconds(scan.stamp - kStart)) * w.preset.T_imu_lidar;
  for (std::size_t i = 0; i < scan.points.size(); i += 37) {
    const auto& p = scan.points[i];
    if (is_zero(p)) continue;
    const double t = core::to_seconds(scan.stamp + p.offset_ns - kStart);
    const core::SE3 T = w.traj.pose_scene(t) * w.preset.T_imu_lidar;
    const Eigen::Vector3d p_l(p.x, p.y, p.z);
    const Eigen::Vector3d p_s = T * p_l;
    Ray ray;
    ray.origin = T.translation().cast<float>();
    ray.direction = (p_s - T.translation()).normalized().cast<float>();
    const Hit h = w.caster->cast(ray);
    ASSERT_TRUE(h.valid);
    const double r = p_l.norm();
    EXPECT_NEAR(h.distance, r, 1e-3 + 2e-6 * r) << "point " << i;
    ++checked;
    // With the scan-start pose instead, late points miss the surface: the scan is distorted.
    if ((T_start * p_l - p_s).norm() > 0.01) ++distorted;
  }
  EXPECT_GT(checked, 200);
  EXPECT_GT(distorted, checked / 4);
}

TEST(LidarModel, RangeNoiseHasTheConfiguredSigmaAndIsDeterministic) {
  const World& w = world();
  const LidarModel exact(*w.caster, w.preset.lidar, w.preset.T_imu_lidar, 3, true);
  const LidarModel noisy(*w.caster, w.preset.lidar, w.preset.T_imu_lidar, 3, false);
  const LidarModel noisy2(*w.caster, w.preset.lidar, w.preset.T_imu_lidar, 3, false);
  const auto a = exact.scan(w.traj, kStart, 5), b = noisy.scan(w.traj, kStart, 5);
  const auto c = noisy2.scan(w.traj, kStart, 5);
  // Same seed: same shots returned and same values.
  ASSERT_EQ(b.points.size(), c.points.size());
  for (std::size_t i = 0; i < b.points.size(); ++i) {
    ASSERT_EQ(b.points[i].x, c.points[i].x);
    ASSERT_EQ(b.points[i].offset_ns, c.points[i].offset_ns);
  }
  // Dropouts do not depend on noise, so the points pair up by offset.
  ASSERT_EQ(a.points.size(), b.points.size());
  double sum2 = 0;
  int n = 0;
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    ASSERT_EQ(a.points[i].offset_ns, b.points[i].offset_ns);
    ASSERT_EQ(is_zero(a.points[i]), is_zero(b.points[i]));
    if (is_zero(a.points[i])) continue;
    const double ra = std::sqrt(a.points[i].x * a.points[i].x + a.points[i].y * a.points[i].y +
                                a.points[i].z * a.points[i].z);
    const double rb = std::sqrt(b.points[i].x * b.points[i].x + b.points[i].y * b.points[i].y +
                                b.points[i].z * b.points[i].z);
    sum2 += (rb - ra) * (rb - ra);
    ++n;
  }
  EXPECT_NEAR(std::sqrt(sum2 / n), w.preset.lidar.range_noise_m, 0.002);
}

TEST(LidarModel, ScanDoesNotDependOnTheThreadCount) {
  const World& w = world();
  const LidarModel lidar(*w.caster, w.preset.lidar, w.preset.T_imu_lidar, 4, false);
  const sensors::LidarScan many = lidar.scan(w.traj, kStart, 50);
  sensors::LidarScan one;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = lidar.scan(w.traj, kStart, 50);
  }
  ASSERT_EQ(many.points.size(), one.points.size());
  for (std::size_t i = 0; i < one.points.size(); ++i) {
    ASSERT_EQ(many.points[i].x, one.points[i].x);
    ASSERT_EQ(many.points[i].y, one.points[i].y);
    ASSERT_EQ(many.points[i].z, one.points[i].z);
    ASSERT_EQ(many.points[i].intensity, one.points[i].intensity);
  }
}

}  // namespace
}  // namespace rmgs::sim
