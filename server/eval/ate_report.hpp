// The text summary that rmgs-eval prints for an ATE evaluation.
#pragma once

#include <optional>
#include <string>

#include "eval/ate.hpp"
#include "eval/rpe.hpp"

namespace rmgs::eval {

// A small table: pairs (of how many estimates, association method, max-dt), duration,
// alignment, translation RMSE/mean/median/max in m, rotation RMSE/mean/median/max in
// degrees, the sim3 scale, notes (ambiguous rotation), the RPE rows when given, and as the
// last line "ate_rmse_m=<value>" (6 decimals) followed by '\n'.
std::string format_ate_report(const AteResult& ate, const std::optional<RpeResult>& rpe = {});

// The last line alone, without '\n': "ate_rmse_m=0.012345".
std::string format_ate_rmse_line(const AteResult& ate);

}  // namespace rmgs::eval
