// The realism profile's IMU errors (imu_errors.hpp): scale factors, misalignment, turn-on
// biases and vibration, each as drawn, and nothing at all when every option is 0.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <variant>
#include <vector>

#include <unistd.h>

#include "bag/bag_reader.hpp"
#include "core/error.hpp"
#include "sim/dataset_generator.hpp"
#include "sim/imu_model.hpp"
#include "sim/presets.hpp"

namespace rmgs::sim {
namespace {

constexpr double kDeg = M_PI / 180;
constexpr sensors::TimeNs kStart = 1'700'000'000'000'000'000;
constexpr std::uint64_t kSeed = 11;

ImuParams params() {
  return make_preset("small_loop").imu;
}

TrajectoryState state(double t, const Eigen::Vector3d& rate, const Eigen::Vector3d& accel) {
  TrajectoryState s;
  s.t = t;
  s.angular_velocity = rate;
  s.acceleration = accel;
  return s;
}

Eigen::Vector3d accel_mps2(const sensors::ImuSample& s) {
  return s.unit == sensors::AccelUnit::kG ? Eigen::Vector3d(s.accel * sensors::kStandardGravity)
                                          : s.accel;
}

// Every magnitude of a per-axis draw is (0.5-1.5)× its option.
void expect_about(const Eigen::Vector3d& v, double option) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(std::abs(v[i]), 0.5 * option);
    EXPECT_LE(std::abs(v[i]), 1.5 * option);
  }
}

TEST(ImuErrors, AllZeroGiveBitIdenticalSamples) {
  const SimPreset preset = make_preset("small_loop");
  const Trajectory traj(preset.trajectory);
  ImuErrors zero;
  zero.vibration_frequency_hz = 30;  // a band without an amplitude vibrates nothing
  zero.vibration_bandwidth_hz = 10;
  ImuModel plain(preset.imu, kSeed, false), with(preset.imu, kSeed, false, zero);
  EXPECT_FALSE(with.errors().active);
  for (int k = 0; k < 2000; ++k) {
    const TrajectoryState s = traj.state(k * 0.005);
    const sensors::ImuSample a = plain.measure(s, kStart + k), b = with.measure(s, kStart + k);
    ASSERT_EQ(a.gyro, b.gyro) << k;
    ASSERT_EQ(a.accel, b.accel) << k;
  }
}

TEST(ImuErrors, ConstantRateAndForceReadScaledByOnePlusSPerAxis) {
  ImuErrors e;
  e.gyro_scale_error = 0.003;
  e.accel_scale_error = 0.005;
  ImuModel imu(params(), kSeed, /*noise_free=*/true, e);
  const RealizedImuErrors& r = imu.errors();
  expect_about(r.gyro_scale, 0.003);
  expect_about(r.accel_scale, 0.005);
  const Eigen::Vector3d w(1.0, -2.0, 0.5), a(1.0, 2.0, 3.0);
  const sensors::ImuSample s = imu.measure(state(0, w, a), kStart);
  const Eigen::Vector3d f = a - kGravityWorld;  // level IMU: specific force
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(s.gyro[i], (1 + r.gyro_scale[i]) * w[i], 1e-12) << i;
    EXPECT_NEAR(accel_mps2(s)[i], (1 + r.accel_scale[i]) * f[i], 1e-12) << i;
    EXPECT_GT(std::abs(s.gyro[i] - w[i]), 0.4 * 0.003 * std::abs(w[i])) << i;
  }
}

TEST(ImuErrors, MisalignmentCouplesAxesByTheDrawnMatrix) {
  ImuErrors e;
  e.axis_misalignment_deg = 0.1;
  ImuModel imu(params(), kSeed, true, e);
  const RealizedImuErrors& r = imu.errors();
  for (int i = 0; i < 3; ++i) {  // each sensing axis is a unit vector exactly 0.1° off e_i
    EXPECT_NEAR(r.gyro_axes.row(i).norm(), 1, 1e-12);
    EXPECT_NEAR(std::acos(r.gyro_axes(i, i)), 0.1 * kDeg, 1e-9);
    EXPECT_NEAR(std::acos(r.accel_axes(i, i)), 0.1 * kDeg, 1e-9);
  }
  EXPECT_FALSE(r.gyro_axes.isApprox(r.accel_axes, 1e-9));  // drawn per sensor
  // A rate about x alone shows on y and z by the matrix's first column.
  const sensors::ImuSample s = imu.measure(state(0, Eigen::Vector3d(2, 0, 0), {0, 0, 0}), kStart);
  EXPECT_NEAR(s.gyro.x(), 2 * r.gyro_axes(0, 0), 1e-12);
  EXPECT_NEAR(s.gyro.y(), 2 * r.gyro_axes(1, 0), 1e-12);
  EXPECT_NEAR(s.gyro.z(), 2 * r.gyro_axes(2, 0), 1e-12);
  EXPECT_GT(std::hypot(s.gyro.y(), s.gyro.z()), 2 * 0.1 * kDeg * 0.1);  // not decoupled
}

