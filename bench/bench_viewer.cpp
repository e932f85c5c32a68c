// rmgs-bench-viewer: the viewer's wire size and fidelity (issue 8's figures). For the
// trained donut PLY and the simulator's campus map: bytes per Gaussian of the tile frames
// (8 m tiles, zstd; in the z order the server sends, and in file order for comparison)
// without and with SH degree 1, beside the INRIA PLY (degree 3 and 0,
// measured by writing them) and antimatter15's .splat (32 B); then the PSNR of views
// rendered on the CPU backend from the decoded tiles against the same views of the
// full-precision Gaussians at the same SH degree (and against the full SH degree 3, which
// the wire does not carry). Prints markdown tables naming the machine.
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "core/command_line.hpp"
#include "eval/image_metrics.hpp"
#include "machine_name.hpp"
#include "map/bounds.hpp"
#include "render/backend.hpp"
#include "sim/presets.hpp"
#include "sim/scene_gaussians.hpp"
#include "storage/gaussian_ply.hpp"
#include "storage/tile_codec.hpp"

#ifndef RMGS_BENCH_SHARED_DATA
#define RMGS_BENCH_SHARED_DATA "../shared/data"
#endif

namespace {

using namespace rmgs;
namespace fs = std::filesystem;

// The Gaussians at SH degree `d` (<= their own): higher coefficients dropped.
map::Gaussians truncated(const map::Gaussians& g, int d) {
  map::Gaussians out(d);
  out.means = g.means;
  out.log_scales = g.log_scales;
  out.rotations = g.rotations;
  out.opacity_logits = g.opacity_logits;
  const int k = map::sh_coeffs_for_degree(d);
  out.sh.resize(g.size() * k * 3);
  for (std::size_t i = 0; i < g.size(); ++i)
    std::copy(g.sh_of(i), g.sh_of(i) + k * 3, out.sh_of(i));
  return out;
}

struct WireResult {
  std::size_t bytes = 0, tiles = 0;
  double encode_ms = 0;
  map::Gaussians decoded;
};

// Tiles `g`, encodes every tile, decodes the frames back into one set.
WireResult over_the_wire(const map::Gaussians& g, float tile_size, bool sh1,
                         bool spatial_order = false) {
  WireResult r;
  std::map<storage::TileKey, std::vector<std::uint32_t>> tiles;
  for (std::size_t i = 0; i < g.size(); ++i)
    tiles[storage::tile_key_of(g.means[i], tile_size)].push_back(std::uint32_t(i));
  r.decoded = map::Gaussians(sh1 && g.sh_degree >= 1 ? 1 : 0);
  std::vector<std::vector<std::uint8_t>> frames;
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& [key, idx] : tiles)
    frames.push_back(storage::tile_frame(
        storage::quantize_tile(key, tile_size, g, &idx,
                               {sh1, storage::kDefaultZstdLevel, spatial_order}),
        1));
  r.encode_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& f : frames) {
    r.bytes += f.size();
    r.decoded.append(storage::to_gaussians(storage::decode_tile(f.data(), f.size())));
  }
  r.tiles = tiles.size();
  return r;
}

std::size_t ply_bytes(const map::Gaussians& g, int degree) {
  const fs::path p = fs::temp_directory_path() / ("rmgs_bench_viewer_" + std::to_string(degree) +
                                                  "_" + std::to_string(::getpid()) + ".ply");
  storage::write_gaussian_ply(p.string(), truncated(g, degree));
  const std::size_t n = fs::file_size(p);
  fs::remove(p);
  return n;
}

eval::RgbImage render_rgb(const map::Gaussians& g, const render::Camera& cam) {
  render::BackendConfig cfg;
  cfg.kind = "cpu";
  auto backend = render::make_backend(cfg);
  backend->add(g, 0);
  const render::RenderImages img = backend->render(cam);
  eval::RgbImage out;
  out.width = img.width;
  out.height = img.height;
  out.rgb.assign(img.rgb.begin(), img.rgb.end());
  for (float& v : out.rgb)
    v = std::clamp(v, 0.0f, 1.0f);
  return out;
}

