// rmgs-server: the SLAM service over gRPC (proto/rmgs/v1/slam.proto), with the standard
// health service and server reflection, and the browser viewer over HTTP + WebSocket
// (web/PROTOCOL.md) on its own port. SIGTERM / SIGINT: stop accepting calls, close the
// viewer, store the maps of running sessions, exit 0.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>

#include "core/allocator_tuning.hpp"
#include "core/command_line.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "service/server_config.hpp"
#include "service/slam_service.hpp"
#include "service/viewer_catalog.hpp"
#include "viewer/viewer_server.hpp"

namespace {

using namespace rmgs;

std::atomic<int> g_signal{0};
void on_signal(int sig) {
  g_signal = sig;
}

void usage(std::FILE* f) {
  std::fprintf(f,
               "usage: rmgs-server [--config F.yaml] [--host H] [--grpc-port P] [--http-port P]\n"
               "                   [--web-root DIR] [--data-dir DIR] [--token-file F]\n"
               "                   [--log-level L]\n"
               "  --config      server settings (config/server.yaml lists every key)\n"
               "  --host        bind address (default 127.0.0.1; 0.0.0.0: every interface)\n"
               "  --grpc-port   gRPC port (0: any free port); overrides the file\n"
               "  --http-port   viewer port, HTTP + WebSocket (0: any free port; -1: no viewer)\n"
               "  --web-root    the built web app (default: installed, else the source tree's\n"
               "                web/dist); overrides viewer.web_root\n"
               "  --data-dir    maps and session outputs\n"
               "  --token-file  bearer token required on every RPC (first line of F)\n"
               "  --log-level   trace|debug|info|warn|error (default info)\n"
               "Prints `listening http=HOST:PORT` (the viewer) and then\n"
               "`listening grpc=HOST:PORT` once ready. SIGTERM: graceful shutdown.\n");
}

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw core::ConfigError("cannot read " + path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

int port_of(core::CommandLine& cl, const std::string& v, int lowest = 0) {
  const auto x = core::parse_decimal(v);
  if (!x || *x < lowest || *x > 65535 || *x != int(*x))
    cl.usage_error(cl.arg() + " needs a port number in [" + std::to_string(lowest) +
                   ", 65535], got '" + v + "'");
  return int(*x);
}

}  // namespace

int main(int argc, char** argv) {
  std::string config_path, host, data_dir, token_file, web_root, log_level = "info";
  int grpc_port = -1;
  std::optional<int> http_port;
  core::CommandLine cl(argc, argv, "rmgs-server");
  while (cl.next()) {
    const std::string a = cl.arg();
    if (a == "--config")
      config_path = cl.value();
    else if (a == "--host")
      host = cl.value();
    else if (a == "--grpc-port")
      grpc_port = port_of(cl, cl.value());
    else if (a == "--http-port")
      http_port = port_of(cl, cl.value(), -1);
    else if (a == "--web-root")
      web_root = cl.value();
    else if (a == "--data-dir")
      data_dir = cl.value();
    else if (a == "--token-file")
      token_file = cl.value();
    else if (a == "--log-level")
      log_level = cl.value();
    else if (a == "-h" || a == "--help") {
      usage(stdout);
      return 0;
    } else {
      cl.usage_error("unknown argument " + a);
    }
  }
  try {
    core::init_logging(log_level);
    core::keep_freed_memory();
    service::ServerConfig cfg;
    if (!config_path.empty()) cfg = service::load_server_config(config_path);
    if (!host.empty()) cfg.host = host;
    if (grpc_port >= 0) cfg.grpc_port = grpc_port;
    if (http_port) cfg.http_port = *http_port;
    if (!web_root.empty()) cfg.viewer.web_root = web_root;
    if (!data_dir.empty()) cfg.data_dir = data_dir;
    if (!token_file.empty()) cfg.token_file = token_file;
    const std::string token = cfg.token_file.empty() ? "" : service::load_token(cfg.token_file);

    service::SlamService service(cfg, token);
    grpc::EnableDefaultHealthCheckService(true);
    grpc::reflection::InitProtoReflectionServerBuilderPlugin();
    grpc::ServerBuilder builder;
    std::shared_ptr<grpc::ServerCredentials> creds = grpc::InsecureServerCredentials();
    if (!cfg.tls_cert.empty()) {
      grpc::SslServerCredentialsOptions ssl;
      ssl.pem_key_cert_pairs.push_back({read_file(cfg.tls_key), read_file(cfg.tls_cert)});
      creds = grpc::SslServerCredentials(ssl);
    }
    int bound = 0;
    builder.AddListeningPort(cfg.host + ":" + std::to_string(cfg.grpc_port), creds, &bound);
    builder.SetMaxReceiveMessageSize(cfg.max_message_mib * 1024 * 1024);
    builder.SetMaxSendMessageSize(cfg.max_message_mib * 1024 * 1024);
    builder.RegisterService(&service);
    std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
    if (!server || bound == 0)
      throw core::ConfigError("cannot listen on " + cfg.host + ":" + std::to_string(cfg.grpc_port));
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);

    // The viewer reads the same sessions and store; same host and token as gRPC.
    service::ViewerCatalog catalog(service.sessions(), service.store());
    std::unique_ptr<viewer::ViewerServer> viewer;
    if (cfg.http_port >= 0) {
      viewer::ViewerServerOptions vo;
      vo.host = cfg.host;
      vo.port = cfg.http_port;
      vo.token = token;
      vo.web_root = cfg.viewer.web_root;
      vo.server_name = std::string("rmgs-server ") + RMGS_VERSION;
      viewer = std::make_unique<viewer::ViewerServer>(catalog, cfg.viewer, vo);
      const int http_bound = viewer->start();
      std::printf("listening http=%s:%d\n", cfg.host.c_str(), http_bound);
    }
    std::printf("listening grpc=%s:%d\n", cfg.host.c_str(), bound);
    std::fflush(stdout);
    spdlog::info("data dir {}, at most {} sessions, auth {}, TLS {}", cfg.data_dir,
                 cfg.max_sessions, token.empty() ? "off" : "bearer token",
                 cfg.tls_cert.empty() ? "off" : "on");

    while (g_signal == 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    spdlog::info("signal {}: shutting down", int(g_signal));
    service.begin_shutdown();
    if (viewer) viewer->stop();  // before the sessions finish: its feeds read them
    // Calls in flight get 5 s to end (streams see UNAVAILABLE on their next message).
    server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(5));
    const int stored = service.checkpoint_running_sessions();
    spdlog::info("stored {} running session(s); bye", stored);
    std::printf("shutdown: stored %d running session(s)\n", stored);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmgs-server: %s\n", e.what());
    return 1;
  }
  return 0;
}