TEST(ImuErrors, MeanReadingAtRestShowsTheTurnOnBias) {
  ImuErrors e;
  e.turn_on_gyro_bias_dps = 0.1;
  e.turn_on_accel_bias_mps2 = 0.02;
  const ImuParams p = params();
  ImuModel noisy(p, kSeed, false, e), clean(p, kSeed, true);
  const RealizedImuErrors& r = noisy.errors();
  expect_about(r.turn_on_gyro_bias, 0.1 * kDeg);
  expect_about(r.turn_on_accel_bias, 0.02);
  const int n = 4000;  // 20 s at rest
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero(), accel = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) {
    const TrajectoryState s = state(k * 0.005, {0, 0, 0}, {0, 0, 0});
    const sensors::ImuSample a = noisy.measure(s, kStart + k), b = clean.measure(s, kStart + k);
    gyro += (a.gyro - b.gyro) / n;
    accel += (accel_mps2(a) - accel_mps2(b)) / n;
  }
  // Less the preset's initial bias, the mean is the turn-on bias to within the noise
  // (white ~1e-4 rad/s and 6e-4 m/s² over n, random walk ~1e-4 and 1.5e-3).
  EXPECT_LT((gyro - p.initial_gyro_bias - r.turn_on_gyro_bias).norm(), 4e-4);
  EXPECT_LT((accel - p.initial_accel_bias - r.turn_on_accel_bias).norm(), 4e-3);
}

// |DFT|² of x at bins 0 .. n/2.
std::vector<double> power_spectrum(const std::vector<double>& x) {
  const std::size_t n = x.size();
  std::vector<double> p(n / 2 + 1);
  for (std::size_t k = 0; k < p.size(); ++k) {
    std::complex<double> sum = 0;
    for (std::size_t i = 0; i < n; ++i)
      sum += x[i] * std::polar(1.0, -2 * M_PI * static_cast<double>(k * i % n) / n);
    p[k] = std::norm(sum);
  }
  return p;
}

TEST(ImuErrors, VibrationHasTheRequestedRmsAndItsSpectrumLiesInTheBand) {
  ImuErrors e;
  e.vibration_accel_rms_mps2 = 0.3;
  e.vibration_gyro_rms_dps = 0.5;
  e.vibration_frequency_hz = 30;
  e.vibration_bandwidth_hz = 10;
  const ImuParams p = params();
  ImuModel shaken(p, kSeed, true, e), still(p, kSeed, true);
  const int n = 4000;  // 20 s: 0.05 Hz bins
  std::vector<std::vector<double>> gyro(3, std::vector<double>(n)), accel = gyro;
  for (int k = 0; k < n; ++k) {
    const TrajectoryState s = state(k / p.rate_hz, {0.1, 0, 0}, {0, 0, 0});
    const sensors::ImuSample a = shaken.measure(s, kStart + k), b = still.measure(s, kStart + k);
    for (int i = 0; i < 3; ++i) {
      gyro[i][k] = a.gyro[i] - b.gyro[i];
      accel[i][k] = accel_mps2(a)[i] - accel_mps2(b)[i];
    }
  }
  const auto check = [&](const std::vector<double>& x, double rms, const char* what) {
    double ss = 0, mean = 0;
    for (double v : x)
      ss += v * v, mean += v / n;
    EXPECT_NEAR(std::sqrt(ss / n), rms, 0.03 * rms) << what;
    EXPECT_LT(std::abs(mean), 0.02 * rms) << what;  // no bias from the vibration
    const std::vector<double> spec = power_spectrum(x);
    double in_band = 0, total = 0;
    std::size_t peak = 0;
    for (std::size_t k = 0; k < spec.size(); ++k) {
      const double f = k * p.rate_hz / n;
      total += spec[k];
      if (f >= 25 && f <= 35) in_band += spec[k];
      if (spec[k] > spec[peak]) peak = k;
    }
    EXPECT_GT(in_band / total, 0.98) << what;
    EXPECT_GE(peak * p.rate_hz / n, 25) << what;
    EXPECT_LE(peak * p.rate_hz / n, 35) << what;
  };
  for (int i = 0; i < 3; ++i) {
    check(gyro[i], 0.5 * kDeg, "gyro");
    check(accel[i], 0.3, "accel");
  }
}

