// The simulated Livox Avia: casts the rosette pattern into the scene, each point from the
// sensor pose at its own firing time (so motion distorts the scan exactly as on the real
// sensor), with range noise, dropouts and reflectivity.
//
// Output points are in the LiDAR frame L (Livox: x forward, y left, z up), metres, with
// offset_ns from the scan stamp (scan start). By default every shot is in the scan, as the
// Livox ROS driver publishes them: a no-return shot is a point at (0, 0, 0) with
// reflectivity 0, so a scan has exactly the pattern's 24k points and FAST-LIVO2-style
// consumers (which drop points inside the blind range) see what a real Avia bag holds. Points
// nearer than the front-end's blind range (0.8 m) ARE returned, as the real sensor returns them:
// the front-end drops them using sensors.yaml's lidar_blind_range_m.
//
// Detection: a return needs enough signal. For a Lambertian target the usable range grows
// with the effective reflectivity ρ·cosθ as R_max = R₁₀ (ρ cosθ / 0.1)^γ, with γ fitted
// to Avia's spec (190 m at 10 %, 450 m at 80 %), and fades out over a few % of R_max; at
// grazing incidence returns fade out as well; a small base rate drops random shots.
//
// params.effects adds a real sensor's artefacts (sim/lidar_effects.hpp): mixed points at
// depth edges, the dark-target range bias, blooming around retro-reflectors, spurious near
// returns and the carrier's body. Their random draws come from their own counter-based
// stream (keyed by the shot's index in the stream, so per scan and thread-count free); with
// every effect 0 the scans are bit for bit those of the model without them.
#pragma once

#include <cstdint>

#include "core/se3.hpp"
#include "sensors/types.hpp"
#include "sim/lidar_effects.hpp"
#include "sim/livox_pattern.hpp"
#include "sim/ray_caster.hpp"
#include "sim/trajectory.hpp"

namespace rmgs::sim {

struct LidarParams {
  LivoxPatternParams pattern;
  double scan_rate_hz = 10;               // Avia default: 10 Hz scans (24k points each)
  double range_noise_m = 0.02;            // Avia spec: 2 cm range precision (1σ)
  double bearing_noise_deg = 0.02;        // below FAST-LIVO2's 0.05° bearing-error budget
  double range_10pct_m = 190;             // Avia spec: 190 m at 10 % reflectivity
  double range_80pct_m = 450;             // Avia spec: 450 m at 80 % reflectivity
  double min_range_m = 0.1;               // nothing nearer is reported at all
  double base_dropout = 0.01;             // random lost shots
  double grazing_cos = 0.08;              // below this |cos incidence| returns fade out
  bool zero_points_for_no_return = true;  // as the Livox driver; false leaves them out
  LidarEffects effects;                   // a real sensor's artefacts; all zero: none
};

struct LidarScanStats {
  std::size_t shots = 0;     // pattern directions cast
  std::size_t no_hit = 0;    // ray hit nothing (sky) or beyond any range
  std::size_t dropped = 0;   // hit but not detected
  std::size_t returned = 0;  // real returns (zero points excluded)
  std::size_t movers = 0;    // of which from moving objects (the caster's MovingWorld)
};

class LidarModel {
 public:
  // caster: the scene; must outlive the model. T_imu_lidar: extrinsic (maps L to I).
  // Throws core::InputError on invalid params.effects.
  LidarModel(const RayCaster& caster, const LidarParams& params, const core::SE3& T_imu_lidar,
             std::uint64_t seed, bool noise_free);

  int points_per_scan() const { return points_per_scan_; }
  sensors::TimeNs scan_period_ns() const;

  // Scan `index` (0-based): stamp = start_stamp + index · period; point n of the scan
  // fires at stamp + n / point_rate. `trajectory` time 0 is start_stamp; each ray is cast
  // at its firing time on that clock (where the movers are then). Parallel (TBB);
  // the result does not depend on the thread count.
  sensors::LidarScan scan(const Trajectory& trajectory, sensors::TimeNs start_stamp,
                          std::int64_t index, LidarScanStats* stats = nullptr) const;

  const LidarParams& params() const { return params_; }

 private:
  const RayCaster& caster_;
  LidarParams params_;
  LivoxPattern pattern_;
  core::SE3 T_imu_lidar_;
  std::uint64_t seed_;
  std::uint64_t effects_seed_;
  bool noise_free_;
  int points_per_scan_;
};

}  // namespace rmgs::sim
