#include "service/offline_mapping.hpp"

#include <chrono>
#include <stdexcept>
#include <thread>
#include <utility>

#include "bag/bag_reader.hpp"
#include "core/process_memory.hpp"
#include "core/stream_pacer.hpp"

namespace rmgs::service {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

OfflineMappingResult run_offline_mapping(
    const OfflineMappingOptions& o, const std::function<void(const LiveProgress&)>& progress,
    const std::function<void(const RefineProgress&)>& refine_progress) {
  const auto t0 = Clock::now();
  bag::BagReader reader(o.bag_path, o.dataset);  // opens (and checks) the bag first
  Pipeline pipeline(o.pipeline, o.rig, o.poses);
  pipeline.set_growth_period(o.growth_period_s);

  LiveProgress lp;
  lp.packets_total = reader.message_count();
  core::TimeNs first = 0, last = 0;
  double next_report = 0;
  core::StreamPacer pacer(o.rate);
  while (auto p = reader.next()) {
    const core::TimeNs s = sensors::packet_stamp(*p);
    if (lp.packets == 0) first = s;
    last = std::max(last, s);
    ++lp.packets;
    lp.stream_s = double(last - first) * 1e-9;
    pacer.wait(s);                 // the packet at stream time s is fed at wall time s / rate
    pipeline.push(std::move(*p));  // a rejected packet is counted in the status
    lp.wall_s = seconds_since(t0);
    if (lp.wall_s >= next_report || lp.packets == lp.packets_total) {
      lp.status = pipeline.status();
      if (lp.status.state == PipelineState::kFailed) break;  // finish() raises its error
      if (progress) progress(lp);
      next_report = lp.wall_s + 0.5;
    }
  }
  OfflineMappingResult res;
  static_cast<PipelineResult&>(res) = pipeline.finish(o.refine, refine_progress);
  res.total_wall_s = seconds_since(t0);
  res.peak_rss_mib = core::peak_resident_mib();
  return res;
}

}  // namespace rmgs::service
