#include "eval/ate_report.hpp"

#include <cstdio>

namespace rmgs::eval {
namespace {

std::string row(const char* label, const ErrorStats& s, const char* fmt) {
  char cells[4][32];
  const double v[4] = {s.rmse, s.mean, s.median, s.max};
  for (int k = 0; k < 4; ++k)
    std::snprintf(cells[k], sizeof cells[k], fmt, v[k]);
  char buf[192];
  std::snprintf(buf, sizeof buf, "%-18s %10s %10s %10s %10s\n", label, cells[0], cells[1], cells[2],
                cells[3]);
  return buf;
}

}  // namespace

std::string format_ate_rmse_line(const AteResult& ate) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "ate_rmse_m=%.6f", ate.translation_m.rmse);
  return buf;
}

std::string format_ate_report(const AteResult& ate, const std::optional<RpeResult>& rpe) {
  const AteOptions& o = ate.options;
  std::string out;
  char buf[256];
  std::snprintf(
      buf, sizeof buf, "%-18s %zu of %zu estimated poses (%s gt, max-dt %.3f s)\n", "pairs",
      ate.pairs.size(), ate.est_range.poses,
      o.association.method == AssociationMethod::kInterpolate ? "interpolated" : "nearest",
      core::to_seconds(o.association.max_dt));
  out += buf;
  std::snprintf(buf, sizeof buf, "%-18s %.2f s\n", "duration", ate.duration_s());
  out += buf;
  std::snprintf(buf, sizeof buf, "%-18s %s\n", "alignment", to_string(o.alignment).c_str());
  out += buf;
  if (o.alignment == AlignmentMode::kSim3) {
    std::snprintf(buf, sizeof buf, "%-18s %.6f\n", "scale", ate.alignment.S_gt_est.scale);
    out += buf;
  }
  std::snprintf(buf, sizeof buf, "%-18s %10s %10s %10s %10s\n", "", "rmse", "mean", "median",
                "max");
  out += buf;
  out += row("translation [m]", ate.translation_m, "%.4f");
  out += row("rotation [deg]", ate.rotation_deg, "%.3f");
  if (rpe) {
    char label[48];
    std::snprintf(label, sizeof label, "rpe %gm [%%]", rpe->delta_m);
    out += row(label, rpe->translation_pct, "%.3f");
    std::snprintf(label, sizeof label, "rpe %gm [deg/m]", rpe->delta_m);
    out += row(label, rpe->rotation_deg_per_m, "%.4f");
    std::snprintf(buf, sizeof buf, "%-18s %zu\n", "rpe segments", rpe->translation_pct.count);
    out += buf;
  }
  if (ate.alignment.rotation_ambiguous)
    out +=
        "note: the estimated positions are collinear; rotation about that line is not "
        "determined, so rotation errors are not meaningful\n";
  out += format_ate_rmse_line(ate) + "\n";
  return out;
}

}  // namespace rmgs::eval
