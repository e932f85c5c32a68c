#include "service/offline_mapping.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <thread>
#include <utility>

#include "bag/bag_reader.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "frontend/estimator.hpp"
#include "mapping/ffm/ffm_runner.hpp"
#include "service/frame_conversion.hpp"

namespace rmgs::service {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double rss_mib() {
  long pages = 0, resident = 0;
  if (std::FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld %ld", &pages, &resident) != 2) resident = 0;
    std::fclose(f);
  }
  return double(resident) * double(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

double peak_rss_mib() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return double(ru.ru_maxrss) / 1024.0;  // KiB on Linux
}

// The front-end or the given poses, behind one interface.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual void push(const sensors::SensorPacket& p, std::vector<frontend::FrontendFrame>* out) = 0;
  virtual void finish(std::vector<frontend::FrontendFrame>* out) = 0;
  virtual std::string name() const = 0;
  // Throws when the run produced nothing usable (e.g. the IMU never initialized).
  virtual void check_done() const = 0;
};

class EstimatorSource : public FrameSource {
 public:
  EstimatorSource(const frontend::FrontendConfig& c, const sensors::SensorConfig& rig)
      : est_(c, rig) {}
  void push(const sensors::SensorPacket& p, std::vector<frontend::FrontendFrame>* out) override {
    est_.push(p, out);
  }
  void finish(std::vector<frontend::FrontendFrame>* out) override { est_.finish(out); }
  std::string name() const override {
    return std::string("frontend (") + frontend::to_string(est_.mode()) + ")";
  }
  void check_done() const override {
    if (!est_.status().initialized)
      throw core::InputError("the IMU never initialized: " + est_.status().init_message);
  }

 private:
  frontend::Estimator est_;
};

class PosedSource : public FrameSource {
 public:
  PosedSource(const frontend::FrontendConfig& c, const sensors::SensorConfig& rig,
              const std::vector<frontend::PoseSample>& poses)
      : builder_(c, rig, poses) {}
  void push(const sensors::SensorPacket& p, std::vector<frontend::FrontendFrame>* out) override {
    builder_.push(p, out);
  }
  void finish(std::vector<frontend::FrontendFrame>* out) override { builder_.finish(out); }
  std::string name() const override { return "given poses"; }
  void check_done() const override {
    if (builder_.status().frames == 0)
      throw core::InputError("no frame could be built from the given poses (" +
                             builder_.status().last_skip + ")");
  }

 private:
  frontend::PosedFrameBuilder builder_;
};

mapping::MapperCamera mapper_camera(const sensors::SensorConfig& rig) {
  if (!rig.has_camera) throw core::ConfigError("mapping needs a camera, the rig has none");
  mapping::MapperCamera c;
  c.width = int(rig.camera.width);
  c.height = int(rig.camera.height);
  c.intrinsics = {rig.camera.fx, rig.camera.fy, rig.camera.cx, rig.camera.cy};
  c.T_imu_camera = rig.T_imu_camera;
  return c;
}

}  // namespace

