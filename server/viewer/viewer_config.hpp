// The browser viewer's settings (the `viewer:` section of config/server.yaml; the port,
// bind address and token are the server's: server.http_port, server.host,
// server.token_file).
//
//   viewer:
//     tile_size_m: 8            edge of a tile cube, metres
//     publish_period_s: 0.5     how often a subscribed map is snapshotted and re-tiled
//     send_buffer_bytes: 4194304  per client: bytes in the socket not yet acknowledged
//                               above which nothing more is picked (PROTOCOL.md)
//     sh1: true                 tiles carry SH degree 1 when the map has it
//     web_root: ""              the built web app (web/dist); empty: the installed or
//                               source-tree one (rmgs-server --web-root overrides)
#pragma once

#include <cstddef>
#include <string>

#include "core/config_node.hpp"

namespace rmgs::viewer {

struct ViewerConfig {
  // Chosen: a room-to-street-block cube; 65535 steps give 0.12 mm in 8 m.
  double tile_size_m = 8.0;
  // Chosen: twice a second is live enough for a map that grows by segments of ~1 m.
  double publish_period_s = 0.5;
  // Chosen: ~1 s of a 30 Mbit/s link; a slow client is never more than this behind.
  std::size_t send_buffer_bytes = 4u << 20;
  bool sh1 = true;
  std::string web_root;
};

// Reads the keys above from `section`; a value out of range or an unknown key is a
// core::ConfigError naming it (tile_size_m [0.1, 1000], publish_period_s [0.01, 60],
// send_buffer_bytes [65536, 1 GiB]).
ViewerConfig parse_viewer_config(const core::ConfigNode& section);

}  // namespace rmgs::viewer
