#include "viewer/ws_session.hpp"

#include <linux/sockios.h>
#include <sys/ioctl.h>

#include <chrono>

#include "core/log.hpp"
#include "core/remote_text.hpp"
#include "viewer/client_message.hpp"

namespace rmgs::viewer {
namespace {

constexpr int kProtocolVersion = 1;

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
  const ClientMessage msg = parse_client_message(text);
  if (const auto* bad = std::get_if<BadMessage>(&msg)) {
    send_error(bad->error);
    return;
  }
  if (const auto* hello = std::get_if<HelloMessage>(&msg)) {
    if (hello->version != kProtocolVersion) {
      send_error("protocol version " + std::to_string(hello->version) +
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
  if (const auto* sub = std::get_if<SubscribeMessage>(&msg)) {
    subscribe(sub->target);
    return;
  }
  const auto now = Clock::now();
  for (const auto& [key, version] : std::get<AckMessage>(msg).tiles)
    schedule_.ack(key, version, now);
}

void WsSession::subscribe(std::optional<Target> target) {
  if (!target) {
    try {
      target = ctx_.catalog.default_target();
    } catch (const std::exception& e) {
      send_error(std::string("cannot list sessions and maps: ") + core::without_paths(e.what()));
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
    send_error(core::without_paths(e.what()));
    return;
  } catch (const std::exception& e) {
    send_error(std::string("cannot open ") + target->key() + ": " + core::without_paths(e.what()));
    return;
  }
  schedule_.reset();
  subscribed_sent_ = false;  // sent with the first published state (live, sh_degree)
  pump();
}

void WsSession::send_control(const nlohmann::json& msg) {
  if (control_.size() >= kMaxControlQueue) {
    spdlog::warn("viewer: a client sends faster than it reads; disconnecting it");
    fail();
    return;
  }
  // replace: an id echoed from the client must never make dump() throw on the I/O thread.
  control_.push_back(msg.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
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
