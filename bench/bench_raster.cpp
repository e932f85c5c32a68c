// rmgs-bench-raster: forward and forward+backward times of a render backend at 640×512 and
// 1280×1024 for 100k, 300k and 1M Gaussians, on Gaussians sampled from the simulator's
// campus (or loaded from a PLY), seen from a pose on the trajectory. Prints a markdown
// table naming the machine; the last line is fwd_bwd_ms_300k_640x512=<ms>.
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "core/allocator_tuning.hpp"
#include "core/command_line.hpp"
#include "machine_name.hpp"
#include "map/bounds.hpp"
#include "render/backend.hpp"
#include "render/cpu/simd_level.hpp"
#include "sim/presets.hpp"
#include "sim/scene_gaussians.hpp"
#include "storage/gaussian_ply.hpp"

namespace {

using namespace rmgs;

struct Options {
  std::string backend = "cpu";
  std::string ply;
  std::vector<std::size_t> counts{100000, 300000, 1000000};
  std::vector<std::pair<int, int>> sizes{{640, 512}, {1280, 1024}};
  int repeat = 5;
  int threads = 0;  // 0: all cores
};

// "640x512,1280x1024" as (width, height) pairs; throws naming the bad item.
std::vector<std::pair<int, int>> parse_sizes(const std::string& v) {
  std::vector<std::pair<int, int>> out;
  for (std::size_t p = 0; p <= v.size();) {
    const std::size_t q = std::min(v.find(',', p), v.size());
    const std::string item = v.substr(p, q - p);
    int w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(item.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || x != 'x' || w <= 0 ||
        h <= 0)
      throw std::invalid_argument("--sizes: '" + item + "' is not WIDTHxHEIGHT");
    out.emplace_back(w, h);
    p = q + 1;
  }
  return out;
}

void usage() {
  std::printf(
      "usage: rmgs-bench-raster [--backend cpu|cuda|auto] [--ply FILE] [--counts a,b,c] "
      "[--repeat N]\n"
      "                         [--sizes WxH,...] [--threads N]\n"
      "  --backend  render backend (default cpu)\n"
      "  --ply      Gaussians from an INRIA 3DGS PLY instead of the simulator's campus; the\n"
      "             camera looks at its bounding box and counts larger than the file repeat it\n"
      "  --counts   Gaussian counts (default 100000,300000,1000000)\n"
      "  --repeat   timed runs per cell, median reported (default 5)\n"
      "  --sizes    image sizes (default 640x512,1280x1024; the last line needs 640x512)\n"
      "  --threads  worker threads (default: all cores)\n"
      "environment: RMGS_RASTER_SIMD=portable|avx2|avx512 picks the CPU backend's kernels\n"
      "  (default: the best this CPU has)\n");
}

template <class F>
double median_ms(int repeat, F&& f) {
  std::vector<double> ms;
  f();  // warm-up: allocations, caches
  for (int i = 0; i < repeat; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

// The campus seen from the simulator's small_loop camera at t = 12 s.
struct CampusScene {
  sim::SimPreset preset = sim::make_preset("small_loop");
  sim::Trajectory traj{preset.trajectory};
  sim::Scene scene;
  std::unique_ptr<sim::RayCaster> caster;
  CampusScene() {
    preset.layout.road_centerline = traj.curve().sample(preset.road_sample_spacing_m);
    scene = sim::build_campus(preset.layout);
    caster = std::make_unique<sim::RayCaster>(scene);
  }
  core::SE3 T_camera_world() const {
    return (traj.pose_world(12.0) * preset.T_imu_camera).inverse();
  }
};

render::Camera make_camera(int w, int h, const core::SE3& T_camera_world) {
  render::Camera c;
  c.width = w;
  c.height = h;
  // FAST-LIVO2's camera: 1280×1024 with f = 1293.6; half of it at 640×512.
  const double s = w / 1280.0;
  c.fx = 1293.56944 * s;
  c.fy = 1293.3155 * s;
  c.cx = 0.5 * (w - 1);
  c.cy = 0.5 * (h - 1);
  c.T_camera_world = T_camera_world;
  return c;
}

// A camera 1.5 bounding-box radii from the centre of `g`, looking at it.
core::SE3 look_at_bounds(const map::Gaussians& g) {
  const map::Bounds b = map::bounds_of(g);
  const Eigen::Vector3d& c = b.centre;
  const double r = b.radius;
  return render::look_at(c + Eigen::Vector3d(0.3, -1.0, 0.4).normalized() * 1.5 * r, c);
}

// `base` repeated (with a small shift per copy) up to n Gaussians, or its first n.
map::Gaussians resized(const map::Gaussians& base, std::size_t n) {
  map::Gaussians out(base.sh_degree);
  for (std::size_t copy = 0; out.size() < n; ++copy) {
    map::Gaussians part = base;
    if (part.size() > n - out.size()) {
      std::vector<std::uint8_t> keep(part.size(), 0);
      std::fill(keep.begin(), keep.begin() + (n - out.size()), 1);
      part.keep_if(keep);
    }
    for (auto& m : part.means)
      m += Eigen::Vector3f(0.003f, 0.002f, 0.001f) * float(copy);
    out.append(part);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  rmgs::core::CommandLine cl(argc, argv, "rmgs-bench-raster");
  while (cl.next()) {
    const std::string a = cl.arg();
    const auto value = [&cl] { return cl.value(); };
    if (a == "--backend") {
      o.backend = value();
    } else if (a == "--ply") {
      o.ply = value();
    } else if (a == "--repeat") {
      o.repeat = std::max(1, std::stoi(value()));
    } else if (a == "--threads") {
      o.threads = std::max(1, std::stoi(value()));
    } else if (a == "--sizes") {
      try {
        o.sizes = parse_sizes(value());
      } catch (const std::exception& e) {
        std::fprintf(stderr, "rmgs-bench-raster: %s\n", e.what());
        return 2;
      }
    } else if (a == "--counts") {
      o.counts.clear();
      std::string v = value();
      for (std::size_t p = 0; p <= v.size();) {
        const std::size_t q = std::min(v.find(',', p), v.size());
        o.counts.push_back(std::stoull(v.substr(p, q - p)));
        p = q + 1;
      }
    } else if (a == "-h" || a == "--help") {
      usage();
      return 0;
    } else {
      std::fprintf(stderr, "rmgs-bench-raster: unknown option %s\n", a.c_str());
      usage();
      return 2;
    }
  }
  core::keep_freed_memory();  // per-call buffers are recycled, as in the server
  std::unique_ptr<tbb::global_control> thread_limit;
  if (o.threads > 0)
    thread_limit = std::make_unique<tbb::global_control>(
        tbb::global_control::max_allowed_parallelism, std::size_t(o.threads));
  try {
    render::BackendConfig cfg;
    cfg.kind = o.backend;
    // Each row on its own input: from a PLY, its first n Gaussians (repeated when short);
    // on the campus, n Gaussians sampled over the same views, so the splats of a row
    // cover the scene as a map of that size would.
    std::unique_ptr<CampusScene> campus;
    map::Gaussians ply;
    core::SE3 T_cw;
    std::string source;
    if (!o.ply.empty()) {
      ply = storage::read_gaussian_ply(o.ply);
      T_cw = look_at_bounds(ply);
      source = o.ply;
    } else {
      campus = std::make_unique<CampusScene>();
      T_cw = campus->T_camera_world();
      source = "simulator campus (small_loop), SH degree 3";
    }
    const auto gaussians = [&](std::size_t n) {
      if (!campus) return resized(ply, n);
      // The local map in front of the benchmark view: sampled from views over the 0.5 s
      // before it, so most of it is in the frustum (what the optimizer renders each step).
      sim::SceneGaussianParams p;
      p.count = n;
      p.views = 10;
      p.t_begin_s = 11.5;
      p.t_end_s = 12.0;
      return sim::sample_scene_gaussians(*campus->caster, campus->traj,
                                         campus->preset.camera.intrinsics,
                                         campus->preset.T_imu_camera, p);
    };
    const std::string kernels = o.backend == "cpu"
                                    ? std::string(" (") +
                                          render::cpu::simd_level_name(render::cpu::simd_level()) +
                                          " kernels; RMGS_RASTER_SIMD overrides)"
                                    : std::string();
    const std::string workers =
        o.threads > 0 ? ", " + std::to_string(o.threads) + " used" : std::string();
    std::printf("Rasterizer benchmark: %s backend%s on %s%s\n", o.backend.c_str(), kernels.c_str(),
                rmgs::bench::machine_name().c_str(), workers.c_str());
    std::printf("Gaussians: %s; median of %d runs\n\n", source.c_str(), o.repeat);
    std::printf("| Gaussians | image | visible | forward ms | forward+backward ms |\n");
    std::printf("|---|---|---|---|---|\n");
    double key = -1;
    for (std::size_t n : o.counts) {
      auto backend = render::make_backend(cfg);
      backend->add(gaussians(n), 0);
      for (const auto& [w, h] : o.sizes) {
        const render::Camera cam = make_camera(w, h, T_cw);
        render::RenderImages img;
        const double fwd = median_ms(o.repeat, [&] { img = backend->render(cam); });
        const std::size_t visible =
            std::count(img.visible.begin(), img.visible.end(), std::uint8_t{1});
        // dL/dimage of an L1 loss against a grey image: the realistic dense gradient.
        render::ImageGrads grads;
        grads.rgb.resize(img.rgb.size());
        for (std::size_t i = 0; i < img.rgb.size(); ++i)
          grads.rgb[i] = (img.rgb[i] > 0.5f ? 1.f : -1.f) / float(img.rgb.size());
        grads.depth.assign(img.depth.size(), 1e-6f);
        // One gradient buffer for all runs, as a training loop keeps it.
        render::GaussianGrads out;
        const double fb = median_ms(o.repeat, [&] { backend->render_gradients(cam, grads, out); });
        std::printf("| %zu | %dx%d | %zu | %.1f | %.1f |\n", n, w, h, visible, fwd, fb);
        std::fflush(stdout);
        if (n == 300000 && w == 640) key = fb;
      }
    }
    if (key >= 0) std::printf("\nfwd_bwd_ms_300k_640x512=%.1f\n", key);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmgs-bench-raster: %s\n", e.what());
    return 1;
  }
  return 0;
}
