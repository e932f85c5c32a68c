#include "service/server_config.hpp"

#include <fstream>

#include "core/error.hpp"
#include "service/pipeline_config.hpp"

namespace rmgs::service {

ServerConfig parse_server_config(const core::ConfigNode& root) {
  ServerConfig c;
  if (auto s = root.optional_child("server")) {
    c.host = s->get_or<std::string>("host", c.host);
    if (c.host.empty()) s->fail("host", "must not be empty");
    c.grpc_port = s->get_in_range<int>("grpc_port", c.grpc_port, 0, 65535);
    c.http_port = s->get_in_range<int>("http_port", c.http_port, -1, 65535);
    c.data_dir = s->get_or<std::string>("data_dir", c.data_dir);
    if (c.data_dir.empty()) s->fail("data_dir", "must not be empty");
    c.max_sessions = s->get_in_range<int>("max_sessions", c.max_sessions, 1, 1000);
    c.max_message_mib = s->get_in_range<int>("max_message_mib", c.max_message_mib, 1, 2047);
    c.token_file = s->get_or<std::string>("token_file", c.token_file);
    if (auto t = s->optional_child("tls")) {
      c.tls_cert = t->get_or<std::string>("cert", c.tls_cert);
      c.tls_key = t->get_or<std::string>("key", c.tls_key);
      if (c.tls_cert.empty() != c.tls_key.empty())
        t->fail(c.tls_cert.empty() ? "cert" : "key", "TLS needs both cert and key");
    }
    c.finish_refine_s = s->get_in_range<double>("finish_refine_s", c.finish_refine_s, 0.0, 1e6);
    c.max_refine_s = s->get_in_range<double>("max_refine_s", c.max_refine_s, 1.0, 1e7);
    c.checkpoint_every_segments =
        s->get_in_range<int>("checkpoint_every_segments", c.checkpoint_every_segments, 1, 100000);
    c.idle_finish_s = s->get_in_range<double>("idle_finish_s", c.idle_finish_s, 0.0, 1e7);
    c.pipeline.ingest_capacity = std::size_t(
        s->get_in_range<int>("ingest_capacity", int(c.pipeline.ingest_capacity), 1, 1000000));
    c.pipeline.ingest_capacity_mib = std::size_t(s->get_in_range<int>(
        "ingest_capacity_mib", int(c.pipeline.ingest_capacity_mib), 1, 1 << 20));
  }
  if (auto v = root.optional_child("viewer")) c.viewer = viewer::parse_viewer_config(*v);
  read_pipeline_sections(root, c.pipeline);
  root.check_no_unknown_keys();
  return c;
}

ServerConfig load_server_config(const std::string& path) {
  return parse_server_config(core::ConfigNode::load_file(path));
}

std::string load_token(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw core::ConfigError("token file " + path + ": cannot be read");
  std::string line;
  std::getline(f, line);
  const auto a = line.find_first_not_of(" \t\r\n");
  const auto b = line.find_last_not_of(" \t\r\n");
  if (a == std::string::npos) throw core::ConfigError("token file " + path + ": empty token");
  return line.substr(a, b - a + 1);
}

}  // namespace rmgs::service
