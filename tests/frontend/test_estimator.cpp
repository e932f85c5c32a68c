// The whole front-end on a short simulated walk (the simulator's small_loop, 9 s): both
// modes track the ground truth, and a corrupted IMU burst is detected and recovered from.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "bag/bag_reader.hpp"
#include "bag/dataset_config.hpp"
#include "eval/ate.hpp"
#include "frontend/estimator.hpp"
#include "sim/dataset_generator.hpp"
#include "sim/presets.hpp"
#include "storage/tum_trajectory.hpp"

namespace rmgs::frontend {
namespace {

namespace fs = std::filesystem;

struct Walk {
  fs::path dir = fs::path(RMGS_BINARY_DIR) / "test-frontend-out" / std::to_string(::getpid());
  sim::GeneratorSummary summary;
  sensors::SensorConfig rig;
  Walk() {
    fs::remove_all(dir);
    sim::GeneratorOptions o;
    o.out_dir = dir.string();
    o.duration_s = 9.0;  // 2.5 s at rest, then ~6 s of walking
    const sim::SimPreset p = sim::make_preset("small_loop");
    summary = sim::generate_dataset(p, o);
    rig = sensors::load_sensor_config((dir / "sensors.yaml").string());
  }
  ~Walk() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

const Walk& walk() {
  static const Walk w;
  return w;
}

// Runs the estimator over the walk's bag; `tamper` may edit each packet first.
template <class Tamper>
storage::TumTrajectory run(const FrontendConfig& cfg, EstimatorStatus* status, Tamper tamper) {
  const Walk& w = walk();
  bag::BagReader reader(w.summary.bag_path, sim::sim_dataset_config());
  Estimator est(cfg, w.rig);
  std::vector<FrontendFrame> frames;
  storage::TumTrajectory traj;
  while (auto p = reader.next()) {
    tamper(*p);
    est.push(*p, &frames);
  }
  est.finish(&frames);
  for (const auto& f : frames)
    traj.push_back({f.stamp, f.T_world_imu});
  *status = est.status();
  return traj;
}

double ate(const storage::TumTrajectory& est) {
  const auto gt = storage::read_tum_trajectory((walk().dir / "groundtruth.tum").string());
  return eval::compute_ate(gt, est).translation_m.rmse;
}

TEST(Estimator, TracksTheSimulatedWalkInBothModes) {
  for (FrontendMode mode : {FrontendMode::kLio, FrontendMode::kLivo}) {
    FrontendConfig cfg;
    cfg.mode = mode;
    EstimatorStatus st;
    const auto traj = run(cfg, &st, [](sensors::SensorPacket&) {});
    ASSERT_TRUE(st.initialized) << st.init_message;
    // 10 Hz updates from the end of initialization (0.5 s of static IMU) to the end.
    EXPECT_GT(traj.size(), 80u) << to_string(mode);
    EXPECT_EQ(st.recoveries, 0u);
    EXPECT_EQ(st.lio_rejected, 0u);
    if (mode == FrontendMode::kLivo) {
      EXPECT_GT(st.visual_applied, traj.size() / 2);
    }
    const double e = ate(traj);
    std::printf("  %s: %zu frames, ATE RMSE %.4f m, map %zu voxels (%.1f MiB)\n", to_string(mode),
                traj.size(), e, st.map_voxels, double(st.map_bytes) / (1 << 20));
    // Measured 1.2 mm (lio) and 0.9 mm (livo): 5 cm (the presets' target) passed a front-end
    // forty times worse.
    EXPECT_LT(e, 0.005) << to_string(mode);
  }
}

// A packet editor that puts 0.5 s of accelerometer readings 30 g off, 5 s into the walk.
auto corrupted_imu_burst() {
  return [first = core::TimeNs(0)](sensors::SensorPacket& p) mutable {
    auto* s = std::get_if<sensors::ImuSample>(&p);
    if (!s) return;
    if (first == 0) first = s->stamp;
    const double t = double(s->stamp - first) * 1e-9;
    if (t > 5.0 && t < 5.5) s->accel += Eigen::Vector3d(30, -20, 10);  // in g
  };
}

TEST(Estimator, RecoversFromACorruptedImuBurst) {
  // In the middle of the walk: the propagated prior runs away, the LiDAR update rejects it
  // or the speed check fires, and the estimator resets to the last good state instead of
  // diverging.
  FrontendConfig cfg;
  cfg.mode = FrontendMode::kLio;
  EstimatorStatus st;
  const auto traj = run(cfg, &st, corrupted_imu_burst());
  EXPECT_GT(st.recoveries, 0u) << "the burst went unnoticed";
  // Tracking resumes: the last second is close to the ground truth again.
  const auto gt = storage::read_tum_trajectory((walk().dir / "groundtruth.tum").string());
  storage::TumTrajectory before(traj.begin(), traj.begin() + traj.size() / 2);
  const eval::AteResult head = eval::compute_ate(gt, before);
  const eval::AteResult all = eval::compute_ate(gt, traj);
  std::printf("  recoveries %llu, rejected %llu, ATE first half %.3f m, all %.3f m\n",
              (unsigned long long)st.recoveries, (unsigned long long)st.lio_rejected,
              head.translation_m.rmse, all.translation_m.rmse);
  EXPECT_LT(all.translation_m.rmse, 0.5) << "the estimate drifted away";
  // The last second (well after the burst) is back on the ground truth.
  const auto& err = all.translation_errors_m;
  ASSERT_GT(err.size(), 10u);
  for (std::size_t i = err.size() - 10; i < err.size(); ++i)
    EXPECT_LT(err[i], 0.1) << "pose " << i << " of " << err.size();
  EXPECT_TRUE(traj.back().T_world_body.translation().allFinite());
}

// A reset while the camera calibration is being estimated puts it back to sensors.yaml's
// values and holds it there (visual.calibration.hold_after_reset): the estimate may be what
// made the front-end diverge (a LiDAR that constrains the attitude poorly, docs/frontend.md).
TEST(Estimator, AResetWhileTheCalibrationIsEstimatedHoldsItAtSensorsYaml) {
  for (bool hold : {true, false}) {
    FrontendConfig cfg;
    cfg.mode = FrontendMode::kLivo;
    cfg.visual.calibration.settle_s = 1.0;  // estimating well before the burst
    cfg.visual.calibration.hold_after_reset = hold;
    const Walk& w = walk();
    bag::BagReader reader(w.summary.bag_path, sim::sim_dataset_config());
    Estimator est(cfg, w.rig);
    std::vector<FrontendFrame> frames;
    auto tamper = corrupted_imu_burst();
    core::TimeNs first_imu = 0;
    while (auto p = reader.next()) {
      if (const auto* s = std::get_if<sensors::ImuSample>(&*p); s && first_imu == 0)
        first_imu = s->stamp;
      tamper(*p);
      est.push(*p, &frames);
    }
    est.finish(&frames);
    const EstimatorStatus& st = est.status();
    ASSERT_GT(st.recoveries, 0u) << "the burst went unnoticed: nothing was checked";
    const NavState& x = est.belief().x;
    const double moved_deg = x.camera_rot_correction.log().norm() * 180 / M_PI;
    const double moved_ms = std::abs(x.camera_time_correction_s) * 1e3;
    std::printf("  hold %d: recoveries %llu, held %d, correction %.4f deg %.3f ms\n", int(hold),
                (unsigned long long)st.recoveries, int(est.calibration_trace().held_at() != 0),
                moved_deg, moved_ms);
    EXPECT_EQ(est.calibration_trace().held_at() != 0, hold);
    if (hold) {
      // From the burst's first reset on (5-5.5 s in), not before.
      const double held_s = 1e-9 * double(est.calibration_trace().held_at() - first_imu);
      EXPECT_GT(held_s, 5.0);
      EXPECT_LT(held_s, 6.0);
      // Exactly the prior: held, so no later image moved it.
      EXPECT_EQ(moved_deg, 0.0);
      EXPECT_EQ(moved_ms, 0.0);
    } else {
      EXPECT_EQ(est.calibration_trace().held_at(), 0);
      EXPECT_GT(moved_deg + moved_ms, 0.0) << "the calibration was not estimated at all";
    }
  }
}

}  // namespace
}  // namespace rmgs::frontend
