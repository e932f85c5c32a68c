// rmgs-bench-loop-register: chooses the loop closer's registration settings on recorded
// loop trials (rmgs run --loop-trials DIR: each registration the closer ran, its inputs
// before thinning) against the simulator's ground truth, without running the sessions
// again. Every trial is registered again as LoopCloser does (loop/loop_registration.hpp)
// with one setting changed at a time; its loop measurement T_from_to is scored against the
// ground truth at the two stamps, beside the odometry's own T_from_to. Then the gates
// (acceptance, correction size, the consistent-with-odometry threshold) and the candidate
// distance, on the default registration's results. Prints markdown tables naming the
// machine.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/command_line.hpp"
#include "core/config_node.hpp"
#include "core/error.hpp"
#include "eval/association.hpp"
#include "loop/loop_closure_config.hpp"
#include "loop/loop_registration.hpp"
#include "loop/registration_cloud.hpp"
#include "loop/source_set.hpp"
#include "machine_name.hpp"
#include "number_list.hpp"
#include "service/loop_trials.hpp"
#include "storage/tum_trajectory.hpp"

namespace {

using namespace rmgs;

constexpr const char* kUsage =
    "usage: rmgs-bench-loop-register --trials DIR --gt GT.tum [--trials DIR --gt GT.tum ...]\n"
    "                                [--base LOOP.yaml] [--max-trials N] [--voxels a,b]\n"
    "                                [--max-corr a,b]\n"
    "                                [--max-iters a,b] [--eps a,b] [--huber a,b]\n"
    "                                [--neighbors a,b]\n"
    "  --trials DIR, --gt F  a folder of rmgs run --loop-trials and the run's ground truth\n"
    "                        (groundtruth.tum: T_world_imu), any number of pairs\n"
    "  --base LOOP.yaml      keys of the loop: section (without the section line) the\n"
    "                        settings start from (default: the code's defaults)\n"
    "  --max-trials N        at most N trials of each folder, evenly spread (default all)\n"
    "  --voxels a,b          thinning voxel, metres (default 0.1,0.15,0.2,0.3)\n"
    "  --max-corr a,b        fine correspondence distance, metres (default 0.5,0.75,1,1.5)\n"
    "  --max-iters a,b       outer iterations (default 32,64,128)\n"
    "  --eps a,b             convergence thresholds, rad = m (default 1e-3,1e-4,1e-5)\n"
    "  --huber a,b           Huber kernel, 0 = off (default 0,1,3)\n"
    "  --neighbors a,b       covariance_neighbors: k of the means' covariances, 0 = the\n"
    "                        Gaussians' own shapes (default 0,5,20)\n";

// A loop is wrong past these (the facades test's): a neighbouring bay, not drift.
constexpr double kWrongM = 0.5, kWrongDeg = 2.0;

struct Options {
  std::vector<std::pair<std::string, std::string>> sets;  // trials folder, ground truth
  std::size_t max_trials = 0;
  std::string base;  // a loop: section's keys (YAML) the variants start from; "": defaults
  std::vector<double> voxels{0.1, 0.15, 0.2, 0.3};
  std::vector<double> max_corr{0.5, 0.75, 1, 1.5};
  std::vector<double> max_iters{32, 64, 128};
  std::vector<double> eps{1e-3, 1e-4, 1e-5};
  std::vector<double> huber{0, 1, 3};
  std::vector<double> neighbors{0, 5, 20};
};

Options parse(int argc, char** argv) {
  Options o;
  core::CommandLine cl(argc, argv, "rmgs-bench-loop-register");
  while (cl.next()) {
    const std::string a = cl.arg();
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--trials") {
      o.sets.push_back({cl.value(), ""});
    } else if (a == "--gt") {
      if (o.sets.empty() || !o.sets.back().second.empty())
        cl.usage_error("--gt must follow its --trials");
      o.sets.back().second = cl.value();
    } else if (a == "--base") {
      o.base = cl.value();
    } else if (a == "--max-trials") {
      o.max_trials = static_cast<std::size_t>(bench::number_list(cl, a, 1, 1e6).at(0));
    } else if (a == "--voxels") {
      o.voxels = bench::number_list(cl, a, 0.01, 10);
    } else if (a == "--max-corr") {
      o.max_corr = bench::number_list(cl, a, 0.05, 50);
    } else if (a == "--max-iters") {
      o.max_iters = bench::number_list(cl, a, 1, 10000);
    } else if (a == "--eps") {
      o.eps = bench::number_list(cl, a, 1e-12, 1);
    } else if (a == "--huber") {
      o.huber = bench::number_list(cl, a, 0, 100);
    } else if (a == "--neighbors") {
      o.neighbors = bench::number_list(cl, a, 0, 1000);
    } else {
      cl.usage_error("unknown argument '" + a + "'");
    }
  }
  if (o.sets.empty()) cl.usage_error("at least one --trials DIR --gt F is needed");
  for (const auto& [dir, gt] : o.sets)
    if (gt.empty()) cl.usage_error("--trials " + dir + " has no --gt");
  return o;
}

