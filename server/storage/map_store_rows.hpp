// Internal to the map store (map_store*.cpp): conversions between C++ values and SQLite
// columns, shared by the writing and the reading half.
#pragma once

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/error.hpp"
#include "core/se3.hpp"
#include "storage/sqlite_handle.hpp"

namespace rmgs::storage::detail {

inline std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// An id as SQLite's signed integer; std::invalid_argument naming `what` when it does not fit.
inline std::int64_t id_to_sql(std::uint64_t id, const std::string& what) {
  if (id > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
    throw std::invalid_argument(what + ": id " + std::to_string(id) + " does not fit int64");
  return static_cast<std::int64_t>(id);
}

// A stored id back; core::InputError when negative (never written so).
inline std::uint64_t id_from_sql(std::int64_t v, const std::string& what) {
  if (v < 0) throw core::InputError(what + ": negative id " + std::to_string(v));
  return static_cast<std::uint64_t>(v);
}

inline bool pose_finite(const core::SE3& T) {
  const auto q = T.rotation().wxyz();
  return T.translation().allFinite() && std::isfinite(q[0]) && std::isfinite(q[1]) &&
         std::isfinite(q[2]) && std::isfinite(q[3]);
}

// The quaternion to store for R so that reading it back (SO3::from_wxyz, which normalizes)
// gives R's quaternion bit for bit. Normalizing is not idempotent in floating point (a unit
// quaternion's computed norm may be 1 ± 1 ulp), so when R's own quaternion does not survive,
// neighbours a few ulps away are tried; all are unit quaternions to any other reader. Falls
// back to R's quaternion (then off by about 1 ulp after reading) if none survives.
inline std::array<double, 4> stored_wxyz(const core::SO3& R) {
  const std::array<double, 4> q = R.wxyz();
  const auto survives = [&](const std::array<double, 4>& c) {
    return core::SO3::from_wxyz(c).wxyz() == q;
  };
  constexpr double e = std::numeric_limits<double>::epsilon();
  for (const double scale : {1.0, 1.0 + e, 1.0 - e / 2, 1.0 + 2 * e, 1.0 - e}) {
    std::array<double, 4> base = q;
    for (double& v : base)
      v *= scale;
    if (survives(base)) return base;
    for (int i = 0; i < 4; ++i)
      for (const double dir : {2.0, -2.0}) {
        std::array<double, 4> c = base;
        c[i] = std::nextafter(c[i], dir);
        if (survives(c)) return c;
      }
  }
  for (const double scale : {1.0, 1.0 + e, 1.0 - e / 2}) {
    std::array<double, 4> base = q;
    for (double& v : base)
      v *= scale;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j)
        for (const double di : {2.0, -2.0})
          for (const double dj : {2.0, -2.0}) {
            std::array<double, 4> c = base;
            c[i] = std::nextafter(c[i], di);
            c[j] = std::nextafter(c[j], dj);
            if (survives(c)) return c;
          }
  }
  return q;
}

// Binds tx ty tz qw qx qy qz at parameters first .. first + 6.
inline void bind_pose(Statement& s, int first, const core::SE3& T) {
  const core::Vec3& t = T.translation();
  const auto q = stored_wxyz(T.rotation());
  for (int i = 0; i < 3; ++i)
    s.bind(first + i, t[i]);
  for (int i = 0; i < 4; ++i)
    s.bind(first + 3 + i, q[i]);
}

// Reads the 7 columns first .. first + 6; core::InputError when non-finite or the
// quaternion is zero.
inline core::SE3 read_pose(const Statement& s, int first, const std::string& what) {
  double v[7];
  for (int i = 0; i < 7; ++i)
    v[i] = s.column_double(first + i);
  for (double x : v)
    if (!std::isfinite(x)) throw core::InputError(what + " is not finite");
  if (v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6] < 1e-12)
    throw core::InputError(what + " has a zero quaternion");
  return core::SE3(core::SO3::from_wxyz(v[3], v[4], v[5], v[6]), core::Vec3(v[0], v[1], v[2]));
}

}  // namespace rmgs::storage::detail
