// rmgs-register: the rigid transform between two point clouds or two Gaussian maps, by our
// Gaussian-GICP (loop/gaussian_gicp.hpp, the loop closer's registration) or by PCL's GICP
// (the reference implementation), from an initial guess.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/command_line.hpp"
#include "core/error.hpp"
#include "loop/gaussian_gicp.hpp"
#include "loop/pcl_gicp.hpp"
#include "loop/registration_cloud.hpp"
#include "loop/registration_io.hpp"
#include "storage/gaussian_ply.hpp"

namespace {

using namespace rmgs;

struct Options {
  std::string source, target, init;
  std::string method = "gaussian_gicp";
  double voxel = loop::kScanVoxelM;
  loop::GicpConfig gicp;
  loop::AcceptanceConfig acceptance;
  int neighbors = loop::CovarianceOptions{}.k_neighbors;
};

// The usage text, with the defaults of Options.
void print_usage() {
  const Options d;
  std::printf(
      "usage: rmgs-register SOURCE TARGET [--init T.txt] [--method gaussian_gicp|gicp]\n"
      "                     [--voxel M] [--max-corr M] [--max-iters N] [--neighbors K]\n"
      "                     [--max-rmse M] [--min-inlier-ratio R]\n"
      "\n"
      "Estimates T_target_source, the rigid transform that maps SOURCE's points into TARGET's\n"
      "frame. SOURCE and TARGET are point clouds (.ply, .pcd: x y z, other fields ignored,\n"
      "(0,0,0) no-return points dropped) or INRIA 3DGS Gaussian PLYs (recognized by their\n"
      "scale_0 / rot_0 properties), in any mix.\n"
      "\n"
      "Methods:\n"
      "  gaussian_gicp  ours (the loop closer's): each element is a Gaussian whose covariance\n"
      "                 is regularized to eigenvalues (1, 1, 1e-3) m^2 (plane-to-plane GICP);\n"
      "                 points get theirs from their K nearest neighbours, Gaussians from\n"
      "                 their scales and rotation. Levenberg-Marquardt on SE(3). (default)\n"
      "  gicp           PCL's pcl::GeneralizedIterativeClosestPoint on the points (on the\n"
      "                 means of Gaussians), the reference implementation: its own K-neighbour\n"
      "                 covariances, same regularization, BFGS inner optimizer\n"
      "\n"
      "  --init FILE     initial T_target_source: 4x4 (or 3x4) numbers, row-major (default I)\n"
      "  --voxel M       thin both inputs to one element per M-metre voxel first: the centroid\n"
      "                  of its points, or its first Gaussian (default %g; 0: keep all)\n"
      "  --max-corr M    pairs farther apart than M metres are outliers (default %g)\n"
      "  --max-iters N   outer iterations (default %d)\n"
      "  --neighbors K   neighbours of a point's covariance (default %d)\n"
      "  --max-rmse M    acceptance: inlier point RMSE at most M metres (default %g, the\n"
      "                  loop closer's; raw LiDAR scans at 0.1 m voxels measure ~0.2 when\n"
      "                  right, ~0.27 at 0.25 m)\n"
      "  --min-inlier-ratio R  acceptance: at least this fraction of SOURCE has a pair\n"
      "                  (default %g)\n"
      "  -h, --help      this text\n"
      "\n"
      "Prints the inputs, T (4x4), whether it converged, iterations, the residual (mean squared\n"
      "Mahalanobis distance and point RMSE in metres), inliers, whether the acceptance test\n"
      "(converged, inlier ratio, RMSE) passes, and the time; the last line is\n"
      "  T=<16 numbers, row-major>\n"
      "Exit status: 0 a transform was estimated (converged or not: see the output), 1 bad\n"
      "input, 2 bad usage.\n",
      d.voxel, d.gicp.max_correspondence_m, d.gicp.max_iterations, d.neighbors,
      d.acceptance.max_rmse_m, d.acceptance.min_inlier_ratio);
}

std::string shortest(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

double number(core::CommandLine& cl, const std::string& option, double lo, double hi) {
  const std::string v = cl.value();
  const auto x = core::parse_decimal(v);
  if (!x || *x < lo || *x > hi)
    cl.usage_error(option + " must be a number in [" + shortest(lo) + ", " + shortest(hi) +
                   "], got '" + v + "'");
  return *x;
}

int whole(core::CommandLine& cl, const std::string& option, int lo, int hi) {
  const std::string v = cl.value();
  const auto x = core::parse_decimal(v);
  if (!x || *x < lo || *x > hi || *x != static_cast<double>(static_cast<int>(*x)))
    cl.usage_error(option + " must be a whole number in [" + std::to_string(lo) + ", " +
                   std::to_string(hi) + "], got '" + v + "'");
  return static_cast<int>(*x);
}

Options parse(int argc, char** argv) {
  Options o;
  core::CommandLine cl(argc, argv, "rmgs-register");
  std::vector<std::string> inputs;
  while (cl.next()) {
    const std::string a = cl.arg();
    if (a == "-h" || a == "--help") {
      print_usage();
      std::exit(0);
    } else if (a == "--init") {
      o.init = cl.value();
    } else if (a == "--method") {
      o.method = cl.value();
      if (o.method != "gaussian_gicp" && o.method != "gicp")
        cl.usage_error("--method must be gaussian_gicp or gicp, got '" + o.method + "'");
    } else if (a == "--voxel") {
      o.voxel = number(cl, a, 0.0, 100.0);
    } else if (a == "--max-corr") {
      o.gicp.max_correspondence_m = number(cl, a, 1e-3, 1000.0);
    } else if (a == "--max-iters") {
      o.gicp.max_iterations = whole(cl, a, 1, 100000);
    } else if (a == "--max-rmse") {
      o.acceptance.max_rmse_m = number(cl, a, 1e-6, 1000.0);
    } else if (a == "--min-inlier-ratio") {
      o.acceptance.min_inlier_ratio = number(cl, a, 0.0, 1.0);
    } else if (a == "--neighbors") {
      o.neighbors = whole(cl, a, 3, 1000);
    } else if (!a.empty() && a[0] == '-') {
      cl.usage_error("unknown option '" + a + "'");
    } else {
      inputs.push_back(a);
    }
  }
  if (inputs.size() != 2)
    cl.usage_error("expected SOURCE and TARGET, got " + std::to_string(inputs.size()) + " file(s)");
  o.source = inputs[0];
  o.target = inputs[1];
  return o;
}

// One input: its points (or Gaussian means) and its registration cloud, both thinned.
struct Input {
  bool gaussians = false;
  std::size_t raw = 0;
  std::vector<Eigen::Vector3d> points;
  loop::RegistrationCloud cloud;
};

// The first Gaussian of each voxel (Gaussians are not averaged: their shapes would blur).
std::vector<std::size_t> first_per_voxel(const map::Gaussians& g, double voxel) {
  std::vector<Eigen::Vector3d> means(g.size());
  for (std::size_t i = 0; i < g.size(); ++i)
    means[i] = g.means[i].cast<double>();
  if (voxel > 0) return loop::voxel_representatives(means, voxel);
  std::vector<std::size_t> all(g.size());
  for (std::size_t i = 0; i < all.size(); ++i)
    all[i] = i;
  return all;
}

Input load(const std::string& path, const Options& o) {
  Input in;
  loop::CovarianceOptions cov;
  cov.k_neighbors = o.neighbors;
  in.gaussians = storage::is_gaussian_ply(path);
  if (in.gaussians) {
    const map::Gaussians g = storage::read_gaussian_ply(path);
    if (g.size() == 0) throw core::InputError(path + ": no Gaussians");
    in.raw = g.size();
    const std::vector<std::size_t> keep = first_per_voxel(g, o.voxel);
    for (const std::size_t i : keep)
      in.points.push_back(g.means[i].cast<double>());
    if (o.method == "gaussian_gicp") in.cloud = loop::cloud_from_gaussians(g, keep, cov);
  } else {
    std::vector<Eigen::Vector3d> pts = loop::read_point_cloud(path);
    in.raw = pts.size();
    in.points = o.voxel > 0 ? loop::voxel_downsample(pts, o.voxel) : std::move(pts);
    if (in.points.size() < 3) throw core::InputError(path + ": fewer than 3 points after thinning");
    if (o.method == "gaussian_gicp") in.cloud = loop::cloud_from_points(in.points, cov);
  }
  return in;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  try {
    const core::SE3 init = o.init.empty() ? core::SE3() : loop::read_transform(o.init);
    const Input src = load(o.source, o);
    const Input tgt = load(o.target, o);
    const auto describe = [&](const char* role, const std::string& path, const Input& in) {
      std::printf("%s: %s (%zu %s, %zu after %.3g m voxels)\n", role, path.c_str(), in.raw,
                  in.gaussians ? "Gaussians" : "points", in.points.size(), o.voxel);
    };
    std::printf("method: %s\n", o.method.c_str());
    describe("source", o.source, src);
    describe("target", o.target, tgt);

    const loop::GicpResult r =
        o.method == "gaussian_gicp"
            ? loop::register_gaussian_gicp(src.cloud, tgt.cloud, init, o.gicp)
            : loop::register_pcl_gicp(src.points, tgt.points, init, o.gicp, o.neighbors);

    const core::Mat4 T = r.T_target_source.matrix();
    std::printf("T_target_source:\n");
    for (int i = 0; i < 4; ++i)
      std::printf("  %12.9f %12.9f %12.9f %12.6f\n", T(i, 0), T(i, 1), T(i, 2), T(i, 3));
    std::printf("converged: %s\n", r.converged ? "yes" : "no");
    std::printf("iterations: %d\n", r.iterations);
    std::printf("residual: mean_mahalanobis_sq=%.4g rmse_m=%.4f\n", r.mean_mahalanobis_sq,
                r.rmse_m);
    std::printf("inliers: %zu of %zu (%.3f)\n", r.inliers, src.points.size(), r.inlier_ratio);
    std::printf("accepted: %s (converged, inlier ratio >= %.2f, rmse <= %.2f m)\n",
                loop::is_accepted(r, o.acceptance) ? "yes" : "no", o.acceptance.min_inlier_ratio,
                o.acceptance.max_rmse_m);
    std::printf("time_ms: %.1f\n", 1e3 * r.seconds);
    std::printf("T=%s\n", loop::format_transform_row_major(r.T_target_source).c_str());
  } catch (const core::InputError& e) {
    std::fprintf(stderr, "rmgs-register: %s\n", e.what());
    return 1;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "rmgs-register: %s\n", e.what());
    return 1;
  }
  return 0;
}
