// rmgs-bench-register: our Gaussian-GICP against PCL's GICP on one real LiDAR pair (by
// default small_gicp's, from ../shared/data), both from the identity on the same voxel-
// downsampled points with the same neighbour count: the sweeps that choose rmgs-register's
// defaults (GICP's answer on a real pair moves with the voxel size and neighbour count).
// Prints markdown tables naming the machine: a grid of voxel sizes × neighbour counts, then
// correspondence distances and convergence thresholds at the default voxel and k; each row
// has the rotation and translation error against the reference transform, iterations and
// the median time of a few runs (covariances + k-d trees + registration, for both). The
// last line is gaussian_gicp_ms=<ms> (the defaults' row).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "core/command_line.hpp"
#include "core/error.hpp"
#include "loop/gaussian_gicp.hpp"
#include "loop/pcl_gicp.hpp"
#include "loop/registration_cloud.hpp"
#include "loop/registration_io.hpp"
#include "machine_name.hpp"
#include "number_list.hpp"

#ifndef RMGS_BENCH_SHARED_DATA
#define RMGS_BENCH_SHARED_DATA "../shared/data"
#endif

namespace {

using namespace rmgs;

constexpr const char* kUsage =
    "usage: rmgs-bench-register [--source F --target F --reference T.txt] [--voxels a,b]\n"
    "                           [--neighbors a,b] [--max-corr a,b] [--eps a,b] [--repeat N]\n"
    "  --source, --target  point clouds (.ply/.pcd); default: the small_gicp pair in\n"
    "                      " RMGS_BENCH_SHARED_DATA
    "/real/lidar_pair_small_gicp\n"
    "  --reference         T_target_source (4x4 text) the errors are measured against\n"
    "  --voxels a,b        voxel-grid downsampling of both clouds, metres, the grid's rows\n"
    "                      (default 0.05,0.1,0.15,0.2,0.25)\n"
    "  --neighbors a,b     neighbours of a covariance, both methods, the grid's columns\n"
    "                      (default 5,7,10,15,20,30)\n"
    "  --max-corr a,b      correspondence distances at the default voxel and k (default\n"
    "                      0.25,0.5,1,2,3)\n"
    "  --eps a,b           convergence thresholds (rotation rad = translation m) at the\n"
    "                      default voxel and k (default 1e-3,1e-4,1e-5,1e-6)\n"
    "  --repeat N          timed runs per method, median reported (default 3)\n";

struct Options {
  std::string dir = std::string(RMGS_BENCH_SHARED_DATA) + "/real/lidar_pair_small_gicp";
  std::string source = dir + "/source.ply", target = dir + "/target.ply",
              reference = dir + "/T_target_source.txt";
  std::vector<double> voxels{0.05, 0.1, 0.15, 0.2, 0.25};
  std::vector<double> neighbors{5, 7, 10, 15, 20, 30};
  std::vector<double> max_corr{0.25, 0.5, 1, 2, 3};
  std::vector<double> eps{1e-3, 1e-4, 1e-5, 1e-6};
  int repeat = 3;
};

double positive(core::CommandLine& cl, const std::string& name) {
  const std::string v = cl.value();
  const auto x = core::parse_decimal(v);
  if (!x || *x <= 0) cl.usage_error(name + " must be a number > 0, got '" + v + "'");
  return *x;
}

Options parse(int argc, char** argv) {
  Options o;
  core::CommandLine cl(argc, argv, "rmgs-bench-register");
  while (cl.next()) {
    const std::string a = cl.arg();
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--source") {
      o.source = cl.value();
    } else if (a == "--target") {
      o.target = cl.value();
    } else if (a == "--reference") {
      o.reference = cl.value();
    } else if (a == "--voxels") {
      o.voxels = bench::number_list(cl, a, 1e-3, 100);
    } else if (a == "--neighbors") {
      o.neighbors = bench::number_list(cl, a, 3, 1000);
    } else if (a == "--max-corr") {
      o.max_corr = bench::number_list(cl, a, 1e-3, 100);
    } else if (a == "--eps") {
      o.eps = bench::number_list(cl, a, 1e-12, 1);
    } else if (a == "--repeat") {
      o.repeat = static_cast<int>(positive(cl, a));
      if (o.repeat < 1 || o.repeat > 1000) cl.usage_error("--repeat must be in [1, 1000]");
    } else {
      cl.usage_error("unknown argument '" + a + "'");
    }
  }
  return o;
}

// One registration setting, run by both methods.
struct Setting {
  double voxel = loop::kScanVoxelM;
  int k = loop::CovarianceOptions{}.k_neighbors;
  loop::GicpConfig gicp;
};

