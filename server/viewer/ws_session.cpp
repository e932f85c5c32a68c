#include "viewer/ws_session.hpp"

#include <linux/sockios.h>
#include <sys/ioctl.h>

#include <chrono>
#include <limits>

#include "core/log.hpp"

namespace rmgs::viewer {
namespace {

constexpr int kProtocolVersion = 1;

// An integer JSON value in [lo, hi], else nullopt.
std::optional<std::int64_t> integer_in(const nlohmann::json& v, std::int64_t lo, std::int64_t hi) {
  std::int64_t x = 0;
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u > std::uint64_t(hi)) return std::nullopt;
    x = std::int64_t(u);
  } else if (v.is_number_integer()) {
    x = v.get<std::int64_t>();
  } else {
    return std::nullopt;
  }
  if (x < lo || x > hi) return std::nullopt;
  return x;
}

}  // namespace

WsSession::WsSession(tcp::socket&& socket, ViewerContext& ctx)
    : ws_(std::move(socket)), ctx_(ctx), drain_timer_(ws_.get_executor()) {}

void WsSession::run(HttpRequest req) {
  upgrade_ = std::move(req);
  beast::get_lowest_layer(ws_).expires_never();
  ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
  ws_.set_option(websocket::stream_base::decorator(
      [](websocket::response_type& res) { res.set(http::field::server, "rmgs-server"); }));
  ws_.read_message_max(kMaxMessageBytes);
  beast::error_code ec;
  beast::get_lowest_layer(ws_).socket().set_option(tcp::no_delay(true), ec);
  ws_.async_accept(upgrade_, beast::bind_front_handler(&WsSession::on_accept, shared_from_this()));
}

void WsSession::on_accept(beast::error_code ec) {
  if (ec) {
    spdlog::debug("viewer: WebSocket upgrade failed: {}", ec.message());
    return;
  }
  open_ = true;
  read();
}

void WsSession::read() {
  ws_.async_read(in_, beast::bind_front_handler(&WsSession::on_read, shared_from_this()));
}

void WsSession::on_read(beast::error_code ec, std::size_t) {
  if (ec) {  // closed by the client, a protocol violation, or the server stopping
    fail();
    return;
  }
  if (!ws_.got_text()) {
    send_error("the client sends only text frames (JSON control messages)");
  } else {
    handle_text(beast::buffers_to_string(in_.data()));
  }
  in_.consume(in_.size());
  if (open_) read();
}

void WsSession::handle_text(const std::string& text) {
  nlohmann::json msg;
  try {
    msg = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    send_error("message is not JSON");
    return;
  }
  if (!msg.is_object() || !msg.contains("type") || !msg["type"].is_string()) {
    send_error("message is not a JSON object with a string \"type\"");
    return;
  }
  const std::string type = msg["type"];
  if (type == "hello") {
    const auto v = msg.contains("version") ? integer_in(msg["version"], 0, 1 << 30) : std::nullopt;
    if (!v) {
      send_error("hello needs an integer \"version\"");
      return;
    }
    if (*v != kProtocolVersion) {
      send_error("protocol version " + std::to_string(*v) +
                 " is not supported (server: " + std::to_string(kProtocolVersion) + ")");
      close_after_write_ = true;
      return;
    }
    hello_ = true;
    send_control({{"type", "hello"},
                  {"version", kProtocolVersion},
                  {"server", ctx_.server_name},
                  {"tile_size_m", ctx_.config.tile_size_m}});
    return;
  }
  if (!hello_) {
    send_error("send hello first");
    return;
  }
  if (type == "subscribe")
    handle_subscribe(msg);
  else if (type == "ack")
    handle_ack(msg);
  else
    send_error("unknown message type \"" + type + "\"");
}

void WsSession::handle_subscribe(const nlohmann::json& msg) {
  const bool by_session = msg.contains("session"), by_map = msg.contains("map");
  if (by_session && by_map) {
    send_error("subscribe names a session or a map, not both");
    return;
  }
  std::optional<Target> target;
  if (by_session || by_map) {
    const nlohmann::json& id = msg[by_session ? "session" : "map"];
    if (!id.is_string() || id.get<std::string>().empty()) {
      send_error(std::string("subscribe: \"") + (by_session ? "session" : "map") +
                 "\" must be a non-empty string");
      return;
    }
    target = Target{by_session ? Target::Kind::kSession : Target::Kind::kMap, id};
  } else {
    try {
      target = ctx_.catalog.default_target();
    } catch (const std::exception& e) {
      send_error(std::string("cannot list sessions and maps: ") + e.what());
      return;
    }
    if (!target) {
      send_error("nothing to show: no session and no stored map");
      return;
    }
  }
  try {
    topic_ = ctx_.publisher.subscribe(*target);
  } catch (const UnknownTarget& e) {
    send_error(e.what());
    return;
  } catch (const std::exception& e) {
    send_error(std::string("cannot open ") + target->key() + ": " + e.what());
    return;
  }
  schedule_.reset();
  subscribed_sent_ = false;  // sent with the first published state (live, sh_degree)
  pump();
}

