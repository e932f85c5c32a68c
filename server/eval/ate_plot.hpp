// A PNG figure of an ATE evaluation: the top view (x-y, metres, equal axes, grid, scale bar,
// legend) of the ground truth and the aligned estimate, and below it the translation
// error over time (seconds since the first pair) with the RMSE marked.
#pragma once

#include <string>

#include "eval/ate.hpp"
#include "storage/tum_trajectory.hpp"

namespace rmgs::eval {

struct AtePlotOptions {
  int width = 1200;   // pixels; the height follows (about 1.05 x width)
  std::string title;  // first line of the figure; empty: "ATE"
};

// Draws `ate` (its pairs) and, when non-empty, the full ground truth `gt` over the time span
// of the pairs as the reference line (else the pairs' gt poses). Writes a PNG; throws
// core::InputError when `path` cannot be written, std::invalid_argument when `ate` has no
// pairs or width < 400.
void write_ate_plot(const std::string& path, const AteResult& ate,
                    const storage::TumTrajectory& gt = {}, const AtePlotOptions& options = {});

}  // namespace rmgs::eval