struct Row {
  const char* method;
  loop::GicpResult result;
  double median_ms = 0;
};

// Runs `f` (which returns a GicpResult) repeat times; keeps the last result, the median time.
template <class F>
Row timed(const char* method, int repeat, F&& f) {
  Row row{method, {}, 0};
  std::vector<double> ms;
  for (int i = 0; i < repeat; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    row.result = f();
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  row.median_ms = ms[ms.size() / 2];
  return row;
}

struct Pair {
  std::vector<Eigen::Vector3d> source, target;
  core::SE3 reference;
};

void print_header() {
  std::printf(
      "| voxel (m) | points src/tgt | k | max corr (m) | eps | method | rotation error (deg) | "
      "translation error (cm) | iterations | converged | rmse (m) | inliers | time (ms) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
}

// Both methods' rows for one setting; returns ours' median time.
double print_setting(const Pair& raw, const Setting& s, int repeat) {
  const auto src = loop::voxel_downsample(raw.source, s.voxel);
  const auto tgt = loop::voxel_downsample(raw.target, s.voxel);
  loop::CovarianceOptions cov;
  cov.k_neighbors = s.k;
  const Row rows[] = {
      timed("ours: gaussian_gicp", repeat,
            [&] {
              return loop::register_gaussian_gicp(loop::cloud_from_points(src, cov),
                                                  loop::cloud_from_points(tgt, cov), core::SE3(),
                                                  s.gicp);
            }),
      timed("PCL GICP", repeat,
            [&] { return loop::register_pcl_gicp(src, tgt, core::SE3(), s.gicp, s.k); }),
  };
  for (const Row& r : rows)
    std::printf(
        "| %.2f | %zu/%zu | %d | %.2f | %.0e | %s | %.4f | %.3f | %d | %s | %.3f | %.2f | %.1f |\n",
        s.voxel, src.size(), tgt.size(), s.k, s.gicp.max_correspondence_m, s.gicp.rotation_eps_rad,
        r.method, loop::rotation_error_deg(raw.reference, r.result.T_target_source),
        100 * loop::translation_error_m(raw.reference, r.result.T_target_source),
        r.result.iterations, r.result.converged ? "yes" : "no", r.result.rmse_m,
        r.result.inlier_ratio, r.median_ms);
  std::fflush(stdout);
  return rows[0].median_ms;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  try {
    const Pair raw{loop::read_point_cloud(o.source), loop::read_point_cloud(o.target),
                   loop::read_transform(o.reference)};
    const Setting defaults;
    std::printf("## Registration: ours (gaussian_gicp) vs PCL GICP\n\n");
    std::printf("machine: %s\n", rmgs::bench::machine_name().c_str());
    std::printf("input: %s, %s (%zu / %zu points); reference %s\n", o.source.c_str(),
                o.target.c_str(), raw.source.size(), raw.target.size(), o.reference.c_str());
    std::printf(
        "identity init, median of %d runs; time includes both clouds' covariances and k-d "
        "trees. Defaults: voxel %.2f m, k %d, max corr %.2f m, eps %.0e, %d iterations at "
        "most\n\n",
        o.repeat, defaults.voxel, defaults.k, defaults.gicp.max_correspondence_m,
        defaults.gicp.rotation_eps_rad, defaults.gicp.max_iterations);
    std::printf("### voxel size × neighbours\n\n");
    print_header();
    for (const double voxel : o.voxels)
      for (const double k : o.neighbors) {
        Setting s = defaults;
        s.voxel = voxel;
        s.k = static_cast<int>(k);
        print_setting(raw, s, o.repeat);
      }
    std::printf("\n### correspondence distance (default voxel and k)\n\n");
    print_header();
    double defaults_ms = -1;
    for (const double corr : o.max_corr) {
      Setting s = defaults;
      s.gicp.max_correspondence_m = corr;
      const double ms = print_setting(raw, s, o.repeat);
      if (corr == defaults.gicp.max_correspondence_m) defaults_ms = ms;
    }
    std::printf("\n### convergence thresholds (default voxel and k)\n\n");
    print_header();
    for (const double eps : o.eps) {
      Setting s = defaults;
      s.gicp.rotation_eps_rad = s.gicp.translation_eps_m = eps;
      print_setting(raw, s, o.repeat);
    }
    std::printf("\ngaussian_gicp_ms=%.1f\n", defaults_ms);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmgs-bench-register: %s\n", e.what());
    return 1;
  }
  return 0;
}
