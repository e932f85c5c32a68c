#include "sim/lidar_model.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/noise.hpp"

namespace rmgs::sim {
namespace {

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

// Indices of the counter-based draws of one shot.
enum Draw : std::uint64_t { kDetect, kRange, kBearing1, kBearing2, kIntensity, kDraws };

struct Shot {
  enum State : std::uint8_t { kNoHit, kDropped, kReturned } state = kNoHit;
  bool retro = false;  // from a retro-reflector (only while blooming is on)
  bool mover = false;  // from a moving object
  double range = 0;    // of a return, m
  sensors::LidarPoint point;
};

void set_return(Shot& shot, const Eigen::Vector3d& d, double range, double reflectivity) {
  const Eigen::Vector3f p = (d * range).cast<float>();
  shot.state = Shot::kReturned;
  shot.mover = false;  // what replaces a return is not the mover's
  shot.range = range;
  shot.point.x = p.x();
  shot.point.y = p.y();
  shot.point.z = p.z();
  shot.point.intensity = static_cast<float>(std::clamp(std::round(reflectivity), 0.0, 255.0));
}

// The body and dust returns of one shot (direction d_l, L frame), over whatever it saw.
void add_near_returns(Shot& shot, const LidarEffects& fx, const Eigen::Vector3d& d_l,
                      std::uint64_t key, double min_range, int points_per_scan,
                      double range_noise) {
  if (in_body(fx, d_l)) {
    shot.retro = false;
    set_return(shot, d_l, fx.body_range_m + range_noise * hashed_normal(key, 8), kBodyReflectivity);
    return;
  }
  if (fx.spurious_points_per_scan <= 0) return;
  const double r = spurious_range(fx, min_range, points_per_scan, key);
  // Dust behind the surface the beam hits is hidden by it.
  if (r < 0 || (shot.state == Shot::kReturned && shot.range <= r)) return;
  shot.retro = false;
  set_return(shot, d_l, r, spurious_reflectivity(key));
}

// Moves the shots around retro-reflector returns onto the reflectors (after all shots of
// the scan are known: the halo spreads across neighbouring shots).
void add_blooming(std::vector<Shot>& shots, const LidarEffects& fx, const LivoxPattern& pattern,
                  std::uint64_t first) {
  std::vector<BloomShot> view(shots.size());
  for (std::size_t k = 0; k < shots.size(); ++k) {
    view[k].direction_l = pattern.direction(first + k);
    view[k].returned = shots[k].state == Shot::kReturned;
    view[k].retro = shots[k].retro;
    view[k].range = shots[k].range;
    view[k].reflectivity = shots[k].point.intensity;
  }
  for (const Bloom& b : blooming(fx, view))
    set_return(shots[b.shot], view[b.shot].direction_l, b.range, b.reflectivity);
}

}  // namespace

LidarModel::LidarModel(const RayCaster& caster, const LidarParams& params,
                       const core::SE3& T_imu_lidar, std::uint64_t seed, bool noise_free)
    : caster_(caster),
      params_(params),
      pattern_(params.pattern),
      T_imu_lidar_(T_imu_lidar),
      seed_(derive_seed(seed, 0x4C4944 /* "LID" */)),
      effects_seed_(derive_seed(seed, 0x4C4658 /* "LFX": a stream of its own */)),
      noise_free_(noise_free),
      points_per_scan_(
          static_cast<int>(std::llround(params.pattern.point_rate_hz / params.scan_rate_hz))) {
  validate_lidar_effects(params.effects, params.min_range_m, points_per_scan_);
}

sensors::TimeNs LidarModel::scan_period_ns() const {
  return static_cast<sensors::TimeNs>(std::llround(1e9 / params_.scan_rate_hz));
}

sensors::LidarScan LidarModel::scan(const Trajectory& trajectory, sensors::TimeNs start_stamp,
                                    std::int64_t index, LidarScanStats* stats) const {
  const sensors::TimeNs stamp = start_stamp + index * scan_period_ns();
  const double t_scan = core::to_seconds(stamp - start_stamp);
  const std::uint64_t first = static_cast<std::uint64_t>(index) * points_per_scan_;
  const double gamma = std::log(params_.range_80pct_m / params_.range_10pct_m) / std::log(8.0);
  const double max_cast = params_.range_80pct_m * 1.5;  // beyond any detectable return
  const double bearing_sigma = params_.bearing_noise_deg * M_PI / 180.0;
  const double rate = params_.pattern.point_rate_hz;
  const auto offset_ns = [rate](int k) {
    return static_cast<std::uint32_t>(std::llround(k * 1e9 / rate));
  };

  const LidarEffects& fx = params_.effects;
  const bool mix = fx.beam_divergence_deg > 0, bloom = fx.blooming_radius_deg > 0;
  const bool near_returns = fx.body_range_m > 0 || fx.spurious_points_per_scan > 0;

  std::vector<Shot> shots(points_per_scan_);
  tbb::parallel_for(
      tbb::blocked_range<int>(0, points_per_scan_, 512), [&](const tbb::blocked_range<int>& r) {
        const int n = r.end() - r.begin();
        std::vector<Ray> rays(n);
        std::vector<Hit> hits(n);
        std::vector<Eigen::Vector3d> dirs(n);
        std::vector<Eigen::Vector3f> axes(mix ? n : 0);
        for (int i = 0; i < n; ++i) {
          const std::uint64_t g = first + r.begin() + i;
          // Firing time rounded to the ns the message carries, so the pose is exactly that
          // of the point's stamp.
          const double offset_s = 1e-9 * offset_ns(r.begin() + i);
          const core::SE3 T_s_l = trajectory.pose_scene(t_scan + offset_s) * T_imu_lidar_;
          dirs[i] = pattern_.direction(g);
          rays[i].origin = T_s_l.translation().cast<float>();
          rays[i].direction = (T_s_l.rotation() * dirs[i]).normalized().cast<float>();
          rays[i].max_range = static_cast<float>(max_cast);
          rays[i].time_s = t_scan + offset_s;
          if (mix) axes[i] = (T_s_l.rotation() * elevation_axis(dirs[i])).cast<float>();
        }
        caster_.cast(rays.data(), rays.size(), hits.data());
        if (mix)
          mix_depth_edges(caster_, fx.beam_divergence_deg, rays.data(), axes.data(), n,
                          hits.data());
        for (int i = 0; i < n; ++i) {
          const int k = r.begin() + i;
          const std::uint64_t g = first + k;
          const std::uint64_t key = mix64(seed_ ^ g);
          const auto draw = [&](Draw d) { return hashed_uniform(key, d); };
          const auto gauss = [&](Draw d) { return hashed_normal(key, d); };
          const Hit& h = hits[i];
          if (!h.valid || h.distance < params_.min_range_m) continue;
          const double cos_inc = std::abs(static_cast<double>(h.normal.dot(rays[i].direction)));
          const double rho = std::clamp(static_cast<double>(caster_.reflectivity(h)), 0.0, 1.0);
          const double rho_eff = std::max(rho * cos_inc, 1e-4);
          const double r_max = params_.range_10pct_m * std::pow(rho_eff / 0.1, gamma);
          const double p_range = 1.0 / (1.0 + std::exp((h.distance - r_max) / (0.03 * r_max)));
          const double p_detect =
              (1.0 - params_.base_dropout) * p_range *
              smoothstep(0.3 * params_.grazing_cos, params_.grazing_cos, cos_inc);
          Shot& shot = shots[k];
          if (draw(kDetect) >= p_detect) {
            shot.state = Shot::kDropped;
            continue;
          }
          // Livox reflectivity: 0..150 for diffuse targets 0..100 %; the measured value
          // still falls off somewhat with incidence.
          const bool retro =
              bloom && h.mover < 0 &&
              is_retro_reflector(caster_.scene().materials[h.material], static_cast<float>(rho));
          const double refl = retro ? retro_reflectivity(rho * std::sqrt(cos_inc))
                                    : 150.0 * rho * std::sqrt(cos_inc);
          Eigen::Vector3d d = dirs[i];
          double range = h.distance;
          if (fx.dark_range_bias_m > 0) range += dark_range_bias(fx, refl);
          if (!noise_free_) {
            range += params_.range_noise_m * gauss(kRange);
            // Small bearing error: rotate about two axes orthogonal to the beam.
            const Eigen::Vector3d a = d.unitOrthogonal(), b = d.cross(a);
            d = (d + bearing_sigma * (gauss(kBearing1) * a + gauss(kBearing2) * b)).normalized();
          }
          if (range < params_.min_range_m) continue;
          shot.retro = retro;
          set_return(shot, d, range, noise_free_ ? refl : refl + 1.5 * gauss(kIntensity));
          shot.mover = h.mover >= 0;
        }
        if (!near_returns) return;
        for (int i = 0; i < n; ++i) {
          const std::uint64_t g = first + r.begin() + i;
          add_near_returns(shots[r.begin() + i], fx, dirs[i], mix64(effects_seed_ ^ g),
                           params_.min_range_m, points_per_scan_,
                           noise_free_ ? 0 : params_.range_noise_m);
        }
      });
  if (bloom) add_blooming(shots, fx, pattern_, first);

  sensors::LidarScan out;
  out.stamp = stamp;
  out.frame_id = "livox_frame";
  out.points.reserve(shots.size());
  LidarScanStats st;
  st.shots = shots.size();
  for (std::size_t k = 0; k < shots.size(); ++k) {
    const Shot& s = shots[k];
    if (s.state == Shot::kReturned) {
      out.points.push_back(s.point);
      out.points.back().offset_ns = offset_ns(static_cast<int>(k));
      out.points.back().ring = pattern_.line(first + k);
      out.points.back().tag = 0;  // Livox: return 0, normal confidence (FAST-LIVO2 keeps it)
      ++st.returned;
      if (s.mover) ++st.movers;
      continue;
    }
    ++(s.state == Shot::kDropped ? st.dropped : st.no_hit);
    if (params_.zero_points_for_no_return) {
      sensors::LidarPoint zero;
      zero.offset_ns = offset_ns(static_cast<int>(k));
      zero.ring = pattern_.line(first + k);
      out.points.push_back(zero);
    }
  }
  if (stats) *stats = st;
  return out;
}

}  // namespace rmgs::sim
