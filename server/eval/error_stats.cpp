#include "eval/error_stats.hpp"

#include <algorithm>
#include <cmath>

namespace rmgs::eval {

ErrorStats compute_error_stats(std::vector<double> errors) {
  ErrorStats s;
  s.count = errors.size();
  if (errors.empty()) return s;
  double sum = 0, sum_sq = 0;
  for (double e : errors) {
    sum += e;
    sum_sq += e * e;
  }
  const double n = static_cast<double>(errors.size());
  s.mean = sum / n;
  s.rmse = std::sqrt(sum_sq / n);
  std::sort(errors.begin(), errors.end());
  s.min = errors.front();
  s.max = errors.back();
  const std::size_t h = errors.size() / 2;
  s.median = errors.size() % 2 ? errors[h] : 0.5 * (errors[h - 1] + errors[h]);
  return s;
}

}  // namespace rmgs::eval
