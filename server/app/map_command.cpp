// The mapping command of `rmgs-map` and `rmgs run`: builds a Gaussian map from a bag
// through service::Pipeline (the front-end or given poses, the mapper and the map
// optimizer), then the held-out evaluation; writes the map, a report and view PNGs.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include "app/map_command.hpp"
#include "bag/dataset_config.hpp"
#include "core/allocator_tuning.hpp"
#include "core/command_line.hpp"
#include "core/config_node.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/progress_bar.hpp"
#include "eval/lpips.hpp"
#include "frontend/frontend_config.hpp"
#include "mapping/ffm/ffm_config.hpp"
#include "sensors/sensor_config.hpp"
#include "service/mapping_report.hpp"
#include "service/offline_mapping.hpp"
#include "service/pipeline_config.hpp"
#include "storage/tum_trajectory.hpp"

namespace {

using namespace rmgs;

const char* g_tool = "rmgs-map";

void usage(std::FILE* f) {
  std::fprintf(f, "usage: %s", g_tool);
  std::fprintf(
      f,
      " BAG --dataset D.yaml --sensors S.yaml --out DIR [options]\n"
      "  BAG              ROS1 bag: point clouds and camera images (and IMU without --poses)\n"
      "  --dataset        topic configuration (config/datasets/*.yaml); its evaluation:\n"
      "                   section names the held-out views\n"
      "  --sensors        rig calibration (config/sensors/*.yaml); needs a camera\n"
      "  --out            output folder: map.ply, trajectory.tum, report.json, heldout.md,\n"
      "                   growth.csv, segments.csv, views/*.png\n"
      "  --poses F.tum    given T_world_imu poses (e.g. ground truth): no filter runs and the\n"
      "                   IMU is optional\n"
      "  --init V         full | no_ffm | no_pca | points (default: the config's, full)\n"
      "  --train-scale S  training (and evaluation) image scale in (0.05, 1] (default 0.5)\n"
      "  --refine-s N     end-of-stream refinement, seconds (default 0: none)\n"
      "  --refine-iters N end-of-stream refinement, iterations (default 0: no limit by count)\n"
      "  --rate R|max     stream pacing: R x the recorded rate, or max = as fast as possible\n"
      "                   (default max)\n"
      "  --mode lio|livo  front-end mode (default livo)\n"
      "  --config F.yaml  sections frontend:, mapping: (with actor:, ffm:) and render:\n"
      "                   (config/mapping.yaml lists every key with its default)\n"
      "  --lpips-model F  an LPIPS ONNX export (inputs in [-1, 1]; RMGS ships no weights):\n"
      "                   LPIPS per held-out view (default: not computed)\n"
      "  --lpips-inputs A,B  the export's input names (default in0,in1)\n"
      "  --views N        held-out views written as PNG (default 4)\n"
      "  --loop-trials D  write every loop registration's inputs to D (for\n"
      "                   rmgs-bench-loop-register; default: none)\n"
      "  --log-level L    trace|debug|info|warn|error (default info)\n"
      "The last line printed is psnr_mean=<v> ssim_mean=<v>.\n");
}

struct Options {
  std::string bag, dataset, sensors, out, poses, init, mode, config, lpips, lpips_inputs,
      loop_trials;
  std::string log_level = "info";
  double train_scale = 0, refine_s = 0, rate = 0;
  std::uint64_t refine_iters = 0;
  int views = 4;
};

double number_of(core::CommandLine& cl, const std::string& v, const char* option) {
  const auto x = core::parse_decimal(v);
  if (!x) cl.usage_error(std::string(option) + " needs a number, got '" + v + "'");
  return *x;
}
double number(core::CommandLine& cl, const char* option) {
  return number_of(cl, cl.value(), option);
}

}  // namespace

