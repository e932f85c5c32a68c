// rmgs-bench-register: our Gaussian-GICP against PCL's GICP on one real LiDAR pair (by
// default small_gicp's, from ../shared/data), both from the identity on the same voxel-
// downsampled points with the same neighbour count, for a few voxel sizes and neighbour
// counts (GICP's answer on a real pair moves with both). Prints a markdown table naming the
// machine: rotation and translation error against the reference transform, iterations,
// median time of a few runs (covariances + k-d trees + registration, for both). The last
// line is gaussian_gicp_ms=<ms> (the first setting).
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

#ifndef RMGS_BENCH_SHARED_DATA
#define RMGS_BENCH_SHARED_DATA "../shared/data"
#endif

namespace {

using namespace rmgs;

constexpr const char* kUsage =
    "usage: rmgs-bench-register [--source F --target F --reference T.txt] [--voxels a,b]\n"
    "                           [--neighbors a,b] [--max-corr M] [--repeat N]\n"
    "  --source, --target  point clouds (.ply/.pcd); default: the small_gicp pair in\n"
    "                      " RMGS_BENCH_SHARED_DATA
    "/real/lidar_pair_small_gicp\n"
    "  --reference         T_target_source (4x4 text) the errors are measured against\n"
    "  --voxels a,b        voxel-grid downsampling of both clouds, metres (default 0.1,0.25)\n"
    "  --neighbors a,b     neighbours of a covariance, both methods (default 10,20)\n"
    "  --max-corr M        correspondence distance, both methods (default 1.0)\n"
    "  --repeat N          timed runs per method, median reported (default 5)\n";

struct Options {
  std::string dir = std::string(RMGS_BENCH_SHARED_DATA) + "/real/lidar_pair_small_gicp";
  std::string source = dir + "/source.ply", target = dir + "/target.ply",
              reference = dir + "/T_target_source.txt";
  std::vector<double> voxels{0.1, 0.25};
  std::vector<double> neighbors{10, 20};
  double max_corr = 1.0;
  int repeat = 5;
};

double positive(core::CommandLine& cl, const std::string& name) {
  const std::string v = cl.value();
  const auto x = core::parse_decimal(v);
  if (!x || *x <= 0) cl.usage_error(name + " must be a number > 0, got '" + v + "'");
  return *x;
}

std::vector<double> list(core::CommandLine& cl, const std::string& name, double lo, double hi) {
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
      o.voxels = list(cl, a, 1e-3, 100);
    } else if (a == "--neighbors") {
      o.neighbors = list(cl, a, 3, 1000);
    } else if (a == "--max-corr") {
      o.max_corr = positive(cl, a);
    } else if (a == "--repeat") {
      o.repeat = static_cast<int>(positive(cl, a));
      if (o.repeat < 1 || o.repeat > 1000) cl.usage_error("--repeat must be in [1, 1000]");
    } else {
      cl.usage_error("unknown argument '" + a + "'");
    }
  }
  return o;
}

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

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  try {
    const auto src_raw = loop::read_point_cloud(o.source);
    const auto tgt_raw = loop::read_point_cloud(o.target);
    const core::SE3 reference = loop::read_transform(o.reference);
    loop::GicpConfig config;
    config.max_correspondence_m = o.max_corr;

    std::printf("## Registration: ours (gaussian_gicp) vs PCL GICP\n\n");
    std::printf("machine: %s\n", rmgs::bench::machine_name().c_str());
    std::printf("input: %s, %s (%zu / %zu points); reference %s\n", o.source.c_str(),
                o.target.c_str(), src_raw.size(), tgt_raw.size(), o.reference.c_str());
    std::printf(
        "identity init, max correspondence %.2f m, median of %d runs; time includes "
        "both clouds' covariances and k-d trees\n\n",
        o.max_corr, o.repeat);
    std::printf(
        "| voxel (m) | points src/tgt | k | method | rotation error (deg) | "
        "translation error (cm) | iterations | converged | rmse (m) | inliers | "
        "time (ms) |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
    double first_ms = -1;
    for (const double voxel : o.voxels) {
      const auto src = loop::voxel_downsample(src_raw, voxel);
      const auto tgt = loop::voxel_downsample(tgt_raw, voxel);
      for (const double kd : o.neighbors) {
        const int k = static_cast<int>(kd);
        loop::CovarianceOptions cov;
        cov.k_neighbors = k;
        const Row rows[] = {
            timed("ours: gaussian_gicp", o.repeat,
                  [&] {
                    return loop::register_gaussian_gicp(loop::cloud_from_points(src, cov),
                                                        loop::cloud_from_points(tgt, cov),
                                                        core::SE3(), config);
                  }),
            timed("PCL GICP", o.repeat,
                  [&] { return loop::register_pcl_gicp(src, tgt, core::SE3(), config, k); }),
        };
        if (first_ms < 0) first_ms = rows[0].median_ms;
        for (const Row& r : rows)
          std::printf("| %.2f | %zu/%zu | %d | %s | %.4f | %.2f | %d | %s | %.3f | %.2f | %.1f |\n",
                      voxel, src.size(), tgt.size(), k, r.method,
                      loop::rotation_error_deg(reference, r.result.T_target_source),
                      100 * loop::translation_error_m(reference, r.result.T_target_source),
                      r.result.iterations, r.result.converged ? "yes" : "no", r.result.rmse_m,
                      r.result.inlier_ratio, r.median_ms);
      }
    }
    std::printf("\ngaussian_gicp_ms=%.1f\n", first_ms);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmgs-bench-register: %s\n", e.what());
    return 1;
  }
  return 0;
}