double mean_psnr(const map::Gaussians& reference, const map::Gaussians& test,
                 const std::vector<render::Camera>& views) {
  double sum = 0;
  for (const render::Camera& c : views)
    sum += eval::psnr(render_rgb(test, c), render_rgb(reference, c));
  return sum / double(views.size());
}

render::Camera camera(int w, int h, double f, const core::SE3& T_camera_world) {
  render::Camera c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = f;
  c.cx = 0.5 * (w - 1);
  c.cy = 0.5 * (h - 1);
  c.T_camera_world = T_camera_world;
  return c;
}

// Four views around the bounding box of `g`, 1.5 radii from its centre.
std::vector<render::Camera> orbit_views(const map::Gaussians& g) {
  const map::Bounds b = map::bounds_of(g);
  const Eigen::Vector3d& c = b.centre;
  const double r = b.radius;
  std::vector<render::Camera> out;
  for (int k = 0; k < 4; ++k) {
    const double a = k * M_PI / 2 + 0.3;
    const Eigen::Vector3d dir(std::cos(a), std::sin(a), 0.5);
    out.push_back(camera(640, 480, 520, render::look_at(c + dir.normalized() * 1.5 * r, c)));
  }
  return out;
}

struct Source {
  std::string name;
  map::Gaussians g;
  std::vector<render::Camera> views;
};

