// Summary statistics of a set of non-negative errors (metres, degrees, percent: the unit
// is the caller's).
#pragma once

#include <cstddef>
#include <vector>

namespace rmgs::eval {

struct ErrorStats {
  std::size_t count = 0;
  double rmse = 0;  // sqrt(mean(e²))
  double mean = 0;
  double median = 0;  // mean of the two middle values for an even count
  double max = 0;
  double min = 0;
};

// All zero (count 0) for an empty input.
ErrorStats compute_error_stats(std::vector<double> errors);

}  // namespace rmgs::eval