// One setting of the loop closer's registration.
struct Variant {
  std::string name;
  loop::LoopClosureConfig config;
};

std::string number(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

std::vector<Variant> variants(const Options& o, const loop::LoopClosureConfig& d) {
  std::vector<Variant> out{{"defaults", d}};
  const auto add = [&](const std::vector<double>& values, double current, const char* name,
                       const std::function<void(loop::LoopClosureConfig&, double)>& set) {
    for (const double v : values) {
      if (v == current) continue;  // that is the defaults' row
      Variant x{std::string(name) + " " + number(v), d};
      set(x.config, v);
      out.push_back(std::move(x));
    }
  };
  add(o.voxels, d.voxel_m, "voxel_m", [](auto& c, double v) { c.voxel_m = v; });
  add(o.max_corr, d.gicp.max_correspondence_m, "fine_max_correspondence_m",
      [](auto& c, double v) { c.gicp.max_correspondence_m = v; });
  add(o.max_iters, d.gicp.max_iterations, "max_iterations",
      [](auto& c, double v) { c.gicp.max_iterations = static_cast<int>(v); });
  add(o.eps, d.gicp.rotation_eps_rad, "eps (rad = m)",
      [](auto& c, double v) { c.gicp.rotation_eps_rad = c.gicp.translation_eps_m = v; });
  add(o.huber, d.gicp.huber_delta, "huber_delta",
      [](auto& c, double v) { c.gicp.huber_delta = v; });
  add(o.neighbors, d.covariance_neighbors, "covariance_neighbors",
      [](auto& c, double v) { c.covariance_neighbors = static_cast<int>(v); });
  return out;
}

// A trial with the truth: the ground truth's T_from_to (IMU poses at the two stamps).
struct Scored {
  loop::LoopTrial trial;
  core::SE3 truth;
  double distance_m = 0;  // between the two nodes as the closer saw them
};

// What one registration of one trial gives.
struct Outcome {
  loop::GicpResult fine;
  loop::LoopJudgement judgement;
  double err_m = 0, err_deg = 0;          // the loop's T_from_to against the truth
  double odo_err_m = 0, odo_err_deg = 0;  // the odometry's T_from_to against the truth
  double ms = 0;
  bool passed() const {
    return judgement.verdict == loop::LoopVerdict::kAccepted ||
           judgement.verdict == loop::LoopVerdict::kConsistent;
  }
  bool wrong() const { return err_m > kWrongM || err_deg > kWrongDeg; }
};

double degrees(const core::SE3& T) {
  return T.rotation().log().norm() * 180.0 / M_PI;
}

// The trial's Gaussians thinned as the closer thins them, as its registration cloud.
loop::RegistrationCloud cloud(const map::Gaussians& g, const loop::LoopClosureConfig& c) {
  std::vector<std::size_t> all(g.size());
  for (std::size_t i = 0; i < all.size(); ++i)
    all[i] = i;
  return loop::loop_cloud(g, loop::thin_by_voxel(g, all, c.voxel_m), c);
}

Outcome replay(const Scored& s, const Variant& v) {
  const auto t0 = std::chrono::steady_clock::now();
  const loop::LoopTrial& t = s.trial;
  const loop::RegistrationCloud source = cloud(t.source, v.config);
  const loop::GicpTarget target(cloud(t.target, v.config));
  Outcome o;
  o.fine = loop::register_loop(source, target, t.coarse_first, v.config).fine;
  o.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  o.judgement = loop::judge_loop(o.fine, t.T_world_to, t.path_m, t.coarse_first, v.config);
  const core::SE3 measured = t.T_world_from.inverse() * o.fine.T_target_source * t.T_world_to;
  const core::SE3 odometry = t.T_world_from.inverse() * t.T_world_to;
  o.err_m = (s.truth.inverse() * measured).translation().norm();
  o.err_deg = degrees(s.truth.inverse() * measured);
  o.odo_err_m = (s.truth.inverse() * odometry).translation().norm();
  o.odo_err_deg = degrees(s.truth.inverse() * odometry);
  return o;
}

// The ground truth at every trial's two stamps.
std::vector<Scored> with_truth(const std::vector<loop::LoopTrial>& trials,
                               const storage::TumTrajectory& gt) {
  storage::TumTrajectory stamps;
  for (const loop::LoopTrial& t : trials)
    for (const core::TimeNs s : {t.from_stamp, t.to_stamp})
      stamps.push_back({s, core::SE3()});
  std::sort(stamps.begin(), stamps.end(),
            [](const auto& a, const auto& b) { return a.stamp < b.stamp; });
  stamps.erase(std::unique(stamps.begin(), stamps.end(),
                           [](const auto& a, const auto& b) { return a.stamp == b.stamp; }),
               stamps.end());
  std::map<core::TimeNs, core::SE3> at;
  for (const eval::PosePair& p : eval::associate(gt, stamps))
    at[p.stamp] = p.T_world_gt;
  std::vector<Scored> out;
  for (const loop::LoopTrial& t : trials) {
    if (!at.count(t.from_stamp) || !at.count(t.to_stamp)) continue;  // outside the truth
    out.push_back({t, at[t.from_stamp].inverse() * at[t.to_stamp],
                   (t.T_world_from.translation() - t.T_world_to.translation()).norm()});
  }
  return out;
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

// The trials' outcomes under one variant, as a table row's figures.
struct Summary {
  std::size_t trials = 0, converged = 0, passed = 0, applied = 0, wrong = 0, better = 0;
  std::vector<double> err_m, err_deg, odo_m, ms;
};

Summary summarize(const std::vector<Outcome>& outcomes) {
  Summary s;
  for (const Outcome& o : outcomes) {
    ++s.trials;
    s.ms.push_back(o.ms);
    if (o.fine.converged) ++s.converged;
    if (!o.passed()) continue;
    ++s.passed;
    if (o.judgement.verdict == loop::LoopVerdict::kAccepted) ++s.applied;
    if (o.wrong()) ++s.wrong;
    if (o.err_m < o.odo_err_m) ++s.better;
    s.err_m.push_back(o.err_m);
    s.err_deg.push_back(o.err_deg);
    s.odo_m.push_back(o.odo_err_m);
  }
  return s;
}

void print_summary_header(const char* first) {
  std::printf(
      "| %s | trials | converged | passed | applied | wrong | better than odometry | "
      "median error m | p90 error m | max error m | median error deg | p90 error deg | max error "
      "deg | odometry median m | median ms |\n",
      first);
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
}

void print_summary(const std::string& first, const Summary& s) {
  std::printf(
      "| %s | %zu | %zu | %zu | %zu | %zu | %zu | %.3f | %.3f | %.3f | %.2f | %.2f | %.2f | %.3f | "
      "%.0f |\n",
      first.c_str(), s.trials, s.converged, s.passed, s.applied, s.wrong, s.better,
      quantile(s.err_m, 0.5), quantile(s.err_m, 0.9), quantile(s.err_m, 1.0),
      quantile(s.err_deg, 0.5), quantile(s.err_deg, 0.9), quantile(s.err_deg, 1.0),
      quantile(s.odo_m, 0.5), quantile(s.ms, 0.5));
}

// The default registration's outcomes judged again under other gates (no re-registration).
std::vector<Outcome> rejudged(const std::vector<Scored>& trials, std::vector<Outcome> outcomes,
                              const loop::LoopClosureConfig& c) {
  for (std::size_t i = 0; i < outcomes.size(); ++i) {
    const loop::LoopTrial& t = trials[i].trial;
    outcomes[i].judgement =
        loop::judge_loop(outcomes[i].fine, t.T_world_to, t.path_m, t.coarse_first, c);
  }
  return outcomes;
}

void print_gates(const std::vector<Scored>& trials, const std::vector<Outcome>& base,
                 const loop::LoopClosureConfig& d) {
  std::printf("\n### acceptance gates (the defaults' registrations judged again)\n\n");
  print_summary_header("max_rmse_m / min_inlier_ratio");
  for (const double rmse : {0.15, 0.2, 0.25, 0.3, 0.4})
    for (const double ratio : {0.3, 0.5, 0.7}) {
      loop::LoopClosureConfig c = d;
      c.acceptance.max_rmse_m = rmse;
      c.acceptance.min_inlier_ratio = ratio;
      print_summary(number(rmse) + " / " + number(ratio), summarize(rejudged(trials, base, c)));
    }
  std::printf("\n### correction gate\n\n");
  print_summary_header("max_correction_m (+ 1 % of the path) / deg");
  for (const double m : {0.25, 0.5, 1.0, 2.0})
    for (const double deg : {2.0, 5.0}) {
      loop::LoopClosureConfig c = d;
      c.max_correction_m = m;
      c.max_correction_deg = deg;
      print_summary(number(m) + " / " + number(deg), summarize(rejudged(trials, base, c)));
    }
  std::printf(
      "\n### consistent-with-odometry threshold (passed = applied + consistent; applied "
      "loops below it are counted consistent instead)\n\n");
  print_summary_header("min_loop_correction_m / deg");
  for (const double m : {0.0, 0.02, 0.05, 0.1, 0.2}) {
    loop::LoopClosureConfig c = d;
    c.min_loop_correction_m = m;
    c.min_loop_correction_deg = m == 0 ? 0.0 : d.min_loop_correction_deg;
    print_summary(number(m) + " / " + number(c.min_loop_correction_deg),
                  summarize(rejudged(trials, base, c)));
  }
}

void print_distances(const std::vector<Scored>& trials, const std::vector<Outcome>& base) {
  std::printf("\n### candidate distance (the defaults' registrations)\n\n");
  print_summary_header("distance between the nodes, m");
  for (const double lo : {0.0, 5.0, 10.0, 15.0, 20.0}) {
    std::vector<Outcome> in_bin;
    for (std::size_t i = 0; i < trials.size(); ++i)
      if (trials[i].distance_m >= lo && trials[i].distance_m < lo + 5) in_bin.push_back(base[i]);
    if (!in_bin.empty()) print_summary(number(lo) + "-" + number(lo + 5), summarize(in_bin));
  }
}

std::vector<std::string> spread(const std::vector<std::string>& all, std::size_t max) {
  if (max == 0 || all.size() <= max) return all;
  std::vector<std::string> out;
  for (std::size_t i = 0; i < max; ++i)
    out.push_back(all[i * all.size() / max]);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  try {
    const loop::LoopClosureConfig base =
        o.base.empty() ? loop::LoopClosureConfig{}
                       : loop::parse_loop_closure_config(core::ConfigNode::load_file(o.base));
    const std::vector<Variant> vs = variants(o, base);
    std::vector<Scored> trials;
    std::vector<std::vector<Outcome>> outcomes(vs.size());  // [variant][trial]
    std::printf("## Loop registration on recorded trials\n\nmachine: %s\nsettings: %s\n",
                rmgs::bench::machine_name().c_str(),
                o.base.empty() ? "the defaults" : ("the defaults with " + o.base).c_str());
    for (const auto& [dir, gt_path] : o.sets) {
      const storage::TumTrajectory gt = storage::read_tum_trajectory(gt_path);
      const std::vector<std::string> files = spread(service::list_loop_trials(dir), o.max_trials);
      std::printf("trials: %s (%zu), ground truth %s\n", dir.c_str(), files.size(),
                  gt_path.c_str());
      for (std::size_t f = 0; f < files.size(); ++f) {
        const std::vector<Scored> one = with_truth({service::read_loop_trial(files[f])}, gt);
        if (one.empty()) continue;
        for (std::size_t v = 0; v < vs.size(); ++v)
          outcomes[v].push_back(replay(one[0], vs[v]));
        trials.push_back(one[0]);
        trials.back().trial.source = trials.back().trial.target = map::Gaussians();  // memory
        std::fprintf(stderr, "\r%s: trial %zu of %zu", dir.c_str(), f + 1, files.size());
      }
      std::fprintf(stderr, "\n");
    }
    std::printf(
        "\nEach trial registered as the loop closer does, one setting changed from the "
        "settings above (the first row) at a time. passed: accepted or consistent with the "
        "odometry; wrong: passed but more than %.1f m or %.0f deg from the ground truth's "
        "T_from_to; better than "
        "odometry: passed with a smaller translation error than the odometry's T_from_to. "
        "Errors over the passed ones.\n\n",
        kWrongM, kWrongDeg);
    print_summary_header("setting");
    for (std::size_t v = 0; v < vs.size(); ++v)
      print_summary(vs[v].name, summarize(outcomes[v]));
    print_gates(trials, outcomes[0], base);
    print_distances(trials, outcomes[0]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmgs-bench-loop-register: %s\n", e.what());
    return 1;
  }
  return 0;
}
