#include "storage/tum_trajectory.hpp"

#include <unistd.h>

#include <atomic>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "core/error.hpp"
#include "core/log.hpp"

namespace rmgs::storage {
namespace {

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

// Splits a line into whitespace-separated fields.
std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r'))
      ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r')
      ++i;
    if (i > start) fields.push_back(line.substr(start, i - start));
  }
  return fields;
}

// A finite double from the whole field; throws std::invalid_argument otherwise.
double parse_double(std::string_view field) {
  const std::string s(field);
  std::size_t used = 0;
  const double v = std::stod(s, &used);  // throws invalid_argument / out_of_range
  if (used != s.size()) throw std::invalid_argument("trailing characters");
  if (!std::isfinite(v)) throw std::invalid_argument("not finite");
  return v;
}

// value * 10 + digit, or out_of_range when that exceeds `limit`.
std::uint64_t push_digit(std::uint64_t value, int digit, std::uint64_t limit) {
  const auto d = static_cast<std::uint64_t>(digit);
  if (value > (limit - d) / 10) throw std::out_of_range("stamp does not fit int64 nanoseconds");
  return value * 10 + d;
}

// Byte order mark that Windows editors put at the start of a UTF-8 text file.
constexpr std::string_view kUtf8Bom = "\xEF\xBB\xBF";

// The pose of one 8-field line; `fail(what)` makes the error that names the line.
template <class Fail>
StampedPose parse_pose(const std::vector<std::string_view>& f, const Fail& fail) {
  StampedPose p;
  try {
    p.stamp = parse_seconds_to_ns(f[0]);
  } catch (const std::out_of_range&) {
    throw fail("timestamp '" + std::string(f[0]) +
               "' is out of range for seconds (TUM stamps are seconds; is it in ns?)");
  } catch (const std::logic_error&) {
    throw fail("bad timestamp '" + std::string(f[0]) + "' (seconds expected)");
  }
  static const char* const kNames[8] = {"t", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
  double v[8];
  for (int k = 1; k < 8; ++k) {
    try {
      v[k] = parse_double(f[k]);
    } catch (const std::logic_error&) {
      throw fail(std::string("bad value for ") + kNames[k] + ": '" + std::string(f[k]) + "'");
    }
  }
  const core::Quat q(v[7], v[4], v[5], v[6]);  // Eigen's constructor takes w, x, y, z
  if (!(q.norm() > 1e-9)) throw fail("zero quaternion");
  p.T_world_body = core::SE3(core::SO3(q), core::Vec3(v[1], v[2], v[3]));
  return p;
}

}  // namespace

core::TimeNs parse_seconds_to_ns(std::string_view text) {
  std::size_t i = 0;
  bool negative = false;
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) negative = text[i++] == '-';
  std::string digits;  // significant digits of the mantissa, leading zeros dropped
  long long frac_digits = 0;
  bool any_digit = false;
  for (; i < text.size() && is_digit(text[i]); ++i) {
    any_digit = true;
    if (!digits.empty() || text[i] != '0') digits += text[i];
  }
  if (i < text.size() && text[i] == '.') {
    for (++i; i < text.size() && is_digit(text[i]); ++i) {
      any_digit = true;
      ++frac_digits;
      if (!digits.empty() || text[i] != '0') digits += text[i];
    }
  }
  if (!any_digit) throw std::invalid_argument("no digits");
  long long exponent = 0;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    bool exp_negative = false;
    if (i < text.size() && (text[i] == '+' || text[i] == '-')) exp_negative = text[i++] == '-';
    if (i >= text.size() || !is_digit(text[i])) throw std::invalid_argument("bad exponent");
    for (; i < text.size() && is_digit(text[i]); ++i)
      if (exponent < 100000) exponent = exponent * 10 + (text[i] - '0');
    if (exp_negative) exponent = -exponent;
  }
  if (i != text.size()) throw std::invalid_argument("stray characters");
  if (digits.empty()) return 0;

  // |value| = digits * 10^shift nanoseconds, accumulated as a magnitude up to 2^63 - 1
  // (2^63 for a negative value).
  const long long shift = exponent - frac_digits + 9;
  const std::uint64_t limit =
      static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()) + (negative ? 1 : 0);
  std::uint64_t mag = 0;
  if (shift >= 0) {
    if (static_cast<long long>(digits.size()) + shift > 19)
      throw std::out_of_range("stamp does not fit int64 nanoseconds");
    for (char c : digits)
      mag = push_digit(mag, c - '0', limit);
    for (long long k = 0; k < shift; ++k)
      mag = push_digit(mag, 0, limit);
  } else {
    const long long keep = static_cast<long long>(digits.size()) + shift;  // may be <= 0
    for (long long k = 0; k < keep; ++k)
      mag = push_digit(mag, digits[k] - '0', limit);
    const int first_dropped = keep >= 0 ? digits[keep] - '0' : 0;
    if (first_dropped >= 5) {
      if (mag == limit) throw std::out_of_range("stamp does not fit int64 nanoseconds");
      ++mag;
    }
  }
  // Two's complement negation of the magnitude, well defined for 2^63 too.
  return negative ? static_cast<core::TimeNs>(~mag + 1) : static_cast<core::TimeNs>(mag);
}

