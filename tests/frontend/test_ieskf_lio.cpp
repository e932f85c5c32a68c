// The IESKF update in information form against the linear Kalman filter, and the LiDAR
// update converging from a perturbed pose on a synthetic room scan.
#include <gtest/gtest.h>

#include <random>

#include "frontend/ieskf_update.hpp"
#include "frontend/lidar/voxel_map.hpp"
#include "frontend/lio/lio_update.hpp"

namespace rmgs::frontend {
namespace {

TEST(IeskfUpdate, LinearPositionMeasurementEqualsKalmanFilter) {
  Belief prior;
  prior.x.p_world_imu = core::Vec3(1, 2, 3);
  prior.P = StateCov::Identity() * 0.01;
  prior.P.block<3, 3>(kPos, kPos) << 0.04, 0.01, 0, 0.01, 0.09, 0.02, 0, 0.02, 0.25;
  prior.P.block<3, 3>(kPos, kVel) = core::Mat3::Identity() * 0.005;  // correlated velocity
  prior.P.block<3, 3>(kVel, kPos) = core::Mat3::Identity() * 0.005;
  const core::Vec3 z(1.2, 1.9, 3.3);
  const double sigma2 = 0.02;
  NormalEquations eq;
  for (int a = 0; a < 3; ++a) {
    PoseRow h = PoseRow::Zero();
    h(3 + a) = 1;  // ∂p_a/∂δp
    eq.add(h, z(a) - prior.x.p_world_imu(a), 1.0 / sigma2);
  }
  const IeskfStep s = ieskf_iterate(prior, prior.x, eq);
  ASSERT_TRUE(s.ok);
  // Kalman: K = P Hᵀ (H P Hᵀ + R)⁻¹ with H selecting the position.
  Eigen::Matrix<double, 3, kStateDim> H = Eigen::Matrix<double, 3, kStateDim>::Zero();
  H.block<3, 3>(0, kPos).setIdentity();
  const Eigen::Matrix<double, kStateDim, 3> K =
      prior.P * H.transpose() *
      (H * prior.P * H.transpose() + sigma2 * core::Mat3::Identity()).inverse();
  const StateVec dx = K * (z - prior.x.p_world_imu);
  EXPECT_LT((s.x.p_world_imu - (prior.x.p_world_imu + dx.segment<3>(kPos))).norm(), 1e-9);
  EXPECT_LT((s.x.v_world - dx.segment<3>(kVel)).norm(), 1e-9) << "correlated state moves too";
  const StateCov P_kf = (StateCov::Identity() - K * H) * prior.P;
  EXPECT_LT((ieskf_posterior(prior, eq) - P_kf).norm(), 1e-9);
  // A second iteration of a linear problem does not move (residuals re-evaluated at x1).
  NormalEquations eq2;
  for (int a = 0; a < 3; ++a) {
    PoseRow h = PoseRow::Zero();
    h(3 + a) = 1;
    eq2.add(h, z(a) - s.x.p_world_imu(a), 1.0 / sigma2);
  }
  EXPECT_LT(ieskf_iterate(prior, s.x, eq2).step_pos, 1e-9);
}

// A 12 × 8 × 3 m room with a few boxes: enough planes to constrain all six DoF.
std::vector<core::Vec3> room_points(std::mt19937& rng, double spacing) {
  std::vector<core::Vec3> out;
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  const auto face = [&](const core::Vec3& o, const core::Vec3& u, const core::Vec3& v, double lu,
                        double lv) {
    for (double a = 0; a <= lu; a += spacing)
      for (double b = 0; b <= lv; b += spacing)
        out.push_back(o + (a + jitter(rng) * spacing) * u + (b + jitter(rng) * spacing) * v);
  };
  const core::Vec3 X = core::Vec3::UnitX(), Y = core::Vec3::UnitY(), Z = core::Vec3::UnitZ();
  face({-6, -4, 0}, X, Y, 12, 8);  // floor
  face({-6, -4, 3}, X, Y, 12, 8);  // ceiling
  face({-6, -4, 0}, X, Z, 12, 3);  // walls
  face({-6, 4, 0}, X, Z, 12, 3);
  face({-6, -4, 0}, Y, Z, 8, 3);
  face({6, -4, 0}, Y, Z, 8, 3);
  face({2, -1, 0}, Y, Z, 1.5, 1.2);  // a box face across the room
  face({-3, 1, 0}, X, Z, 1.0, 1.5);
  return out;
}

// The map of `world` with exact points (1 cm σ), and a pose inside the room.
VoxelMap exact_map(const std::vector<core::Vec3>& world) {
  VoxelMap map;
  std::vector<VoxelPoint> vp;
  for (const auto& p : world)
    vp.push_back({p, core::Mat3::Identity() * 1e-4});
  map.update(vp);
  return map;
}

NavState room_pose() {
  NavState truth;
  truth.R_world_imu = core::SO3::exp(core::Vec3(0.02, -0.03, 0.4));
  truth.p_world_imu = core::Vec3(0.5, -0.3, 1.2);
  return truth;
}

TEST(LioUpdate, ConvergesFromPerturbedPose) {
  std::mt19937 rng(7);
  const std::vector<core::Vec3> world = room_points(rng, 0.08);
  const VoxelMap map = exact_map(world);
  const NavState truth = room_pose();
  const core::SE3 T_imu_lidar;  // identity extrinsic
  // The scan: points seen from the true pose (every third, with 1 cm noise), in I.
  std::normal_distribution<double> noise(0, 0.01);
  std::vector<core::Vec3> scan_imu;
  const core::SE3 T_iw = truth.T_world_imu().inverse();
  for (std::size_t i = 0; i < world.size(); i += 3)
    scan_imu.push_back(T_iw * world[i] + core::Vec3(noise(rng), noise(rng), noise(rng)));
  LioUpdateConfig c;
  const LioScan scan = prepare_lio_scan(scan_imu, T_imu_lidar, c);
  ASSERT_GT(scan.points_imu.size(), 500u);

  Belief b;
  b.x = truth;
  b.x.R_world_imu = truth.R_world_imu.boxplus(core::Vec3(0.01, -0.008, 0.015));  // ~1°
  b.x.p_world_imu += core::Vec3(0.08, -0.06, 0.04);
  b.P = StateCov::Identity() * 1e-4;
  b.P.block<3, 3>(kRot, kRot) = core::Mat3::Identity() * 1e-3;
  b.P.block<3, 3>(kPos, kPos) = core::Mat3::Identity() * 1e-2;
  const LioUpdateStats st = lio_update(scan, map, c, b);
  EXPECT_TRUE(st.accepted) << st.reason;
  EXPECT_GT(st.matched, scan.points_imu.size() / 2);
  std::printf("  %zu points, %zu matched, %d iterations, converged %d, rms %.4f m\n", st.points,
              st.matched, st.iterations, int(st.converged), st.rms_residual_m);
  const double rot_err_deg = b.x.R_world_imu.boxminus(truth.R_world_imu).norm() * 180 / M_PI;
  const double pos_err = (b.x.p_world_imu - truth.p_world_imu).norm();
  // From 11 cm / 1° off to 1.4 mm / 0.0045° (measured), bounded at about 3.5×.
  EXPECT_LT(pos_err, 0.005);
  EXPECT_LT(rot_err_deg, 0.015);
  // The posterior is tighter than the prior in the pose block.
  const double pos_trace = b.P.block<3, 3>(kPos, kPos).trace();
  EXPECT_LT(pos_trace, 0.3 * 3e-2);
}

// The LiDAR–IMU extrinsic is what moves when the pose is known (the IMU's prior is tight)
// and the points were placed in I with a wrong extrinsic: the update finds the correction.
TEST(LioUpdate, EstimatesTheExtrinsicWhenThePoseIsKnown) {
  std::mt19937 rng(11);
  const std::vector<core::Vec3> world = room_points(rng, 0.08);
  const VoxelMap map = exact_map(world);
  const NavState truth = room_pose();
  // True correction of the nominal extrinsic: 0.4° and 2 cm; the scan is placed with the
  // nominal, so each point is at ΔR⁻¹(p − Δt).
  const core::SE3 correction(core::SO3::exp(core::Vec3(0.004, -0.005, 0.003)),
                             core::Vec3(0.012, -0.015, 0.008));
  std::vector<core::Vec3> scan_imu;
  const core::SE3 T_iw = truth.T_world_imu().inverse();
  for (std::size_t i = 0; i < world.size(); i += 3)
    scan_imu.push_back(correction.inverse() * (T_iw * world[i]));
  LioUpdateConfig c;
  const LioScan scan = prepare_lio_scan(scan_imu, core::SE3(), c);
  const auto run = [&](bool estimate) {
    LioUpdateConfig cfg = c;
    cfg.estimate_extrinsic_rotation = cfg.estimate_extrinsic_translation = estimate;
    Belief b;
    b.x = truth;
    b.P = StateCov::Identity() * 1e-10;  // the pose and the rest known
    set_lidar_extrinsic_prior(cfg, &b);
    for (int k = 0; k < 3; ++k) {  // three scans of the same view
      Belief prior = b;
      prior.P.topLeftCorner<6, 6>() = core::Mat6::Identity() * 1e-10;
      EXPECT_TRUE(lio_update(scan, map, cfg, prior).accepted);
      b = prior;
    }
    return b.x;
  };
  const NavState est = run(true);
  const double rot_err_deg =
      est.lidar_rot_correction.boxminus(correction.rotation()).norm() * 180 / M_PI;
  const double pos_err = (est.lidar_pos_correction - correction.translation()).norm();
  std::printf("  extrinsic error after 3 scans: %.4f deg, %.2f mm (of 0.40 deg, 21 mm)\n",
              rot_err_deg, pos_err * 1e3);
  EXPECT_LT(rot_err_deg, 0.05);
  EXPECT_LT(pos_err, 0.004);
  const NavState fixed = run(false);
  EXPECT_EQ(fixed.lidar_rot_correction.log().norm(), 0.0);
  EXPECT_EQ(fixed.lidar_pos_correction.norm(), 0.0);
}

TEST(LioUpdate, RejectsScanThatMatchesNothing) {
  std::mt19937 rng(3);
  VoxelMap map;
  std::vector<VoxelPoint> vp;
  for (const auto& p : room_points(rng, 0.1))
    vp.push_back({p, core::Mat3::Identity() * 1e-4});
  map.update(vp);
  // Points 50 m away from the room.
  std::vector<core::Vec3> far;
  for (int i = 0; i < 200; ++i)
    far.push_back(core::Vec3(50 + 0.1 * i, 50, 1));
  LioUpdateConfig c;
  Belief b;
  const Belief before = b;
  const LioUpdateStats st = lio_update(prepare_lio_scan(far, core::SE3(), c), map, c, b);
  EXPECT_FALSE(st.accepted);
  EXPECT_EQ((b.x.p_world_imu - before.x.p_world_imu).norm(), 0.0);
}

TEST(LioUpdate, DownsamplingKeepsOnePointPerCube) {
  std::vector<core::Vec3> pts;
  for (int i = 0; i < 10; ++i)
    pts.push_back(core::Vec3(0.01 * i, 0.02, 0.03));  // all in one 0.1 m cube
  pts.push_back(core::Vec3(1.05, 0.05, 0.05));        // the centre of another
  LioUpdateConfig c;
  const LioScan s = prepare_lio_scan(pts, core::SE3(), c);
  ASSERT_EQ(s.points_imu.size(), 2u);
  EXPECT_EQ(s.cov_imu.size(), 2u);
  // The kept point of the first cube is the one nearest (0.05, 0.05, 0.05).
  bool found = false;
  for (const auto& p : s.points_imu)
    found = found || (p - core::Vec3(0.05, 0.02, 0.03)).norm() < 1e-12;
  EXPECT_TRUE(found);
}

}  // namespace
}  // namespace rmgs::frontend
