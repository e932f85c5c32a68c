// Text for people: one-line session status, the final report, map listings. Used by the
// client tools; plain ASCII, no colours.
#pragma once

#include <string>
#include <vector>

#include "rmgs/v1/slam.pb.h"

namespace rmgs::client {

// "tracking", "finished", ... (the enum name without its SESSION_STATE_ prefix, lower case).
std::string state_name(v1::SessionState state);

// One line, e.g. "tracking frames 120 kf 14 gaussians 1.23M rtf 0.84 queues ingest 3/64
// frontend 0/8 rejected 2".
std::string status_line(const v1::SessionStatus& status);

// The final report as aligned "key value" lines, rejections by reason and errors included;
// ends with a newline.
std::string format_report(const v1::SessionReport& report);

// A table of the maps (id, name, updated UTC, sessions, Gaussians, keyframes, segments,
// bounds); ends with a newline. "no maps\n" when empty.
std::string format_map_list(const std::vector<v1::MapInfo>& maps);

// "session=<id> map=<id> frames=<n> rejected=<n>" (frames and rejected packets from
// status), the last line rmgs-upload prints.
std::string summary_line(const std::string& session_id, const std::string& map_id,
                         const v1::SessionStatus& status);

// 1234567 -> "1.23M", 4321 -> "4.3k", 12 -> "12".
std::string human_count(double n);

// ns since the Unix epoch -> "2026-12-13 11:08:20" (UTC); "-" for 0.
std::string utc_time(std::int64_t ns);

}  // namespace rmgs::client
