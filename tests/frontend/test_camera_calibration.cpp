// The online camera calibration: its Jacobian, its rows in the normal equations, the prior,
// the configuration, and the trace.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "core/config_node.hpp"
#include "core/error.hpp"
#include "frontend/ieskf_update.hpp"
#include "frontend/visual/camera_calibration.hpp"
#include "frontend/visual/rolling_shutter.hpp"
#include "frontend/visual/visual_config.hpp"
#include "visual_test_scene.hpp"

using namespace rmgs;
using namespace rmgs::frontend;
using namespace rmgs::frontend::visual_test;

namespace {

// A state with a non-trivial calibration correction, velocity and a camera that sees p_w.
NavState calibrated_state() {
  NavState x = state_at(Vec3(0.4, -0.2, 0.1), Vec3(0.1, -0.2, 0.3));
  x.v_world = Vec3(1.5, -0.4, 0.2);
  x.camera_rot_correction = core::SO3::exp(Vec3(0.004, -0.007, 0.002));
  x.camera_pos_correction = Vec3(0.01, -0.02, 0.005);
  x.camera_time_correction_s = 0.003;
  return x;
}

}  // namespace

TEST(CameraCalibration, JacobianMatchesFiniteDifferences) {
  const PinholeCamera nominal(rig_intrinsics(), rig_T_imu_camera());
  const NavState x = calibrated_state();
  const Vec3 omega(0.2, -0.5, 0.9);
  const Vec3 p_w = camera_pose(x) * Vec3(0.5, -0.3, 3.0);
  // The pixel of p_w as the state says: calibration applied, pose moved by the time offset
  // (scheduled at 0, so dt0 = x.camera_time_correction_s).
  const auto pixel = [&](const NavState& s) {
    const PinholeCamera cam = nominal.corrected(s);
    const RowPoses rows(cam, RowMotion{0, omega, 0}, s);
    return cam.project(cam.T_camera_imu() * rows.at(p_w).p_i);
  };
  const PinholeCamera cam = nominal.corrected(x);
  const RowPoint row = RowPoses(cam, RowMotion{0, omega, 0}, x).at(p_w);
  const Vec3 p_c = cam.T_camera_imu() * row.p_i;
  const Mat26 J =
      cam.pose_jacobian(row.p_i, p_c, cam.T_camera_imu().rotation().matrix() * row.R_iw);
  const Mat27 Jc = cam.calibration_jacobian(p_c, J, omega, x.v_world);
  for (int k = 0; k < kCamDim; ++k) {
    StateVec d = StateVec::Zero();
    const double h = 1e-6;
    d(kCamRot + k) = h;
    const Eigen::Vector2d num = (pixel(x.boxplus(d)) - pixel(x.boxplus(-d))) / (2 * h);
    // The time column neglects the O(ω dt) turn of the perturbation frame over dt0 (3 ms).
    const double tol = k == 6 ? 2e-2 : 1e-4;
    EXPECT_NEAR((num - Jc.col(k)).norm(), 0, tol * (1 + num.norm())) << k;
    EXPECT_GT(num.norm(), 1.0) << k;  // every part moves the pixel: the test can fail
  }
}

TEST(CameraCalibration, CorrectedCameraStartsFromTheNominal) {
  const PinholeCamera nominal(rig_intrinsics(), rig_T_imu_camera());
  const NavState x = calibrated_state();
  const PinholeCamera once = nominal.corrected(x), twice = once.corrected(x);
  const core::SE3 expected = rig_T_imu_camera() * x.camera_correction();
  EXPECT_LT((once.T_imu_camera().translation() - expected.translation()).norm(), 1e-12);
  EXPECT_LT((twice.T_imu_camera().translation() - expected.translation()).norm(), 1e-12);
  EXPECT_LT(twice.T_imu_camera().rotation().boxminus(expected.rotation()).norm(), 1e-12);
}

