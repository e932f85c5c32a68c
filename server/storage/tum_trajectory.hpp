// TUM RGB-D trajectory files (DESIGN.md §6): one pose per line,
//   t tx ty tz qx qy qz qw
// t in seconds since the Unix epoch (any number of fractional digits; the simulator
// writes all nine ns digits), position in metres, quaternion in x y z w order (the TUM
// order, the one exception to the w-first rule of DESIGN.md §4). Each pose is T_world_body:
// it maps points from the body frame (the IMU for the simulator's ground truth) to the
// world frame. Fields are separated by spaces or tabs; '#' starts a comment (a whole line
// or the end of one); blank lines, CRLF line ends and a UTF-8 byte order mark are accepted.
// Consecutive poses with the same stamp (TUM RGB-D's motion-capture ground truth has them)
// are read as one: the first is kept.
#pragma once

#include <cstddef>
#include <istream>
#include <string>
#include <string_view>
#include <vector>

#include "core/se3.hpp"
#include "core/time.hpp"

namespace rmgs::storage {

struct StampedPose {
  core::TimeNs stamp = 0;  // ns since the Unix epoch
  core::SE3 T_world_body;
};

// Poses in strictly increasing stamp order.
using TumTrajectory = std::vector<StampedPose>;

// Parses a decimal number of seconds ("1700000000.123456789", "-0.5", "12",
// "1.7e9", "1.700000000123456789e+09") exactly into nanoseconds, without going through a
// double: digits beyond the ninth fractional one are rounded half away from zero.
// Throws std::invalid_argument for anything else (empty, stray characters, no digits) and
// std::out_of_range when the value does not fit int64 nanoseconds.
core::TimeNs parse_seconds_to_ns(std::string_view text);

// Formats ns as seconds with all nine fractional digits ("1700000000.000000005").
std::string format_ns_as_seconds(core::TimeNs t);

// Reads a TUM file. Throws core::InputError naming the file and the 1-based line number for
// a line that is not 8 numbers, a non-finite value, a zero quaternion, or a stamp earlier
// than the one before; and naming the file when it cannot be opened. A pose whose stamp
// equals the one before is dropped; when any were, one warning gives their count, which
// also goes to `*duplicates_dropped` when given. Quaternions that are not unit length are
// normalized.
TumTrajectory read_tum_trajectory(const std::string& path,
                                  std::size_t* duplicates_dropped = nullptr);

// The same from a stream; `source` names it in error and warning messages.
TumTrajectory parse_tum_trajectory(std::istream& in, const std::string& source,
                                   std::size_t* duplicates_dropped = nullptr);

// One line (with '\n'): the stamp with nine fractional digits, position with 9 decimals
// (nanometres), quaternion x y z w with 9 decimals and w >= 0.
std::string format_tum_line(const StampedPose& pose);

// Writes the poses as TUM lines after a one-line '#' header. Atomic: data go to a
// temporary file beside `path` that is renamed over it. Throws core::InputError when the
// file cannot be written, std::invalid_argument when stamps are not strictly increasing.
void write_tum_trajectory(const std::string& path, const TumTrajectory& poses);

}  // namespace rmgs::storage
