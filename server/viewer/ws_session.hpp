// One browser's WebSocket (web/PROTOCOL.md "WebSocket" and "Scheduling"). Everything runs
// on the viewer's I/O thread: one read and at most one write in flight. Control replies
// (hello, subscribed, error) go first; then, while the socket's unacknowledged bytes
// (SIOCOUTQ) stay under viewer.send_buffer_bytes, the ClientSchedule picks the next frame
// from the topic's latest state. A slow client therefore only delays itself: the
// publisher never waits for it and it never accumulates queued frames.
#pragma once

#include <boost/asio/steady_timer.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "viewer/catalog.hpp"
#include "viewer/client_schedule.hpp"
#include "viewer/http_routes.hpp"
#include "viewer/publisher.hpp"
#include "viewer/viewer_config.hpp"

namespace rmgs::viewer {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;

class WsSession;

// Shared by the server's connections; lives as long as the server. I/O thread only,
// except the references, which are thread-safe objects.
struct ViewerContext {
  Catalog& catalog;
  Publisher& publisher;
  ViewerConfig config;
  HttpOptions http;
  std::string server_name;  // hello's "server"
  // Runs the HTTP API and file reads, so a slow catalog (the map store busy with a
  // checkpoint) never stalls the WebSocket traffic on the I/O thread.
  net::thread_pool* workers = nullptr;
  std::vector<std::weak_ptr<WsSession>> clients;
};

class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  // A client message larger than this closes the socket (an ack of every tile of a large
  // map is far smaller).
  static constexpr std::size_t kMaxMessageBytes = 1 << 20;
  // Control replies waiting to be written; a client that makes more (it sends faster than
  // it reads) is disconnected.
  static constexpr std::size_t kMaxControlQueue = 64;

  WsSession(tcp::socket&& socket, ViewerContext& ctx);
  // Completes the upgrade of `req` (already authorized) and starts reading.
  void run(HttpRequest req);
  // A new state may have been published: sends if idle (I/O thread).
  void wake() { pump(); }

 private:
  void on_accept(beast::error_code ec);
  void read();
  void on_read(beast::error_code ec, std::size_t bytes);
  void handle_text(const std::string& text);
  void subscribe(std::optional<Target> target);  // nullopt: the default target
  void send_control(const nlohmann::json& msg);
  void send_error(const std::string& message) {
    send_control({{"type", "error"}, {"message", message}});
  }
  void pump();
  void on_write(beast::error_code ec, std::size_t bytes);
  std::size_t unsent_socket_bytes();
  void fail();

  websocket::stream<beast::tcp_stream> ws_;
  ViewerContext& ctx_;
  HttpRequest upgrade_;
  beast::flat_buffer in_;
  std::deque<std::string> control_;
  std::string writing_text_;
  TileFrame writing_frame_;  // kept alive while its write is in flight
  net::steady_timer drain_timer_;
  bool open_ = false, writing_ = false, waiting_drain_ = false, close_after_write_ = false;
  bool hello_ = false, subscribed_sent_ = false;
  std::shared_ptr<Topic> topic_;
  ClientSchedule schedule_;
};

}  // namespace rmgs::viewer
