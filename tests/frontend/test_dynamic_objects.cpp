// Moving objects and the LiDAR front-end: free-space evidence removes the planes of a box
// that walked through a room once beams see through where it was, static planes survive it,
// and the pose tracked past the mover stays as good as without it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "frontend/lidar/free_space.hpp"
#include "frontend/lidar/voxel_map.hpp"
#include "frontend/lio/lio_update.hpp"
#include "moving_box_scene.hpp"

namespace rmgs::frontend {
namespace {

using core::Vec3;
using moving_box_test::Box;
using moving_box_test::Scene;

constexpr int kMovingScans = 50;        // 5 s at 10 Hz with the box walking
constexpr int kAfterScans = 15;         // then it is gone (through a door)
constexpr std::size_t kBeamStride = 4;  // one beam in four is cast (the front-end: ~1 in 20)

// The sensor drifts slowly through the room with a small yaw; 10 Hz scans.
core::SE3 sensor_pose(int k) {
  const double t = 0.1 * k;
  return {core::SO3::exp(Vec3(0, 0, 0.1 * std::sin(0.3 * t))),
          Vec3(-4 + 0.2 * t, 0.3 * std::sin(0.5 * t), 1.5)};
}

// A 0.6 × 0.6 × 1.2 m box (a cart) walking at (−0.2, 0.5) m/s: slow enough that its faces move by
// less than the association gate between scans, so its stale planes match its new points.
Box mover_at(int k) {
  const Vec3 c(4.2 - 0.02 * k, -2.5 + 0.05 * k, 0.6);
  return {c - Vec3(0.3, 0.3, 0.6), c + Vec3(0.3, 0.3, 0.6)};
}

struct Tracked {
  double max_pos_err_m = 0, max_rot_err_deg = 0;
  std::vector<core::SE3> estimates;
  std::size_t mover_planes = 0;   // planes left where the box walked, at the end
  std::size_t static_planes = 0;  // planes of the scene elsewhere
  FreeSpaceStats free_space;
};

bool in_swept_volume(const Vec3& p) {
  const Box first = mover_at(0), last = mover_at(kMovingScans - 1);
  const Vec3 lo = first.lo.cwiseMin(last.lo) - Vec3::Constant(0.1);
  const Vec3 hi = first.hi.cwiseMax(last.hi) + Vec3::Constant(0.1);
  return p.z() > 0.3 && (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
}

Tracked track(bool with_mover, bool rejection) {
  VoxelMapConfig vc;
  vc.free_space.enabled = rejection;
  VoxelMap map(vc);
  LioUpdateConfig lc;
  lc.robust_sigma = rejection ? lc.robust_sigma : 0;
  Scene scene;
  Tracked run;
  core::SE3 estimate = sensor_pose(0);
  for (int k = 0; k < kMovingScans + kAfterScans; ++k) {
    const core::SE3 truth = sensor_pose(k);
    scene.movers.clear();
    if (with_mover && k < kMovingScans) scene.movers.push_back(mover_at(k));
    std::mt19937 rng(100 + k);  // the same noise on the static scene in every run
    const std::vector<Vec3> world = moving_box_test::scan_world(scene, truth, 0.01, rng);
    std::vector<Vec3> imu;
    for (const Vec3& p : world)
      imu.push_back(truth.inverse() * p);
    const LioScan scan = prepare_lio_scan(imu, core::SE3(), lc);
    Belief b;
    if (k > 0) {
      // The prior: the last estimate moved by the true motion (a perfect IMU), so every
      // error is the LiDAR update's.
      const core::SE3 prior = estimate * (sensor_pose(k - 1).inverse() * truth);
      b.x.R_world_imu = prior.rotation();
      b.x.p_world_imu = prior.translation();
      b.P = StateCov::Identity() * 1e-4;
      b.P.block<3, 3>(kRot, kRot) = core::Mat3::Identity() * 1e-5;
      const LioUpdateStats st = lio_update(scan, map, lc, b);
      EXPECT_TRUE(st.accepted) << "scan " << k << ": " << st.reason;
      estimate = b.x.T_world_imu();
    } else {
      b.x.R_world_imu = truth.rotation();
      b.x.p_world_imu = truth.translation();
      b.P = StateCov::Identity() * 1e-8;
    }
    run.estimates.push_back(estimate);
    run.max_pos_err_m =
        std::max(run.max_pos_err_m, (estimate.translation() - truth.translation()).norm());
    run.max_rot_err_deg = std::max(
        run.max_rot_err_deg, estimate.rotation().boxminus(truth.rotation()).norm() * 180 / M_PI);
    std::vector<FreeSpaceRay> rays;
    for (std::size_t i = 0; i < world.size(); i += kBeamStride)
      rays.push_back({Vec3::Zero(), imu[i]});
    const FreeSpaceStats fs = map.update(world_voxel_points(scan, b), to_world(rays, estimate));
    run.free_space.rays += fs.rays;
    run.free_space.passes += fs.passes;
    run.free_space.planes_cleared += fs.planes_cleared;
    run.free_space.voxels_cleared += fs.voxels_cleared;
  }
  map.for_each_voxel([&](const VoxelKey&, const VoxelOctree& root) {
    root.for_each_node([&](const VoxelOctree& n) {
      if (n.has_plane())
        ++(in_swept_volume(n.plane().centre) ? run.mover_planes : run.static_planes);
    });
  });
  std::printf(
      "  mover %d, rejection %d: max error %.2f mm / %.4f°, planes left where the box walked "
      "%zu, elsewhere %zu, beams %zu, passes %zu, planes cleared %zu, voxels cleared %zu\n",
      int(with_mover), int(rejection), run.max_pos_err_m * 1e3, run.max_rot_err_deg,
      run.mover_planes, run.static_planes, run.free_space.rays, run.free_space.passes,
      run.free_space.planes_cleared, run.free_space.voxels_cleared);
  return run;
}

TEST(DynamicObjects, WalkingBoxLeavesTheMapAndDoesNotPullThePose) {
  const Tracked still = track(false, true);
  const Tracked plain = track(true, false);
  const Tracked guarded = track(true, true);
  // Without rejection the box's planes stay where it walked: the scene tests something.
  EXPECT_GT(plain.mover_planes, 5u);
  // With it most are gone; what stays are tiny line-like "planes" (one scan row in a 12 cm
  // cube) that no later beam crosses within their extent (docs/frontend.md, limits).
  EXPECT_LE(guarded.mover_planes, plain.mover_planes / 2);
  EXPECT_GT(guarded.free_space.planes_cleared, 0u);
  // Static planes are not seen through: the room keeps what it has without the mover.
  EXPECT_GE(guarded.static_planes, still.static_planes * 95 / 100);
  EXPECT_LT(still.free_space.planes_cleared, still.static_planes / 100 + 1);
  // The pull: how far the mover moves each estimate from the one tracked without it (the
  // static scene's noise is the same).
  const auto pull = [&](const Tracked& t) {
    double m = 0;
    for (std::size_t k = 0; k < t.estimates.size(); ++k)
      m = std::max(m, (t.estimates[k].translation() - still.estimates[k].translation()).norm());
    return m;
  };
  std::printf("  pull of the mover: %.2f mm without rejection, %.2f mm with it\n",
              pull(plain) * 1e3, pull(guarded) * 1e3);
  EXPECT_LT(guarded.max_pos_err_m, still.max_pos_err_m + 0.001);
}

TEST(FreeSpace, BeamThroughAPlaneCountsOnlyWhenItEndsBehindIt) {
  Plane wall;  // x = 2, a 0.5 m patch
  wall.normal = Vec3::UnitX();
  wall.centre = Vec3(2, 0.25, 0.25);
  wall.radius = 0.15;
  wall.is_plane = true;
  const Vec3 cube(2.25, 0.25, 0.25), o(0, 0.25, 0.25), u = Vec3::UnitX();
  EXPECT_TRUE(beam_sees_through(wall, cube, 0.25, o, u, 5.0, 0.3));    // returned from x = 5
  EXPECT_FALSE(beam_sees_through(wall, cube, 0.25, o, u, 2.02, 0.3));  // on the wall (noise)
  EXPECT_FALSE(beam_sees_through(wall, cube, 0.25, o, u, 1.5, 0.3));   // stopped before it
  // Beside the patch: crosses x = 2 farther than twice the radius from the centre.
  const Vec3 beside(0, 0.25 + 0.45, 0.25);
  EXPECT_FALSE(beam_sees_through(wall, Vec3(2.25, 0.75, 0.25), 0.25, beside, u, 5.0, 0.3));
  // A grazing beam that ends on the floor in front of the wall is not through it.
  EXPECT_FALSE(beam_sees_through(wall, cube, 0.25, o, Vec3(1, 0, -0.01).normalized(), 1.9, 0.3));
}

TEST(FreeSpace, HitResetsTheMissesAndDoubtfulPlanesAreNotMatched) {
  VoxelMapConfig vc;
  vc.free_space.clear_after_scans = 2;
  VoxelMap map(vc);
  std::vector<VoxelPoint> wall;  // a 0.3 m grid on x = 2.2 inside voxel (4, 0, 0)
  for (int i = 0; i < 9; ++i)
    wall.push_back(
        {Vec3(2.2, 0.05 + 0.15 * (i / 3), 0.05 + 0.15 * (i % 3)), core::Mat3::Identity() * 1e-6});
  map.update(wall);
  PlaneMatch m;
  const core::Mat3 cov = core::Mat3::Identity() * 1e-4;
  ASSERT_TRUE(map.match(Vec3(2.21, 0.25, 0.2), cov, &m));
  const std::vector<FreeSpaceRay> through = {{Vec3(0, 0.25, 0.2), Vec3(5, 0.25, 0.2)}};
  FreeSpaceStats st = map.update({}, through);
  EXPECT_EQ(st.passes, 1u);
  EXPECT_EQ(st.planes_cleared, 0u);  // one scan is not enough
  EXPECT_FALSE(map.match(Vec3(2.21, 0.25, 0.2), cov, &m)) << "in doubt: not matched";
  // A hit on the patch in the next scan clears the doubt, so a second miss is again the first.
  map.update({wall.front()});
  ASSERT_TRUE(map.match(Vec3(2.21, 0.25, 0.2), cov, &m));
  st = map.update({}, through);
  EXPECT_EQ(st.planes_cleared, 0u);
  st = map.update({}, through);
  EXPECT_EQ(st.planes_cleared, 1u);
  EXPECT_EQ(st.voxels_cleared, 1u);
  EXPECT_EQ(map.num_voxels(), 0u);
}

}  // namespace
}  // namespace rmgs::frontend
