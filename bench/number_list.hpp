// A benchmark option's comma-separated numbers ("0.1,0.2,0.5"), each in [lo, hi].
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "core/command_line.hpp"

namespace rmgs::bench {

inline std::vector<double> number_list(core::CommandLine& cl, const std::string& name, double lo,
                                       double hi) {
  const std::string v = cl.value();
  std::vector<double> out;
  std::size_t i = 0;
  while (i <= v.size()) {
    const std::size_t j = std::min(v.find(',', i), v.size());
    const auto x = core::parse_decimal(v.substr(i, j - i));
    if (!x || *x < lo || *x > hi)
      cl.usage_error(name + " needs numbers in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                     "] separated by commas, got '" + v + "'");
    out.push_back(*x);
    i = j + 1;
  }
  return out;
}

}  // namespace rmgs::bench