OfflineMappingResult run_offline_mapping(
    const OfflineMappingOptions& o, const std::function<void(const LiveProgress&)>& progress,
    const std::function<void(const RefineProgress&)>& refine_progress) {
  const auto t_start = Clock::now();
  OfflineMappingResult res;

  std::unique_ptr<FrameSource> source;
  if (o.poses.empty())
    source = std::make_unique<EstimatorSource>(o.frontend, o.rig);
  else
    source = std::make_unique<PosedSource>(o.frontend, o.rig, o.poses);
  res.source = source->name();

  const bool wants_model = o.mapper.variant == mapping::InitVariant::kFull ||
                           o.mapper.variant == mapping::InitVariant::kNoPca;
  std::unique_ptr<mapping::FfmRunner> ffm;
  if (wants_model) ffm = mapping::make_ffm_runner(o.ffm);
  res.ffm_note = ffm ? "model " + o.ffm.model_path
                     : (wants_model ? "no model configured: the model branch never applies"
                                    : "model branch off by the init variant");

  std::unique_ptr<render::Backend> backend = render::make_backend(o.render);
  res.backend_name = backend->name();
  mapping::MapActor actor(std::move(backend), o.actor);
  mapping::Mapper mapper(
      o.mapper, mapper_camera(o.rig), ffm.get(),
      [&actor](map::Gaussians g, std::uint32_t id, std::vector<map::Keyframe> kfs,
               const mapping::CameraIntrinsics& in) {
        actor.insert_segment(std::move(g), id, std::move(kfs), in);
      });

  bag::BagReader reader(o.bag_path, o.dataset);
  LiveProgress lp;
  lp.packets_total = reader.message_count();
  core::TimeNs first = 0, last = 0;
  std::vector<frontend::FrontendFrame> frames;
  const auto take = [&] {
    for (frontend::FrontendFrame& f : frames) {
      res.trajectory.push_back({f.stamp, f.T_world_imu});
      mapper.add(to_mapper_frame(std::move(f)));
    }
    frames.clear();
  };

  actor.start();
  const auto t_live = Clock::now();
  double next_report = 0, next_growth = 0;
  const auto sample = [&](double wall, double stream) {
    const mapping::MapActorStats st = actor.stats();
    res.growth.push_back({wall, stream, st.gaussians, st.segments, rss_mib()});
  };
  while (auto p = reader.next()) {
    const core::TimeNs s = sensors::packet_stamp(*p);
    if (res.packets == 0) first = s;
    last = std::max(last, s);
    ++res.packets;
    const double stream = double(last - first) * 1e-9;
    if (o.rate > 0)  // pace: packet at stream time s is fed at wall time s / rate
      std::this_thread::sleep_until(t_live + std::chrono::duration_cast<Clock::duration>(
                                                 std::chrono::duration<double>(stream / o.rate)));
    source->push(*p, &frames);
    if (!frames.empty()) take();
    const double wall = seconds_since(t_live);
    if (wall >= next_growth) {
      sample(wall, stream);
      next_growth = wall + o.growth_period_s;
    }
    if (progress && wall >= next_report) {
      lp.packets = res.packets;
      lp.stream_s = stream;
      lp.wall_s = wall;
      lp.actor = actor.stats();
      lp.frames = mapper.stats().frames;
      lp.segments = mapper.stats().segments;
      progress(lp);
      next_report = wall + 0.5;
    }
    if (!actor.stats().error.empty())
      throw std::runtime_error("map optimizer failed: " + actor.stats().error);
  }
  source->finish(&frames);
  take();
  source->check_done();
  mapper.finish();
  actor.request_snapshot().get();  // every segment applied (rethrows an optimizer failure)
  res.live_wall_s = seconds_since(t_live);
  res.stream_s = double(last - first) * 1e-9;
  actor.stop();
  sample(res.live_wall_s, res.stream_s);

  if (o.refine.iterations > 0 || o.refine.seconds > 0) {
    // In chunks of at most 2 s, so progress can be shown; the budget is the whole's.
    const auto t = Clock::now();
    RefineProgress rp;
    rp.budget_s = o.refine.seconds;
    rp.budget_iterations = o.refine.iterations;
    for (;;) {
      mapping::RefineBudget chunk = o.refine;
      const double left_s = o.refine.seconds > 0 ? o.refine.seconds - seconds_since(t) : 2.0;
      if (o.refine.seconds > 0 && left_s <= 0) break;
      if (o.refine.iterations > 0) {
        if (rp.iterations >= o.refine.iterations) break;
        chunk.iterations = o.refine.iterations - rp.iterations;
      }
      chunk.seconds = std::min(2.0, left_s);
      const mapping::RefineReport c = actor.refine(chunk);
      if (c.iterations == 0) break;  // nothing to train
      if (rp.iterations == 0) res.refine.first_loss = c.first_loss;
      rp.iterations += c.iterations;
      rp.loss = c.last_loss;
      rp.seconds = seconds_since(t);
      if (refine_progress) refine_progress(rp);
    }
    res.refine.iterations = rp.iterations;
    res.refine.last_loss = rp.loss;
    res.refine.seconds = res.refine_wall_s = seconds_since(t);
  }
  const auto t_eval = Clock::now();
  res.held_out = actor.render_held_out();
  res.gaussians = actor.snapshot_now();
  res.eval_wall_s = seconds_since(t_eval);
  res.actor = actor.stats();
  res.mapper = mapper.stats();
  res.segments = mapper.segment_reports();
  res.total_wall_s = seconds_since(t_start);
  res.peak_rss_mib = peak_rss_mib();
  return res;
}

}  // namespace rmgs::service
