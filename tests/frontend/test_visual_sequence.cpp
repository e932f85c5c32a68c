// The visual update over a short sequence walking towards the room's front wall: the map grows
// into new cells, reference patches are re-sampled once the view changed, and every frame's
// pose stays accurate from perturbed priors.
#include <gtest/gtest.h>

#include <cmath>

#include "frontend/visual/visual_update.hpp"
#include "visual_test_scene.hpp"

using namespace rmgs;
using namespace rmgs::frontend;
using namespace rmgs::frontend::visual_test;

TEST(VisualSequence, TracksAWalkWithRefreshedReferences) {
  constexpr double kDeg = M_PI / 180.0;
  const Scene scene = room_scene();
  const sensors::CameraIntrinsics K = rig_intrinsics();
  VisualUpdate v({}, K, rig_T_imu_camera());
  int refreshed = 0, added_later = 0;
  NavState est;
  for (int k = 0; k < 6; ++k) {
    const NavState truth =
        state_at(Vec3(0.2 * k, 0.04 * std::sin(k), 0.02 * k), Vec3(0, 0.004 * k, -0.015 * k));
    const RenderOut img = render(scene, K, camera_pose(truth));
    if (k == 0) {
      est = truth;
    } else {
      // The prior a LiDAR update might leave: 1–2 cm and 0.2–0.3° off, alternating.
      NavState prior = truth;
      const double s = (k % 2) ? 1.0 : -1.0;
      prior.p_world_imu += s * Vec3(0.015, -0.01, 0.008);
      prior.R_world_imu = prior.R_world_imu.boxplus(s * Vec3(0.002, 0.003, -0.004));
      Belief b{prior, prior_cov(0.5 * kDeg, Vec3::Constant(0.05), 0.05)};
      const VisualUpdateStats st = v.update(img.image, b);
      ASSERT_TRUE(st.applied) << k << " " << int(st.outcome);
      EXPECT_LT(pos_err(b.x, truth), 2e-3) << k;  // drift: new points carry the estimate
      EXPECT_LT(rot_err(b.x, truth), 0.03 * kDeg) << k;
      EXPECT_GT(st.used, 60) << k;
      est = b.x;
    }
    // World points as the front-end makes them: the LiDAR's points placed with the estimate.
    std::vector<Vec3> lidar = surface_points(scene, K, camera_pose(truth), 4);
    const core::SE3 T_est_truth = est.T_world_imu() * truth.T_world_imu().inverse();
    for (Vec3& p : lidar)
      p = T_est_truth * p;
    const VisualMapAddStats add = v.add_frame(img.image, est, lidar);
    refreshed += add.refreshed;
    if (k > 0) added_later += add.added;
  }
  EXPECT_GT(refreshed, 10);   // 1 m towards a 5 m wall: depth ratio past 1.2
  EXPECT_GT(added_later, 0);  // cells freed by the motion get new points
  EXPECT_LE(v.map().size(), std::size_t(v.config().max_map_points));
}
