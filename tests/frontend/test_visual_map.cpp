// The visual map: point selection over a grid of cells from LiDAR points, free cells only,
// the capacity bound, and the drop of points rejected repeatedly.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "frontend/visual/visual_update.hpp"
#include "visual_test_scene.hpp"

using namespace rmgs;
using namespace rmgs::frontend;
using namespace rmgs::frontend::visual_test;

namespace {

struct Frame {
  NavState x;
  RenderOut img;
  std::vector<Vec3> lidar;
};

Frame frame_at(const Scene& s, const NavState& x) {
  return {x, render(s, rig_intrinsics(), camera_pose(x)),
          surface_points(s, rig_intrinsics(), camera_pose(x), 4)};
}

}  // namespace

TEST(VisualMap, OnePointPerCellAtTexturedLidarPoints) {
  const Scene scene = room_scene();
  const Frame f = frame_at(scene, state_at(Vec3::Zero(), Vec3::Zero()));
  VisualConfig cfg;
  VisualMap map(cfg);
  const PinholeCamera cam(rig_intrinsics(), rig_T_imu_camera());
  ImagePyramid pyr;
  pyr.build(f.img.image, cfg.pyramid_levels);
  const VisualMapAddStats st = map.add_frame(pyr, cam, f.x, f.lidar.data(), f.lidar.size());
  EXPECT_EQ(st.added, int(map.size()));
  EXPECT_GT(map.size(), 100u);
  EXPECT_LE(map.size(), 16u * 12u);  // 640×480 / 40 px cells
  std::set<int> cells;
  const core::SE3 T_cw = cam.T_camera_world(f.x);
  for (const VisualMapPoint& p : map.points()) {
    const Eigen::Vector2d u = cam.project(T_cw * p.p_world);
    EXPECT_TRUE(cells.insert(int(u.y()) / 40 * 16 + int(u.x()) / 40).second);
    // A LiDAR point of the frame, with the level-0 patch and the reference's exposure.
    EXPECT_TRUE(std::find(f.lidar.begin(), f.lidar.end(), p.p_world) != f.lidar.end());
    EXPECT_TRUE(p.level_mask & 1u);
    EXPECT_EQ(p.ref_inv_exposure, 1.0);
    EXPECT_NEAR(p.ref_depth, (T_cw * p.p_world).z(), 1e-9);
    // The stored window is the image around the projection; its centre holds the 8×8 patch.
    float patch[kPatchArea];
    ASSERT_TRUE(sample_patch(pyr.level(0), u.x(), u.y(), patch));
    const int c = (kRefSide - kPatchSize) / 2;
    EXPECT_NEAR(patch[3 * kPatchSize + 3], p.window(0)[(c + 3) * kRefSide + c + 3], 1e-3);
    EXPECT_NEAR(patch[7 * kPatchSize + 0], p.window(0)[(c + 7) * kRefSide + c], 1e-3);
  }
  // The same frame again: every cell with a point is taken.
  const VisualMapAddStats again = map.add_frame(pyr, cam, f.x, f.lidar.data(), f.lidar.size());
  EXPECT_EQ(again.added, 0);
  EXPECT_EQ(map.frame_index(), 2);
}

TEST(VisualMap, StaysWithinItsCapacityEvictingTheLeastRecentlySeen) {
  const Scene scene = room_scene();
  VisualConfig cfg;
  cfg.max_map_points = 150;
  VisualUpdate v(cfg, rig_intrinsics(), rig_T_imu_camera());
  int evicted = 0;
  for (int k = 0; k < 4; ++k) {
    const Frame f = frame_at(scene, state_at(Vec3(0, 0.3 * k, 0), Vec3(0, 0, 0.25 * k)));
    const VisualMapAddStats st = v.add_frame(f.img.image, f.x, f.lidar);
    EXPECT_LE(v.map().size(), 150u);
    evicted += st.evicted;
    // The frame's new points are all kept.
    int newest = 0;
    for (const VisualMapPoint& p : v.map().points())
      newest += p.created_frame == k;
    EXPECT_EQ(newest, st.added);
  }
  EXPECT_GT(evicted, 0);
  EXPECT_EQ(v.map().size(), 150u);
}

TEST(VisualMap, DropsPointsRejectedTooOften) {
  const Scene scene = room_scene();
  const NavState x = state_at(Vec3::Zero(), Vec3::Zero());
  const Frame f = frame_at(scene, x);
  VisualConfig cfg;
  cfg.max_consecutive_outliers = 2;
  VisualUpdate v(cfg, rig_intrinsics(), rig_T_imu_camera());
  v.add_frame(f.img.image, x, f.lidar);
  const std::size_t n = v.map().size();
  // The side walls and the floor repainted: their points become outliers, the rest holds.
  Scene repainted = scene;
  for (int k : {1, 2, 3})
    repainted.rects[std::size_t(k)].seed += 100;
  const RenderOut img = render(repainted, rig_intrinsics(), camera_pose(x));
  int outliers = 0;
  for (int k = 0; k < 2; ++k) {
    Belief b{x, prior_cov(0.01, Vec3::Constant(0.01), 0.01)};
    const VisualUpdateStats st = v.update(img.image, b);
    ASSERT_TRUE(st.applied) << int(st.outcome);
    EXPECT_GT(st.outliers, 5);
    EXPECT_LT(pos_err(b.x, x), 2e-3);
    if (k == 0) outliers = st.outliers;
    const VisualMapAddStats add = v.add_frame(img.image, b.x, {});
    EXPECT_EQ(add.dropped, k == 1 ? outliers : 0);
  }
  EXPECT_EQ(v.map().size(), n - std::size_t(outliers));
}