Source campus(std::size_t count) {
  Source s;
  s.name = "simulator campus (small_loop), " + std::to_string(count / 1000) + "k, SH 3";
  sim::SimPreset preset = sim::make_preset("small_loop");
  sim::Trajectory traj{preset.trajectory};
  preset.layout.road_centerline = traj.curve().sample(preset.road_sample_spacing_m);
  const sim::Scene scene = sim::build_campus(preset.layout);
  const sim::RayCaster caster(scene);
  sim::SceneGaussianParams p;
  p.count = count;
  p.views = 60;
  p.t_begin_s = 0;
  p.t_end_s = 30;
  s.g = sim::sample_scene_gaussians(caster, traj, preset.camera.intrinsics, preset.T_imu_camera, p);
  const auto& in = preset.camera.intrinsics;
  for (double t : {6.0, 12.0, 18.0, 24.0}) {
    render::Camera c =
        camera(640, 512, in.fx * 0.5, (traj.pose_world(t) * preset.T_imu_camera).inverse());
    c.fy = in.fy * 0.5;
    s.views.push_back(c);
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string ply = std::string(RMGS_BENCH_SHARED_DATA) + "/real/splat_ply/donut_3dgs.ply";
  std::size_t campus_count = 300000;
  float tile = 8.0f;
  core::CommandLine cl(argc, argv, "rmgs-bench-viewer");
  while (cl.next()) {
    const std::string a = cl.arg();
    if (a == "--ply") {
      ply = cl.value();
    } else if (a == "--campus") {
      const auto v = core::parse_decimal(cl.value());
      if (!v || *v < 0) cl.usage_error("--campus needs a Gaussian count >= 0");
      campus_count = std::size_t(*v);
    } else if (a == "--tile") {
      const auto v = core::parse_decimal(cl.value());
      if (!v || *v <= 0) cl.usage_error("--tile needs a size > 0 (m)");
      tile = float(*v);
    } else if (a == "-h" || a == "--help") {
      std::printf(
          "usage: rmgs-bench-viewer [--ply FILE] [--campus N] [--tile M]\n"
          "  --ply     a trained 3DGS PLY (default: the donut in ../shared/data; '' skips)\n"
          "  --campus  Gaussians sampled from the simulator's campus (default 300000; 0 skips)\n"
          "  --tile    tile size in metres (default 8)\n");
      return 0;
    } else {
      cl.usage_error("unknown argument " + a);
    }
  }
  try {
    std::vector<Source> sources;
    if (!ply.empty() && fs::exists(ply)) {
      Source s;
      s.g = storage::read_gaussian_ply(ply);
      s.name = fs::path(ply).filename().string() + ", " + std::to_string(s.g.size()) + ", SH " +
               std::to_string(s.g.sh_degree);
      s.views = orbit_views(s.g);
      sources.push_back(std::move(s));
    } else if (!ply.empty()) {
      std::fprintf(stderr, "rmgs-bench-viewer: no %s, skipped\n", ply.c_str());
    }
    if (campus_count > 0) sources.push_back(campus(campus_count));

    std::printf("Viewer tiles (%.0f m, zstd level %d) on %s\n\n", tile, storage::kDefaultZstdLevel,
                rmgs::bench::machine_name().c_str());
    std::printf(
        "| map | Gaussians | tiles | wire B/G, file order | wire B/G | wire+SH1 B/G | encode ms | "
        "PLY SH3 B/G | PLY SH0 B/G | .splat B/G |\n|---|---|---|---|---|---|---|---|---|---|\n");
    struct Psnr {
      double sh0 = 0, sh1 = -1, sh0_vs_full = 0, sh1_vs_full = -1;
    };
    std::vector<Psnr> psnrs;
    for (const Source& s : sources) {
      const double n = double(s.g.size());
      const WireResult w0 = over_the_wire(s.g, tile, false);
      const WireResult wz = over_the_wire(s.g, tile, false, true);
      const bool has_sh1 = s.g.sh_degree >= 1;
      WireResult w1;
      if (has_sh1) w1 = over_the_wire(s.g, tile, true, true);
      const double ply3 = s.g.sh_degree >= 3 ? double(ply_bytes(s.g, 3)) / n : -1;
      const double ply0 = double(ply_bytes(s.g, 0)) / n;
      char sh1_cell[32] = "—", ply3_cell[32] = "—";
      if (has_sh1) std::snprintf(sh1_cell, sizeof(sh1_cell), "%.2f", double(w1.bytes) / n);
      if (ply3 > 0) std::snprintf(ply3_cell, sizeof(ply3_cell), "%.1f", ply3);
      std::printf("| %s | %zu | %zu | %.2f | %.2f | %s | %.0f | %s | %.1f | 32 |\n", s.name.c_str(),
                  s.g.size(), w0.tiles, double(w0.bytes) / n, double(wz.bytes) / n, sh1_cell,
                  w0.encode_ms, ply3_cell, ply0);
      std::fflush(stdout);
      Psnr p;
      p.sh0 = mean_psnr(truncated(s.g, 0), w0.decoded, s.views);
      p.sh0_vs_full = mean_psnr(s.g, w0.decoded, s.views);
      if (has_sh1) {
        p.sh1 = mean_psnr(truncated(s.g, 1), w1.decoded, s.views);
        p.sh1_vs_full = mean_psnr(s.g, w1.decoded, s.views);
      }
      psnrs.push_back(p);
    }
    std::printf(
        "\nPSNR (dB, mean of %s views, CPU backend) of renders from the decoded tiles against "
        "the full-precision Gaussians at the same SH degree (target >= 40), and against the "
        "full SH degree of the map:\n\n",
        "4");
    std::printf(
        "| map | wire SH0 vs SH0 | wire SH1 vs SH1 | wire SH0 vs full | wire SH1 vs full |\n"
        "|---|---|---|---|---|\n");
    for (std::size_t i = 0; i < sources.size(); ++i) {
      const Psnr& p = psnrs[i];
      char a[32] = "—", b[32] = "—";
      if (p.sh1 >= 0) std::snprintf(a, sizeof(a), "%.1f", p.sh1);
      if (p.sh1_vs_full >= 0) std::snprintf(b, sizeof(b), "%.1f", p.sh1_vs_full);
      std::printf("| %s | %.1f | %s | %.1f | %s |\n", sources[i].name.c_str(), p.sh0, a,
                  p.sh0_vs_full, b);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmgs-bench-viewer: %s\n", e.what());
    return 1;
  }
  return 0;
}
