// rmgs-server's configuration (config/server.yaml): the listening addresses, the data
// directory, limits, authentication and TLS, and the pipeline settings every session uses.
//
// YAML schema (every key optional; unknown keys and out-of-range values are errors naming
// the key and the file):
//   server:
//     host: 127.0.0.1             bind address of both ports (loopback unless configured)
//     grpc_port: 50051            0: any free port (printed once listening)
//     http_port: 8080             the browser viewer's HTTP/WebSocket port; 0: any free
//                                 port (printed once listening); -1: no viewer
//     data_dir: data/server       maps and session outputs live here
//     max_sessions: 4             concurrent sessions; beyond: RESOURCE_EXHAUSTED
//     max_message_mib: 64         largest gRPC message accepted
//     token_file: ""              bearer token (first line); empty: no authentication
//     tls: {cert: "", key: ""}    PEM files; both empty: plaintext
//     finish_refine_s: 60         default end-of-session refinement budget, seconds
//     max_refine_s: 1800          the most a FinishSession's refinement_iterations may take
//     ingest_capacity: 512        per-session packet queue
//     ingest_capacity_mib: 256    the same queue in MiB (whichever bound comes first)
//     checkpoint_every_segments: 5  map-store checkpoint period while a session runs
//     idle_finish_s: 600          a session with no open stream for this long is finished
//                                 (its client is gone); 0: never
//   viewer: ...                   viewer/viewer_config.hpp (tile_size_m, publish_period_s,
//                                 send_buffer_bytes, sh1, web_root)
//   frontend: ...                 config/frontend.yaml's section
//   mapping: ...                  config/mapping.yaml's section (with actor:, ffm:)
//   render: ...                   config/mapping.yaml's render section
//   loop: ...                     config/mapping.yaml's loop section
#pragma once

#include <cstdint>
#include <string>

#include "core/config_node.hpp"
#include "service/pipeline.hpp"
#include "viewer/viewer_config.hpp"

namespace rmgs::service {

struct ServerConfig {
  std::string host = "127.0.0.1";  // loopback: a server is exposed only when asked to
  int grpc_port = 50051;           // gRPC's customary port
  int http_port = 8080;            // the viewer's customary port; -1: no viewer
  std::string data_dir = "data/server";
  int max_sessions = 4;      // chosen: each session trains a map; 4 fit one GPU / a workstation
  int max_message_mib = 64;  // a raw 1280×1024 RGB image is 3.75 MiB, a 24k-point scan 0.6 MiB
  std::string token_file;
  std::string tls_cert, tls_key;
  double finish_refine_s = 60;  // chosen: a minute of refinement at the end of a session
  // Chosen: half an hour; a client's iteration count must not hold a session slot for days.
  double max_refine_s = 1800;
  // Chosen: ~5 m of a walk; a crash loses at most that much of a live map.
  int checkpoint_every_segments = 5;
  // Chosen: 10 minutes without a stream; a client that reconnects within it resumes.
  double idle_finish_s = 600;
  PipelineConfig pipeline;
  viewer::ViewerConfig viewer;
};

// Reads the file (see the schema above); throws core::ConfigError naming the key and file.
ServerConfig load_server_config(const std::string& path);
ServerConfig parse_server_config(const core::ConfigNode& root);

// The token in `path`: its first line without surrounding whitespace. Throws
// core::ConfigError when the file cannot be read or the token is empty.
std::string load_token(const std::string& path);

}  // namespace rmgs::service