TEST(CameraCalibration, RowsWithCalibrationEqualTheDenseRow) {
  PoseRow h;
  h << 1, -2, 3, 0.5, -0.25, 2;
  CalibRow hc;
  hc << 0.3, -0.1, 0.7, 2, -1, 0.5, 40;
  NormalEquations eq;
  eq.add(h, 1.5, 2.0, 0.8, hc);
  StateVec dense = StateVec::Zero();
  dense.head<6>() = h.transpose();
  dense(kExpo) = 0.8;
  dense.segment<kCamDim>(kCamRot) = hc.transpose();
  EXPECT_LT((eq.A - 2.0 * dense * dense.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((eq.b - 2.0 * 1.5 * dense).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_DOUBLE_EQ(eq.weighted_sq, 2.0 * 1.5 * 1.5);
}

TEST(CameraCalibration, PriorSetsOnlyTheEstimatedParts) {
  Belief b;
  b.P = StateCov::Identity() * 0.5;
  b.P(kCamRot, kPos) = b.P(kPos, kCamRot) = 0.1;
  b.x.camera_time_correction_s = 0.2;
  CameraCalibrationConfig c;
  c.estimate_rotation = true;
  c.estimate_translation = false;
  set_calibration_prior(c, &b);
  const double rot = c.prior_rotation_deg * M_PI / 180;
  EXPECT_DOUBLE_EQ(b.P(kCamRot, kCamRot), rot * rot);
  EXPECT_DOUBLE_EQ(b.P(kCamPos, kCamPos), kFixedCalibrationVariance);
  EXPECT_DOUBLE_EQ(b.P(kCamTime, kCamTime), 1e-6 * c.prior_time_offset_ms * c.prior_time_offset_ms);
  EXPECT_EQ(b.P(kCamRot, kPos), 0.0);
  EXPECT_EQ(b.P(kPos, kCamRot), 0.0);
  EXPECT_EQ(b.P(kPos, kPos), 0.5);  // the rest is untouched
  EXPECT_EQ(b.x.camera_time_correction_s, 0.0);
}

TEST(CameraCalibration, ConfigParsesAndRejects) {
  const auto node = [](const std::string& y) { return core::ConfigNode::from_string(y, "<test>"); };
  const CameraCalibrationConfig d = parse_camera_calibration_config(node("{}"));
  EXPECT_TRUE(d.estimate_rotation);
  EXPECT_FALSE(d.estimate_translation);
  EXPECT_TRUE(d.estimate_time_offset);
  EXPECT_EQ(d.settle_s, 5.0);
  EXPECT_TRUE(d.hold_after_reset);
  const VisualConfig v = parse_visual_config(
      node("calibration:\n  estimate_rotation: false\n  prior_time_offset_ms: 20\n  settle_s: 0\n"
           "  hold_after_reset: false"));
  EXPECT_FALSE(v.calibration.estimate_rotation);
  EXPECT_EQ(v.calibration.prior_time_offset_ms, 20);
  EXPECT_EQ(v.calibration.settle_s, 0.0);
  EXPECT_FALSE(v.calibration.hold_after_reset);
  EXPECT_THROW(parse_camera_calibration_config(node("hold_after_reset: sometimes")),
               core::ConfigError);
  EXPECT_THROW(parse_camera_calibration_config(node("settle_s: -1")), core::ConfigError);
  EXPECT_THROW(parse_camera_calibration_config(node("estimate_rotaton: true")), core::ConfigError);
  EXPECT_THROW(parse_camera_calibration_config(node("prior_rotation_deg: 0")), core::ConfigError);
  CameraCalibrationConfig bad;
  bad.prior_time_offset_ms = -1;
  EXPECT_THROW(validate(bad), std::invalid_argument);
}

TEST(CameraCalibration, TraceKeepsOneSamplePerPeriodAndTheLatest) {
  CameraCalibrationTrace trace(1.0);
  Belief b;
  b.P = StateCov::Identity() * 1e-6;
  for (int k = 0; k <= 25; ++k) {
    b.x.stamp = core::TimeNs(k) * 100'000'000;  // 10 Hz for 2.5 s
    b.x.camera_time_correction_s = 1e-4 * k;
    trace.add(calibration_sample(b, rig_T_imu_camera(), 2'000'000));
  }
  ASSERT_EQ(trace.samples().size(), 3u);  // 0, 1 and 2 s
  EXPECT_NEAR(trace.latest().time_offset_ms, 2.0 + 2.5, 1e-9);
  EXPECT_NEAR(trace.latest().sigma_time_offset_ms, 1.0, 1e-9);
  const std::string path = ::testing::TempDir() + "/calib_trace.csv";
  write_calibration_csv(path, trace);
  std::ifstream in(path);
  std::string line;
  int lines = 0;
  while (std::getline(in, line))
    ++lines;
  EXPECT_EQ(lines, 1 + 4);  // header, three samples and the latest
  std::remove(path.c_str());
  EXPECT_THROW(write_calibration_csv("/nonexistent-dir/x.csv", trace), core::InputError);
}