std::string format_ns_as_seconds(core::TimeNs t) {
  // Unsigned magnitude so that INT64_MIN formats too.
  const bool negative = t < 0;
  const std::uint64_t mag =
      negative ? ~static_cast<std::uint64_t>(t) + 1 : static_cast<std::uint64_t>(t);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%s%" PRIu64 ".%09" PRIu64, negative ? "-" : "",
                mag / static_cast<std::uint64_t>(core::kNsPerSecond),
                mag % static_cast<std::uint64_t>(core::kNsPerSecond));
  return buf;
}

TumTrajectory parse_tum_trajectory(std::istream& in, const std::string& source,
                                   std::size_t* duplicates_dropped) {
  TumTrajectory out;
  std::string line;
  std::size_t line_no = 0, previous_line = 0, duplicates = 0;
  const auto fail = [&](const std::string& what) {
    return core::InputError(source + ":" + std::to_string(line_no) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1 && line.rfind(kUtf8Bom, 0) == 0) line.erase(0, kUtf8Bom.size());
    const std::vector<std::string_view> f =
        split_fields(std::string_view(line).substr(0, line.find('#')));
    if (f.empty()) continue;
    if (f.size() != 8)
      throw fail("expected 8 fields 't tx ty tz qx qy qz qw', found " + std::to_string(f.size()));
    const StampedPose p = parse_pose(f, fail);
    if (!out.empty() && p.stamp < out.back().stamp)
      throw fail("timestamp " + format_ns_as_seconds(p.stamp) + " s goes back in time from " +
                 format_ns_as_seconds(out.back().stamp) + " s on line " +
                 std::to_string(previous_line) + "; stamps must not decrease");
    if (!out.empty() && p.stamp == out.back().stamp) {
      ++duplicates;  // motion-capture files repeat stamps; the first pose of a run is kept
      continue;
    }
    out.push_back(p);
    previous_line = line_no;
  }
  if (in.bad()) throw core::InputError(source + ": read error");
  if (duplicates > 0)
    spdlog::warn(
        "{}: dropped {} pose(s) with the same stamp as the pose before them (the "
        "first pose of each stamp is kept)",
        source, duplicates);
  if (duplicates_dropped) *duplicates_dropped = duplicates;
  return out;
}

TumTrajectory read_tum_trajectory(const std::string& path, std::size_t* duplicates_dropped) {
  std::ifstream in(path);
  if (!in) throw core::InputError(path + ": cannot open TUM trajectory");
  return parse_tum_trajectory(in, path, duplicates_dropped);
}

std::string format_tum_line(const StampedPose& pose) {
  const auto wxyz = pose.T_world_body.rotation().wxyz();
  const double s = wxyz[0] < 0 ? -1.0 : 1.0;  // q and -q are the same rotation
  const core::Vec3& p = pose.T_world_body.translation();
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n",
                format_ns_as_seconds(pose.stamp).c_str(), p.x(), p.y(), p.z(), s * wxyz[1],
                s * wxyz[2], s * wxyz[3], s * wxyz[0]);
  return buf;
}

void write_tum_trajectory(const std::string& path, const TumTrajectory& poses) {
  for (std::size_t i = 1; i < poses.size(); ++i)
    if (poses[i].stamp <= poses[i - 1].stamp)
      throw std::invalid_argument("write_tum_trajectory: stamps not increasing at pose " +
                                  std::to_string(i));
  std::string text = "# t tx ty tz qx qy qz qw (s, m, quaternion x y z w; T_world_body)\n";
  for (const StampedPose& p : poses)
    text += format_tum_line(p);

  static std::atomic<unsigned> counter{0};
  const std::string tmp =
      path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  std::FILE* f = std::fopen(tmp.c_str(), "wbx");  // x: O_EXCL, never through a planted link
  if (!f) throw core::InputError(path + ": cannot write TUM trajectory");
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size() &&
                  std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  if (std::fclose(f) != 0 || !ok) {
    std::remove(tmp.c_str());
    throw core::InputError(path + ": write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw core::InputError(path + ": rename of the temporary file failed");
  }
}

}  // namespace rmgs::storage
