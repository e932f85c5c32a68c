// What a generated dataset says about its movers, so that a front-end's dynamic-object
// rejection can be scored against the truth:
//   manifest.json  realism.truth.movers: every mover (id, kind, parts with sizes and
//                  materials, when it is present, its mean speed) and the LiDAR points that
//                  hit movers in the whole stream
//   mover_tracks.csv  id,t_s,x,y,z,yaw_rad: every track sample while present (scene frame:
//                  the world frame shifted up by the trajectory's IMU height; positions
//                  between samples are linear, so the file reproduces each pose exactly)
//   movers.csv     stamp_ns,returns,mover_returns,fraction: per LiDAR scan (its bag stamp)
// The manifest's record is written only when some mover effect is on (the ideal profile's
// files stay as they were); the two files, and their names in it, only when the effects
// placed at least one mover (small_loop, a footpath, gets no cars: only cars asked for
// leaves the list empty).
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sensors/types.hpp"
#include "sim/movers.hpp"

namespace rmgs::sim {

nlohmann::json movers_json(const std::vector<Mover>& movers);
std::string mover_tracks_csv(const std::vector<Mover>& movers);
// The header line of movers.csv, and the line of one scan.
std::string mover_scans_header();
std::string mover_scan_line(sensors::TimeNs stamp, std::size_t returns, std::size_t mover_returns);

}  // namespace rmgs::sim