void WsSession::handle_ack(const nlohmann::json& msg) {
  if (!msg.contains("tiles") || !msg["tiles"].is_array()) {
    send_error("ack needs \"tiles\": [[kx, ky, kz, version], ...]");
    return;
  }
  const auto now = Clock::now();
  const std::int64_t i32lo = std::numeric_limits<std::int32_t>::min();
  const std::int64_t i32hi = std::numeric_limits<std::int32_t>::max();
  for (const nlohmann::json& t : msg["tiles"]) {
    std::optional<std::int64_t> k[3], v;
    if (t.is_array() && t.size() == 4) {
      for (int a = 0; a < 3; ++a)
        k[a] = integer_in(t[a], i32lo, i32hi);
      v = integer_in(t[3], 0, std::numeric_limits<std::uint32_t>::max());
    }
    if (!k[0] || !k[1] || !k[2] || !v) {
      send_error("ack: each tile is [kx, ky, kz, version] of integers (int32, uint32)");
      return;
    }
    schedule_.ack({std::int32_t(*k[0]), std::int32_t(*k[1]), std::int32_t(*k[2])},
                  std::uint32_t(*v), now);
  }
}

void WsSession::send_control(const nlohmann::json& msg) {
  if (control_.size() >= kMaxControlQueue) {
    spdlog::warn("viewer: a client sends faster than it reads; disconnecting it");
    fail();
    return;
  }
  control_.push_back(msg.dump());
  pump();
}

std::size_t WsSession::unsent_socket_bytes() {
  int n = 0;
  const int fd = beast::get_lowest_layer(ws_).socket().native_handle();
  if (ioctl(fd, SIOCOUTQ, &n) != 0) return 0;  // not a TCP socket: nothing to measure
  return n > 0 ? std::size_t(n) : 0;
}

void WsSession::pump() {
  if (!open_ || writing_) return;
  if (!control_.empty()) {
    writing_text_ = std::move(control_.front());
    control_.pop_front();
    writing_ = true;
    ws_.text(true);
    ws_.async_write(net::buffer(writing_text_),
                    beast::bind_front_handler(&WsSession::on_write, shared_from_this()));
    return;
  }
  if (close_after_write_) {
    open_ = false;
    ws_.async_close(websocket::close_code::policy_error,
                    [self = shared_from_this()](beast::error_code) {});
    return;
  }
  if (!topic_) return;
  const std::shared_ptr<const PublishedState> state = topic_->latest();
  if (!state) return;  // the first tick has not run yet; wake() comes after it
  if (!subscribed_sent_) {
    subscribed_sent_ = true;
    const Target& t = topic_->target();
    send_control({{"type", "subscribed"},
                  {t.kind == Target::Kind::kSession ? "session" : "map", t.id},
                  {"live", state->live},
                  {"sh_degree", state->sh1 ? 1 : 0}});
    return;
  }
  if (unsent_socket_bytes() > ctx_.config.send_buffer_bytes) {
    if (waiting_drain_) return;
    waiting_drain_ = true;  // look again shortly: the socket reports no "drained" event
    drain_timer_.expires_after(std::chrono::milliseconds(10));
    drain_timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
      self->waiting_drain_ = false;
      if (!ec) self->pump();
    });
    return;
  }
  std::optional<PickedFrame> f = schedule_.pick(*state, Clock::now());
  if (!f) return;
  writing_frame_ = std::move(f->frame);
  writing_ = true;
  ws_.binary(true);
  ws_.async_write(net::buffer(*writing_frame_),
                  beast::bind_front_handler(&WsSession::on_write, shared_from_this()));
}

void WsSession::on_write(beast::error_code ec, std::size_t) {
  writing_ = false;
  writing_frame_.reset();
  if (ec) {
    fail();
    return;
  }
  pump();
}

void WsSession::fail() {
  open_ = false;
  topic_.reset();
  drain_timer_.cancel();
  beast::error_code ec;
  beast::get_lowest_layer(ws_).socket().close(ec);
}

}  // namespace rmgs::viewer
