#include "viewer/viewer_server.hpp"

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/thread_pool.hpp>
#include <boost/beast/http.hpp>
#include <chrono>
#include <filesystem>
#include <optional>

#include "core/error.hpp"
#include "core/log.hpp"
#include "viewer/web_files.hpp"

namespace rmgs::viewer {
namespace {

// One plain HTTP connection (keep-alive); an authorized upgrade on /ws becomes a WsSession.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, ViewerContext& ctx) : stream_(std::move(socket)), ctx_(ctx) {}
  void run() { read(); }

 private:
  void read() {
    parser_.emplace();
    parser_->header_limit(16 * 1024);
    parser_->body_limit(64 * 1024);  // the API takes no bodies; anything bigger is abuse
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_,
                     beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec == http::error::end_of_stream) {
      stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
      return;
    }
    if (ec) return;  // timeout, reset, or a malformed request: drop the connection
    HttpRequest req = parser_->release();
    if (websocket::is_upgrade(req)) {
      const SplitTarget t = split_target(std::string(req.target()));
      if (t.path != "/ws") {
        write(json_response(req, http::status::not_found, {{"error", "WebSocket is at /ws"}}));
        return;
      }
      if (!authorized(req, ctx_.http.token)) {
        write(
            json_response(req, http::status::unauthorized, {{"error", "missing or wrong token"}}));
        return;
      }
      auto ws = std::make_shared<WsSession>(stream_.release_socket(), ctx_);
      ctx_.clients.push_back(ws);
      ws->run(std::move(req));
      return;
    }
    // Answered on a worker, written back on the I/O thread.
    net::post(*ctx_.workers, [self = shared_from_this(), req = std::move(req)] {
      HttpResponse res = answer_http(req, self->ctx_.catalog, self->ctx_.http);
      net::post(self->stream_.get_executor(),
                [self, res = std::move(res)]() mutable { self->write(std::move(res)); });
    });
  }

  void write(HttpResponse res) {
    res_ = std::move(res);
    http::async_write(stream_, res_,
                      beast::bind_front_handler(&HttpSession::on_write, shared_from_this()));
  }

  void on_write(beast::error_code ec, std::size_t) {
    if (ec) return;
    if (!res_.keep_alive()) {
      stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
      return;
    }
    read();
  }

  beast::tcp_stream stream_;
  ViewerContext& ctx_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
  HttpResponse res_;
};

}  // namespace

ViewerServer::ViewerServer(Catalog& catalog, const ViewerConfig& config,
                           ViewerServerOptions options)
    : publisher_(catalog, config),
      ctx_{catalog, publisher_, config, {options.token, options.web_root}, options.server_name,
           nullptr, {}},
      options_(std::move(options)) {
  if (ctx_.http.web_root.empty()) ctx_.http.web_root = default_web_root();
  if (options_.port < 0 || options_.port > 65535)
    throw std::invalid_argument("viewer port " + std::to_string(options_.port) +
                                " outside [0, 65535]");
}

ViewerServer::~ViewerServer() {
  stop();
}

int ViewerServer::start() {
  if (ioc_) return port_;
  const std::string where = options_.host + ":" + std::to_string(options_.port);
  ioc_ = std::make_unique<net::io_context>(1);
  workers_ = std::make_unique<net::thread_pool>(2);
  ctx_.workers = workers_.get();
  try {
    tcp::resolver resolver(*ioc_);
    const auto results = resolver.resolve(options_.host, std::to_string(options_.port),
                                          tcp::resolver::passive | tcp::resolver::numeric_service);
    if (results.empty()) throw core::ConfigError("viewer: cannot resolve " + options_.host);
    const tcp::endpoint ep = results.begin()->endpoint();
    acceptor_ = std::make_unique<tcp::acceptor>(*ioc_);
    acceptor_->open(ep.protocol());
    acceptor_->set_option(net::socket_base::reuse_address(true));
    acceptor_->bind(ep);
    acceptor_->listen(net::socket_base::max_listen_connections);
    port_ = acceptor_->local_endpoint().port();
  } catch (const boost::system::system_error& e) {
    acceptor_.reset();
    workers_.reset();
    ioc_.reset();
    throw core::ConfigError("viewer: cannot listen on " + where + ": " + e.code().message());
  }
  publisher_.set_on_publish([this] { net::post(*ioc_, [this] { wake_clients(); }); });
  publisher_.start();
  accept();
  io_thread_ = std::thread([this] {
    auto guard = net::make_work_guard(*ioc_);
    ioc_->run();
  });
  spdlog::info("viewer: http://{}:{}/ (web app {})", options_.host, port_, ctx_.http.web_root);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(std::filesystem::path(ctx_.http.web_root) / "index.html",
                                        ec))
    spdlog::warn(
        "viewer: no index.html in the web root '{}': pages answer 503 until the app is "
        "built (npm run build in web/) or --web-root names it",
        ctx_.http.web_root);
  return port_;
}

void ViewerServer::stop() {
  if (!ioc_) return;
  publisher_.stop();  // no more wake-ups posted
  ioc_->stop();       // no more requests handed to the workers
  if (io_thread_.joinable()) io_thread_.join();
  workers_->stop();  // queued requests are dropped with their connections,
  workers_->join();
  workers_.reset();  // while the I/O context still exists (their sockets belong to it)
  acceptor_.reset();
  ctx_.clients.clear();
  ioc_.reset();  // destroys the pending handlers, and with them the connections
}

void ViewerServer::accept() {
  acceptor_->async_accept(ioc_->get_executor(), [this](beast::error_code ec, tcp::socket s) {
    if (ec) {
      if (ec == net::error::operation_aborted) return;
      spdlog::warn("viewer: accept failed: {}", ec.message());
    } else {
      std::make_shared<HttpSession>(std::move(s), ctx_)->run();
    }
    accept();
  });
}

void ViewerServer::wake_clients() {
  std::size_t kept = 0;
  for (auto& w : ctx_.clients) {
    if (auto c = w.lock()) {
      c->wake();
      ctx_.clients[kept++] = w;
    }
  }
  ctx_.clients.resize(kept);
}

}  // namespace rmgs::viewer
