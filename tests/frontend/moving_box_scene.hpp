// A ray-cast LiDAR for the moving-object tests: the inside of a 12 × 8 × 3 m room with two
// static boxes and optionally one moving box (a pedestrian or a cart), seen by a sensor with
// a 70° × 50° field of view sampled every degree (a Livox-Avia-like fan). World W, metres.
#pragma once

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/se3.hpp"

namespace rmgs::frontend::moving_box_test {

using core::Vec3;

struct Box {
  Vec3 lo, hi;  // axis-aligned corners
};

// The entry distance of the ray o + t·d (d unit) into `b`, or infinity.
inline double enter_box(const Box& b, const Vec3& o, const Vec3& d) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (o[a] < b.lo[a] || o[a] > b.hi[a]) return std::numeric_limits<double>::infinity();
      continue;
    }
    double ta = (b.lo[a] - o[a]) / d[a], tb = (b.hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1 && t0 > 0 ? t0 : std::numeric_limits<double>::infinity();
}

// The exit distance of the ray from inside the room box.
inline double leave_room(const Box& room, const Vec3& o, const Vec3& d) {
  double t = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a)
    if (std::abs(d[a]) > 1e-12)
      t = std::min(t, ((d[a] > 0 ? room.hi[a] : room.lo[a]) - o[a]) / d[a]);
  return t;
}

struct Scene {
  Box room{{-6, -4, 0}, {6, 4, 3}};
  std::vector<Box> statics{{{1.5, -2.5, 0}, {2.5, -1.5, 1.2}}, {{-1, 2, 0}, {0, 3, 1.5}}};
  std::vector<Box> movers;  // none, or the moving box at this scan
};

// The returns of one scan from a sensor at T_world_imu (the LiDAR at I, looking along I's
// x axis), in W, with `range_noise_m` Gaussian noise along each beam.
inline std::vector<Vec3> scan_world(const Scene& s, const core::SE3& T_world_imu,
                                    double range_noise_m, std::mt19937& rng) {
  std::normal_distribution<double> noise(0, range_noise_m);
  const Vec3 o = T_world_imu.translation();
  const core::Mat3 R = T_world_imu.rotation().matrix();
  std::vector<Vec3> out;
  for (int az = -35; az <= 35; ++az)
    for (int el = -25; el <= 25; ++el) {
      const double a = az * M_PI / 180, e = el * M_PI / 180;
      const Vec3 d = R * Vec3(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
      double t = leave_room(s.room, o, d);
      for (const Box& b : s.statics)
        t = std::min(t, enter_box(b, o, d));
      for (const Box& b : s.movers)
        t = std::min(t, enter_box(b, o, d));
      out.push_back(o + (t + noise(rng)) * d);
    }
  return out;
}

}  // namespace rmgs::frontend::moving_box_test