TEST(ImuErrors, DrawsAreSeededAndIndependentOfTheOtherOptions) {
  ImuErrors all;
  all.gyro_scale_error = all.accel_scale_error = 0.003;
  all.axis_misalignment_deg = 0.1;
  all.turn_on_gyro_bias_dps = 0.1;
  all.vibration_gyro_rms_dps = 0.5;
  all.vibration_frequency_hz = 30;
  all.vibration_bandwidth_hz = 10;
  ImuErrors scale_only;
  scale_only.gyro_scale_error = 0.003;
  const RealizedImuErrors a = draw_imu_errors(all, kSeed, 200);
  EXPECT_EQ(draw_imu_errors(scale_only, kSeed, 200).gyro_scale, a.gyro_scale);
  EXPECT_EQ(draw_imu_errors(all, kSeed, 200).gyro_matrix, a.gyro_matrix);
  EXPECT_NE(draw_imu_errors(all, kSeed + 1, 200).gyro_scale, a.gyro_scale);
}

TEST(ImuErrors, InvalidOptionsAreRefused) {
  ImuErrors e;
  e.vibration_gyro_rms_dps = 0.5;  // an amplitude without a band
  EXPECT_THROW(draw_imu_errors(e, kSeed, 200), core::InputError);
  e.vibration_frequency_hz = 98;  // beyond 200 Hz's Nyquist band
  e.vibration_bandwidth_hz = 10;
  EXPECT_THROW(draw_imu_errors(e, kSeed, 200), core::InputError);
  ImuErrors s;
  s.accel_scale_error = 0.5;
  EXPECT_THROW(draw_imu_errors(s, kSeed, 200), core::InputError);
}

TEST(ImuErrors, GeneratorAppliesThemAndTheManifestRecordsThem) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::path(RMGS_BINARY_DIR) / "test-sim-out" / (std::to_string(::getpid()) + "-imu-errors");
  fs::remove_all(dir);
  GeneratorOptions o;
  o.out_dir = dir.string();
  o.duration_s = 0.2;
  o.realism = only_effects(realism_profile("typical"), {"imu_scale", "imu_turn_on_bias"});
  const SimPreset preset = apply_overrides(make_preset("small_loop"), o);
  generate_dataset(preset, o);
  const Trajectory traj(preset.trajectory);
  // The bag's samples are the errors' model's, noise included (same seed, same streams).
  ImuModel expected(preset.imu, preset.seed, false, o.realism.imu);
  bag::BagReader reader((dir / "small_loop.bag").string(), sim_dataset_config());
  int k = 0;
  while (auto p = reader.next()) {
    const auto* s = std::get_if<sensors::ImuSample>(&*p);
    if (!s) continue;
    const sensors::ImuSample want = expected.measure(traj.state(k * 0.005), s->stamp);
    EXPECT_NEAR((s->gyro - want.gyro).norm(), 0, 1e-9) << k;
    EXPECT_NEAR((s->accel - want.accel).norm(), 0, 1e-9) << k;
    ++k;
  }
  EXPECT_EQ(k, 41);
  std::ifstream f(dir / "manifest.json");
  const nlohmann::json truth = nlohmann::json::parse(f)["realism"]["truth"]["imu"];
  const RealizedImuErrors& r = expected.errors();
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(truth["gyro_scale_factors"][i].get<double>(), 1 + r.gyro_scale[i]);
    EXPECT_DOUBLE_EQ(truth["turn_on_accel_bias_mps2"][i].get<double>(), r.turn_on_accel_bias[i]);
  }
}

}  // namespace
}  // namespace rmgs::sim
