// Blocking Beast clients for the viewer server tests (HTTP GET, a WebSocket), and a
// watchdog that ends the test binary if a blocking read hangs.
#pragma once

#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace rmgs_viewer_test {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;

// Aborts the process when not destroyed within `seconds` (a hung socket read).
class Watchdog {
 public:
  explicit Watchdog(int seconds)
      : thread_([this, seconds] {
          std::unique_lock<std::mutex> lock(mutex_);
          if (!cv_.wait_for(lock, std::chrono::seconds(seconds), [this] { return done_; })) {
            std::fprintf(stderr, "watchdog: the test hung for %d s\n", seconds);
            std::_Exit(3);
          }
        }) {}
  ~Watchdog() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread thread_;
};

inline http::response<http::string_body> http_get(
    int port, const std::string& target,
    const std::vector<std::pair<http::field, std::string>>& headers = {},
    http::verb verb = http::verb::get) {
  net::io_context ioc;
  tcp::socket s(ioc);
  s.connect({net::ip::make_address("127.0.0.1"), std::uint16_t(port)});
  http::request<http::string_body> req{verb, target, 11};
  req.set(http::field::host, "127.0.0.1");
  for (const auto& [f, v] : headers)
    req.set(f, v);
  req.prepare_payload();
  http::write(s, req);
  beast::flat_buffer b;
  http::response<http::string_body> res;
  http::read(s, b, res);
  return res;
}

// One WebSocket connection; read() returns the next message and whether it was text.
class WsClient {
 public:
  // Throws boost::system::system_error when the upgrade is refused.
  WsClient(int port, const std::string& target) : ws_(ioc_) {
    beast::get_lowest_layer(ws_).connect({net::ip::make_address("127.0.0.1"), std::uint16_t(port)});
    ws_.handshake("127.0.0.1:" + std::to_string(port), target);
  }
  void send(const nlohmann::json& msg) {
    ws_.text(true);
    ws_.write(net::buffer(msg.dump()));
  }
  void send_binary(const std::string& bytes) {
    ws_.binary(true);
    ws_.write(net::buffer(bytes));
  }
  void send_text(const std::string& text) {
    ws_.text(true);
    ws_.write(net::buffer(text));
  }
  struct Message {
    bool text = false;
    std::vector<std::uint8_t> bytes;
    nlohmann::json json() const { return nlohmann::json::parse(bytes.begin(), bytes.end()); }
  };
  Message read() {
    beast::flat_buffer b;
    ws_.read(b);
    Message m;
    m.text = ws_.got_text();
    const auto* p = static_cast<const std::uint8_t*>(b.data().data());
    m.bytes.assign(p, p + b.size());
    return m;
  }
  // The next text message (binary frames before it are returned in `skipped`).
  nlohmann::json read_json(std::vector<Message>* skipped = nullptr) {
    for (;;) {
      Message m = read();
      if (m.text) return m.json();
      if (skipped) skipped->push_back(std::move(m));
    }
  }

 private:
  net::io_context ioc_;
  websocket::stream<tcp::socket> ws_;
};

}  // namespace rmgs_viewer_test
