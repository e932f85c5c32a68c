// The viewer's HTTP server (DESIGN.md §7, web/PROTOCOL.md): one port serving the built web
// app, the JSON API and the WebSocket /ws, on one I/O thread of Boost.Beast, with the
// Publisher's thread doing every snapshot and encoding. start() binds and returns the port
// (0 in the options: a free one); stop() (or the destructor) closes every connection and
// joins both threads.
#pragma once

#include <boost/asio/io_context.hpp>
#include <memory>
#include <string>
#include <thread>

#include "viewer/catalog.hpp"
#include "viewer/publisher.hpp"
#include "viewer/viewer_config.hpp"
#include "viewer/ws_session.hpp"

namespace rmgs::viewer {

struct ViewerServerOptions {
  std::string host = "127.0.0.1";  // loopback unless configured otherwise
  int port = 0;                    // 0: any free port
  std::string token;               // empty: no authentication
  std::string web_root;            // the built web app; empty: default_web_root()
  std::string server_name = "rmgs-server";
};

class ViewerServer {
 public:
  // `catalog` must outlive the server. Throws std::invalid_argument for a bad config.
  ViewerServer(Catalog& catalog, const ViewerConfig& config, ViewerServerOptions options);
  ~ViewerServer();
  ViewerServer(const ViewerServer&) = delete;
  ViewerServer& operator=(const ViewerServer&) = delete;

  // Binds host:port, starts the threads, returns the bound port. Throws core::ConfigError
  // naming the address when it cannot listen (bad host, port taken).
  int start();
  void stop();
  int port() const { return port_; }
  const std::string& web_root() const { return ctx_.http.web_root; }
  Publisher& publisher() { return publisher_; }

 private:
  void accept();
  void wake_clients();  // I/O thread

  Publisher publisher_;
  ViewerContext ctx_;
  ViewerServerOptions options_;
  int port_ = 0;
  // Destroyed before the publisher and the context: its handlers own the connections.
  std::unique_ptr<net::io_context> ioc_;
  std::unique_ptr<net::thread_pool> workers_;  // ViewerContext::workers
  std::unique_ptr<tcp::acceptor> acceptor_;
  std::thread io_thread_;
};

}  // namespace rmgs::viewer
