// The arguments of a command-line tool, read in order. Usage errors print
// "<tool>: <message>" and "(see <tool> --help)" on stderr and exit with status 2, the
// convention of every RMGS tool (1 is for bad input, 0 for success).
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <stdexcept>
#include <string>

namespace rmgs::core {

// A finite decimal number spanning the whole string, or nothing.
inline std::optional<double> parse_decimal(const std::string& v) {
  std::size_t used = 0;
  double x = 0;
  try {
    x = std::stod(v, &used);
  } catch (const std::logic_error&) {
    return std::nullopt;
  }
  if (v.empty() || used != v.size() || !std::isfinite(x)) return std::nullopt;
  return x;
}

class CommandLine {
 public:
  // Reads argv[first..argc).
  CommandLine(int argc, char** argv, std::string tool, int first = 1)
      : argc_(argc), argv_(argv), tool_(std::move(tool)), i_(first - 1) {}

  // Moves to the next argument; false at the end.
  bool next() {
    if (++i_ >= argc_) return false;
    arg_ = argv_[i_];
    return true;
  }
  const std::string& arg() const { return arg_; }
  // The argument after the current option (which it consumes); a usage error when none.
  std::string value() {
    if (i_ + 1 >= argc_) usage_error("option " + arg_ + " needs a value");
    return argv_[++i_];
  }
  [[noreturn]] void usage_error(const std::string& message) const {
    std::fprintf(stderr, "%s: %s\n(see %s --help)\n", tool_.c_str(), message.c_str(),
                 tool_.c_str());
    std::exit(2);
  }

 private:
  int argc_;
  char** argv_;
  std::string tool_;
  int i_;
  std::string arg_;
};

}  // namespace rmgs::core
