// Tracking first (issue 19): when the front-end falls behind, the pipeline sheds mapping
// work, never tracking. The policy watches each front-end frame's latency (arrival of its
// data to its pose) and keeps a shed level L in [0, max_level]:
//   - a frame slower than shed_above_ms raises L by one (at most max_level);
//   - calm_frames frames in a row faster than calm_below_ms lower it by one;
//   - anything in between holds L and restarts the calm count;
//   - a stream that is not live-paced (sensor time arriving faster than wall time: a bag
//     uploaded or run as fast as possible) sets L to 0: its frames wait in the ingest queue
//     by design, so their latency is the queue's, and no real-time deadline is at stake.
// At level L the optimizer idles L times each live iteration's duration after it (it runs
// 1/(L+1) of the time: L iteration slots shed per iteration run) and the keyframe gap is
// (L+1)× the configured one (loopframes and held-out keyframes are kept; see
// mapping::KeyframePolicy::set_gap_scale). The level depends only on the latencies it is
// given, so the policy is tested with made-up latencies and no clock.
#pragma once

#include <cstdint>

#include "core/config_node.hpp"

namespace rmgs::service {

// The `tracking:` section of a pipeline config (config/mapping.yaml, server.yaml).
struct TrackingFirstConfig {
  // The optimizer's and the loop closer's. Chosen: nice 10 gives a CFS weight of 110 against
  // tracking's 1024, so a busy optimizer gets ~10 % of a core that tracking wants; 0 keeps
  // them at tracking's priority.
  int mapping_nice = 10;
  // The mapper's (keyframes, segment initialization). Chosen 0: the mapper takes the
  // front-end's frames through a bounded queue, so a mapper slowed by its priority makes
  // tracking wait on the full queue (measured on long_drive: docs/benchmarks.md).
  int mapper_nice = 0;
  // The threads each mapping thread's parallel loops may use, the thread itself included
  // (service/mapping_arena.hpp; 0: every core). Chosen 1: mapping's loops then run on its
  // own niced threads only and never on TBB's workers, which keep tracking's priority
  // (measured on long_drive at the recorded rate: docs/benchmarks.md, "Tracking first").
  int mapping_threads = 1;
  // Shedding on (it still stays off while the stream is not live-paced, see above).
  bool shed = true;
  // Chosen from the front-end alone's arrival-to-pose latency at the recorded rate on 2 cores
  // (bench_tracking.sh's "front-end alone" rows, docs/benchmarks.md "Tracking first": p50
  // 16-25 ms, p99 31-32 ms on small_loop and campus_loop): above 40 ms a frame was held up,
  // below 25 ms it was not. long_drive alone reaches p99 65 ms, so there the policy sheds
  // on the front-end's own slow frames too (a margin of none at its tail).
  double shed_above_ms = 40;
  double calm_below_ms = 25;
  int calm_frames = 20;  // chosen: 2 s at a 10 Hz camera before giving mapping time back
  int max_level = 3;     // chosen: the optimizer keeps at least 1/4 of its time

  void check() const;  // std::invalid_argument naming the bad value
};

// Reads mapping_nice [0, 19], mapper_nice [0, 19], mapping_threads [0, 1024], shed, shed_above_ms
// (0, 1e4], calm_below_ms (0, 1e4] (below shed_above_ms), calm_frames [1, 1e5], max_level [0, 100]
// of a `tracking` section; core::ConfigError naming the key otherwise (unknown keys included).
TrackingFirstConfig parse_tracking_first_config(const core::ConfigNode& section);

struct SheddingFigures {
  int level = 0;                      // now
  int max_level_reached = 0;          // over the session
  std::uint64_t frames_shedding = 0;  // front-end frames seen at a level above 0
  std::uint64_t raises = 0;           // times the level went up
};

// Whether a stream that has covered `stream_s` of sensor time in `wall_s` since its first
// packet is live-paced (the policy's `paced`). Chosen: a live stream covers at most its wall
// time, plus a second of network burst and 25 % of clock disagreement; an upload at 2× or as
// fast as possible soon covers more.
bool live_paced(double stream_s, double wall_s);

class MappingShedPolicy {
 public:
  explicit MappingShedPolicy(const TrackingFirstConfig& config);  // config.check()
  // One front-end frame's latency (ms) and whether the stream feeding it is live-paced;
  // returns the level mapping should work at now. With config.shed false the level stays 0.
  int observe(double latency_ms, bool paced = true);
  const SheddingFigures& figures() const { return f_; }

 private:
  void step(double latency_ms);  // the level rules for a paced stream

  TrackingFirstConfig config_;
  SheddingFigures f_;
  int calm_ = 0;
};

}  // namespace rmgs::service