int rmgs::app::run_map_command(int argc, char** argv, int first, const char* tool) {
  Options o;
  g_tool = tool;
  core::CommandLine cl(argc, argv, tool, first);
  try {
    while (cl.next()) {
      const std::string a = cl.arg();
      if (a == "--dataset")
        o.dataset = cl.value();
      else if (a == "--sensors")
        o.sensors = cl.value();
      else if (a == "--out")
        o.out = cl.value();
      else if (a == "--poses")
        o.poses = cl.value();
      else if (a == "--init")
        o.init = cl.value();
      else if (a == "--train-scale")
        o.train_scale = number(cl, "--train-scale");
      else if (a == "--refine-s")
        o.refine_s = number(cl, "--refine-s");
      else if (a == "--refine-iters")
        o.refine_iters = std::uint64_t(number(cl, "--refine-iters"));
      else if (a == "--rate") {
        const std::string v = cl.value();
        o.rate = v == "max" ? 0.0 : number_of(cl, v, "--rate");
      } else if (a == "--mode")
        o.mode = cl.value();
      else if (a == "--config")
        o.config = cl.value();
      else if (a == "--lpips-model")
        o.lpips = cl.value();
      else if (a == "--lpips-inputs")
        o.lpips_inputs = cl.value();
      else if (a == "--views")
        o.views = int(number(cl, "--views"));
      else if (a == "--loop-trials")
        o.loop_trials = cl.value();
      else if (a == "--log-level")
        o.log_level = cl.value();
      else if (a == "-h" || a == "--help") {
        usage(stdout);
        return 0;
      } else if (!a.empty() && a[0] == '-') {
        std::fprintf(stderr, "%s: unknown option %s\n", tool, a.c_str());
        usage(stderr);
        return 2;
      } else if (o.bag.empty()) {
        o.bag = a;
      } else {
        std::fprintf(stderr, "%s: more than one bag given (%s)\n", tool, a.c_str());
        return 2;
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", tool, e.what());
    return 2;
  }
  if (o.bag.empty() || o.dataset.empty() || o.sensors.empty() || o.out.empty()) {
    std::fprintf(stderr, "%s: BAG, --dataset, --sensors and --out are required\n", tool);
    usage(stderr);
    return 2;
  }
  if (o.refine_s < 0 || o.rate < 0 || o.views < 0 ||
      (o.train_scale != 0 && !(o.train_scale > 0.05 && o.train_scale <= 1))) {
    std::fprintf(stderr,
                 "%s: --refine-s, --rate and --views must be >= 0 and --train-scale in "
                 "(0.05, 1]\n",
                 tool);
    return 2;
  }
  try {
    core::init_logging(o.log_level);
    core::keep_freed_memory();
    service::OfflineMappingOptions opt;
    if (!o.config.empty()) {
      const core::ConfigNode root = core::ConfigNode::load_file(o.config);
      service::read_pipeline_sections(root, opt.pipeline);
      root.check_no_unknown_keys();
    }
    if (!o.mode.empty()) opt.pipeline.frontend.mode = frontend::parse_frontend_mode(o.mode);
    if (!o.init.empty()) opt.pipeline.mapper.variant = mapping::parse_init_variant(o.init);
    if (o.train_scale > 0) opt.pipeline.mapper.train_scale = o.train_scale;
    opt.pipeline.loop_trials_dir = o.loop_trials;
    opt.rate = o.rate;
    opt.refine.seconds = o.refine_s;
    opt.refine.iterations = o.refine_iters;
    opt.bag_path = o.bag;
    opt.dataset = bag::load_dataset_config(o.dataset);
    opt.rig = sensors::load_sensor_config(o.sensors);
    if (!o.poses.empty())
      for (const auto& p : storage::read_tum_trajectory(o.poses))
        opt.poses.push_back({p.stamp, p.T_world_body});
    eval::HeldoutEvalOptions eval_opt;
    eval_opt.lpips_model_path = o.lpips;
    if (!o.lpips_inputs.empty()) {
      const auto comma = o.lpips_inputs.find(',');
      if (comma == std::string::npos || comma == 0 || comma + 1 == o.lpips_inputs.size())
        throw core::ConfigError("--lpips-inputs: expected two names A,B, got '" + o.lpips_inputs +
                                "'");
      eval_opt.lpips_input_a = o.lpips_inputs.substr(0, comma);
      eval_opt.lpips_input_b = o.lpips_inputs.substr(comma + 1);
    }
    // Load it now, so a bad model fails before minutes of mapping, not after.
    if (!o.lpips.empty())
      eval::LpipsModel({o.lpips, eval_opt.lpips_input_a, eval_opt.lpips_input_b, ""});

    std::printf("%s: %s, %s, init %s, train scale %.2f, rate %s\n", tool, o.bag.c_str(),
                o.poses.empty() ? "front-end poses" : ("poses " + o.poses).c_str(),
                mapping::to_string(opt.pipeline.mapper.variant), opt.pipeline.mapper.train_scale,
                o.rate > 0 ? (std::to_string(o.rate) + "x").c_str() : "max");
    std::fflush(stdout);

    std::unique_ptr<core::ProgressBar> bar;
    const auto progress = [&](const service::LiveProgress& p) {
      if (!bar) bar = std::make_unique<core::ProgressBar>("mapping", p.packets_total);
      char detail[160];
      std::snprintf(detail, sizeof detail, "G %zu  seg %llu  loss %.4f  it %llu  %.2fx rt",
                    p.status.gaussians, (unsigned long long)p.status.segments, p.status.last_loss,
                    (unsigned long long)p.status.optimizer_iterations,
                    p.wall_s > 0 ? p.stream_s / p.wall_s : 0.0);
      bar->update(p.packets, detail);
    };
    std::unique_ptr<core::ProgressBar> refine_bar;
    const auto refine_progress = [&](const service::RefineProgress& p) {
      if (bar) {
        bar->finish();
        bar.reset();
      }
      // Progress in per mille of whichever budget binds.
      const double done = p.budget_s > 0 ? p.seconds / p.budget_s
                                         : double(p.iterations) / double(p.budget_iterations);
      if (!refine_bar) refine_bar = std::make_unique<core::ProgressBar>("refine", 1000);
      char detail[96];
      std::snprintf(detail, sizeof detail, "it %llu  loss %.4f", (unsigned long long)p.iterations,
                    p.loss);
      refine_bar->update(std::uint64_t(std::min(1.0, done) * 1000), detail);
    };
    service::OfflineMappingResult r = service::run_offline_mapping(opt, progress, refine_progress);
    if (bar) bar->finish("G " + std::to_string(r.gaussians.size()));
    bar.reset();
    if (refine_bar) refine_bar->finish();
    refine_bar.reset();
    if (r.refine.iterations > 0)
      std::printf("refinement: %llu iterations in %.1f s, loss %.4f -> %.4f\n",
                  (unsigned long long)r.refine.iterations, r.refine.seconds, r.refine.first_loss,
                  r.refine.last_loss);

    service::RunDescription d{o.bag,
                              o.dataset,
                              o.sensors,
                              o.poses,
                              mapping::to_string(opt.pipeline.mapper.variant),
                              opt.pipeline.mapper.train_scale,
                              o.rate,
                              o.refine_s,
                              o.refine_iters};
    std::optional<eval::HeldoutReport> heldout;
    if (!r.held_out.empty())
      heldout = service::score_held_out(r, eval_opt);
    else
      std::printf("no held-out views (the dataset config declares none): no PSNR / SSIM\n");
    service::write_mapping_outputs(o.out, d, r, heldout ? &*heldout : nullptr, o.views);

    const auto& m = r.mapper;
    std::printf(
        "source %s; %s\nframes %llu, keyframes %llu (%llu held out), segments %llu, Gaussians "
        "%zu (inserted %llu of %llu candidates: model %llu, pca %llu, heuristic %llu; pruned "
        "%zu)\n",
        r.source.c_str(), r.ffm_note.c_str(), (unsigned long long)m.frames,
        (unsigned long long)m.keyframes, (unsigned long long)m.held_out_keyframes,
        (unsigned long long)m.segments, r.gaussians.size(), (unsigned long long)m.inserted,
        (unsigned long long)m.candidates, (unsigned long long)m.model, (unsigned long long)m.pca,
        (unsigned long long)m.heuristic, r.actor.pruned);
    std::printf(
        "stream %.1f s; live %.1f s (%.2fx real time, %llu iterations), refine %.1f s, eval "
        "%.1f s, total %.1f s (%.2fx the stream); peak RSS %.0f MiB; backend %s\n",
        r.stream_s, r.live_wall_s, r.live_wall_s > 0 ? r.stream_s / r.live_wall_s : 0.0,
        (unsigned long long)r.actor.iterations, r.refine_wall_s, r.eval_wall_s, r.total_wall_s,
        r.stream_s > 0 ? r.total_wall_s / r.stream_s : 0.0, r.peak_rss_mib, r.backend_name.c_str());
    std::printf("%s; shed: max level %d, %llu optimizer iterations, %llu keyframes\n",
                frontend::format_tracking_line(r.tracking).c_str(), r.shedding.max_level_reached,
                (unsigned long long)r.actor.iterations_shed, (unsigned long long)m.keyframes_shed);
    std::printf("outputs in %s\n", o.out.c_str());
    if (heldout) std::printf("%s", eval::format_heldout_markdown(*heldout).c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\n%s: %s\n", tool, e.what());
    return 1;
  }
  return 0;
}
