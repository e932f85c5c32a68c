// The outputs of a mapping run (rmgs-map --out DIR):
//   map.ply          the final Gaussians, INRIA 3DGS layout
//   trajectory.tum   T_world_imu per front-end frame
//   trajectory_frontend.tum  the front-end's own T_world_imu (odometry frame, no correction)
//   report.json      run settings, timings, real-time factor, mapper / optimizer counts,
//                    per-segment insertion, map growth, held-out PSNR / SSIM per view
//   heldout.md       the per-view table and the means (eval/heldout_report.hpp)
//   growth.csv       wall_s, stream_s, gaussians, segments, rss_mib
//   segments.csv     one row per segment (points, candidates, inserted, sources, ms)
//   views/<kf>.png   a few held-out views: the recorded image above its render
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "eval/heldout_report.hpp"
#include "service/offline_mapping.hpp"

namespace rmgs::service {

struct RunDescription {
  std::string bag, dataset, sensors, poses;  // poses empty: the front-end ran
  std::string init_variant;
  double train_scale = 1.0;
  double rate = 0;
  double refine_s = 0;
  std::uint64_t refine_iterations = 0;
};

// Scores every held-out render against its keyframe image (training resolution). Throws
// std::invalid_argument when there is no held-out view (the dataset declares none).
eval::HeldoutReport score_held_out(const OfflineMappingResult& r,
                                   const eval::HeldoutEvalOptions& options);

// Revisits: segments whose opening loopframe lies within `radius_m` of the opening loopframe
// of a segment at least `min_gap` segments older. Their inserted Gaussians over the map size
// just before the first of them ("revisits add" in the map-growth table of docs/benchmarks.md).
struct RevisitSummary {
  std::size_t revisit_segments = 0;
  std::size_t candidates = 0, inserted = 0;  // over the revisit segments
  std::size_t map_before = 0;                // Gaussians inserted before the first revisit
  double added_ratio = 0;                    // inserted / map_before (0 when no revisit)
};
RevisitSummary summarize_revisits(const std::vector<mapping::SegmentReport>& segments,
                                  double radius_m = 3.0, std::size_t min_gap = 10);

// report.json's "camera_calibration" object: the online camera calibration's last estimate
// and its trace (estimate and 1σ per sample), with the time it was held from after a reset
// (held_after_reset_at_s, null when it was not); null when nothing was estimated.
nlohmann::json camera_calibration_json(const frontend::CameraCalibrationTrace& trace);

// report.json's "tracking" object (docs/service.md, "Tracking first"): the front-end's
// latency percentiles (ms), late and dropped frames, resets, and the mapping work shed.
nlohmann::json tracking_json(const frontend::TrackingFigures& t, const SheddingFigures& shed,
                             std::uint64_t optimizer_iterations_shed, std::uint64_t keyframes_shed);

nlohmann::json mapping_report_json(const RunDescription& d, const OfflineMappingResult& r,
                                   const eval::HeldoutReport* heldout);

// Writes every file listed at the top into `dir` (created if needed); `heldout` may be null
// (no held-out views), then heldout.md and views/ are not written. `view_pngs` = how many
// held-out views get a PNG (evenly spread). `extra`'s keys are added to report.json's top
// level. Returns the report as written. Throws core::InputError naming a file it cannot
// write.
nlohmann::json write_mapping_outputs(const std::string& dir, const RunDescription& d,
                                     const OfflineMappingResult& r,
                                     const eval::HeldoutReport* heldout, int view_pngs = 4,
                                     const nlohmann::json& extra = nlohmann::json::object());

}  // namespace rmgs::service
