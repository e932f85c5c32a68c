// rmgs-eval: trajectory evaluation against ground truth (server/eval).
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <string>

#include "core/command_line.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/time.hpp"
#include "eval/ate.hpp"
#include "eval/ate_plot.hpp"
#include "eval/ate_report.hpp"
#include "eval/rpe.hpp"
#include "storage/tum_trajectory.hpp"

namespace {

namespace eval = rmgs::eval;

void usage(std::ostream& os) {
  os << "Usage: rmgs-eval ate --gt GT.tum --est EST.tum [options]\n"
        "Absolute trajectory error of an estimate against ground truth, both TUM files\n"
        "('t tx ty tz qx qy qz qw', t in seconds). Prints a summary table; the last line\n"
        "is ate_rmse_m=<value>.\n"
        "\nOptions:\n"
        "  --gt FILE          ground-truth trajectory (required)\n"
        "  --est FILE         estimated trajectory (required)\n"
        "  --align MODE       se3 (default), sim3 (also scale) or none\n"
        "  --max-dt S         association tolerance in seconds (default 0.02)\n"
        "  --assoc METHOD     interp (default: gt interpolated at each estimate stamp\n"
        "                     between the two bracketing samples, each within max-dt)\n"
        "                     or nearest (nearest gt sample within max-dt)\n"
        "  --rpe-m D          also the relative pose error over D metres of travel\n"
        "  --plot FILE.png    top view of both trajectories and the error over time\n"
        "  --help             this text\n"
        "\nExit status: 0 success, 1 bad input (file, format, too few pairs), 2 bad usage.\n";
}

[[noreturn]] void fail(const std::string& msg) {
  std::cerr << "rmgs-eval: " << msg << "\n(see rmgs-eval --help)\n";
  std::exit(2);
}

double positive_number(const std::string& flag, const std::string& v) {
  const std::optional<double> x = rmgs::core::parse_decimal(v);
  if (!x || !(*x > 0)) fail("bad value for " + flag + ": '" + v + "' (a positive number expected)");
  return *x;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) fail("no command given; the command is 'ate'");
  const std::string command = argv[1];
  if (command == "--help" || command == "-h" || command == "help") {
    usage(std::cout);
    return 0;
  }
  if (command != "ate") fail("unknown command '" + command + "'; the command is 'ate'");

  std::string gt_path, est_path, plot_path;
  eval::AteOptions opts;
  std::optional<double> rpe_m;
  rmgs::core::CommandLine cl(argc, argv, "rmgs-eval", 2);
  while (cl.next()) {
    const std::string a = cl.arg();
    const auto value = [&cl] { return cl.value(); };
    if (a == "--help" || a == "-h") {
      usage(std::cout);
      return 0;
    } else if (a == "--gt") {
      gt_path = value();
    } else if (a == "--est") {
      est_path = value();
    } else if (a == "--plot") {
      plot_path = value();
    } else if (a == "--align") {
      const std::string v = value();
      try {
        opts.alignment = eval::parse_alignment_mode(v);
      } catch (const std::invalid_argument& e) {
        fail(std::string("--align: ") + e.what());
      }
    } else if (a == "--max-dt") {
      opts.association.max_dt = rmgs::core::from_seconds(positive_number(a, value()));
    } else if (a == "--assoc") {
      const std::string v = value();
      if (v == "interp")
        opts.association.method = eval::AssociationMethod::kInterpolate;
      else if (v == "nearest")
        opts.association.method = eval::AssociationMethod::kNearest;
      else
        fail("--assoc must be interp or nearest, not '" + v + "'");
    } else if (a == "--rpe-m") {
      rpe_m = positive_number(a, value());
    } else {
      fail("unknown option " + a);
    }
  }
  if (gt_path.empty()) fail("--gt is required");
  if (est_path.empty()) fail("--est is required");

  try {
    rmgs::core::init_logging("info");  // the readers' warnings go to stderr, not the report
    const rmgs::storage::TumTrajectory gt = rmgs::storage::read_tum_trajectory(gt_path);
    const rmgs::storage::TumTrajectory est = rmgs::storage::read_tum_trajectory(est_path);
    if (gt.empty()) throw rmgs::core::InputError(gt_path + ": no poses");
    if (est.empty()) throw rmgs::core::InputError(est_path + ": no poses");
    const eval::AteResult ate = eval::compute_ate(gt, est, opts);
    std::optional<eval::RpeResult> rpe;
    if (rpe_m) rpe = eval::compute_rpe(ate.pairs, *rpe_m);
    if (!plot_path.empty()) {
      eval::AtePlotOptions po;
      po.title = "ATE: " + est_path + " vs " + gt_path;
      eval::write_ate_plot(plot_path, ate, gt, po);
      std::cout << "plot               " << plot_path << "\n";
    }
    std::cout << eval::format_ate_report(ate, rpe) << std::flush;
  } catch (const rmgs::core::InputError& e) {
    std::cerr << "rmgs-eval: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "rmgs-eval: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
