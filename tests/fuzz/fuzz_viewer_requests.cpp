// Fuzz target for the viewer's inputs from the network (issue 18): the same bytes are
//  1. an HTTP request, parsed by Beast with the server's limits and answered by the router
//     (answer_http) over a web root that has a secret file beside it;
//  2. WebSocket frames from a client, read by a server-role Beast stream after a completed
//     upgrade, each text message parsed as a control message;
//  3. a control message's text itself (parse_client_message).
//
// A bug is: a crash or sanitizer report, an exception out of the router or the parser, an
// answer that carries the secret or a file not inside the web root, an API answer without
// the token, a status the router never gives, a message larger than the limit read, or a
// parsed control message that does not survive being written and parsed again.
#include <boost/beast/_experimental/test/stream.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "fuzz_check.hpp"
#include "viewer/client_message.hpp"
#include "viewer/http_routes.hpp"

namespace {

using namespace rmgs::viewer;
namespace beast = boost::beast;
namespace net = boost::asio;
namespace fs = std::filesystem;

constexpr const char* kToken = "fuzz-token-5e2a";
constexpr const char* kSecret = "SECRET-0b7d41";

class EmptyCatalog : public Catalog {
 public:
  std::vector<nlohmann::json> sessions() override { return {}; }
  std::vector<nlohmann::json> maps() override { return {}; }
  std::optional<nlohmann::json> session(const std::string& id) override {
    if (id == "ses-1") return nlohmann::json{{"id", id}};
    return std::nullopt;
  }
  std::optional<Target> default_target() override { return std::nullopt; }
  std::shared_ptr<MapFeed> open(const Target& t) override { throw UnknownTarget(t.key()); }
};

// The web root (index.html, assets/app.js, a symlink out) and the secret beside it; made once
// per process under $TMPDIR, removed at exit. Returns the root; `files` gets every file's
// content by name.
std::string make_web_root(std::map<std::string, std::string>* files) {
  static const fs::path base =
      fs::temp_directory_path() / ("rmgs_fuzz_viewer_" + std::to_string(::getpid()));
  static const struct Remove {
    ~Remove() {
      std::error_code ec;
      fs::remove_all(base, ec);
    }
  } remove_at_exit;
  fs::remove_all(base);
  fs::create_directories(base / "root" / "assets");
  const std::map<std::string, std::string> content = {{"index.html", "<!doctype html>"},
                                                      {"assets/app.js", "console.log(1)"}};
  for (const auto& [name, body] : content)
    std::ofstream(base / "root" / name) << body;
  std::ofstream(base / "secret.txt") << kSecret;
  std::ofstream(base / "root" / ".hidden") << kSecret;
  std::error_code ec;
  fs::create_symlink(base / "secret.txt", base / "root" / "out.txt", ec);
  *files = content;
  return (base / "root").string();
}

void check_http(const std::string& bytes, const HttpOptions& options,
                const std::map<std::string, std::string>& files) {
  beast::http::request_parser<beast::http::string_body> parser;
  parser.header_limit(16 * 1024);  // as HttpSession
  parser.body_limit(64 * 1024);
  parser.eager(true);
  beast::error_code ec;
  parser.put(net::buffer(bytes), ec);
  if (ec || !parser.is_done()) return;
  const HttpRequest req = parser.release();
  static EmptyCatalog catalog;
  const HttpResponse res = answer_http(req, catalog, options);  // documented never to throw
  const std::string& body = res.body();
  FUZZ_REQUIRE(body.find(kSecret) == std::string::npos, std::string(req.target()));
  const int code = res.result_int();
  FUZZ_REQUIRE(code == 200 || code == 401 || code == 404 || code == 405 || code == 503,
               std::to_string(code));
  const SplitTarget t = split_target(std::string(req.target()));
  const bool api = t.path.compare(0, 5, "/api/") == 0;
  if (code == 200 && api)
    FUZZ_REQUIRE(authorized(req, options.token), "API answered without token");
  if (code == 200 && !api) {
    bool known = false;
    for (const auto& [name, content] : files)
      known = known || body == content;
    FUZZ_REQUIRE(known, "served something that is not a file of the web root");
  }
}

// The client's bytes after a completed upgrade, read as the server's WsSession reads them.
void check_websocket(const std::string& bytes) {
  net::io_context ioc;
  beast::test::stream server(ioc), client(ioc);
  server.connect(client);
  client.write_some(net::buffer(std::string(
      "GET /ws HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: upgrade\r\n"
      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n")));
  beast::websocket::stream<beast::test::stream&> ws(server);
  constexpr std::size_t kMaxMessage = 1 << 20;  // WsSession::kMaxMessageBytes
  ws.read_message_max(kMaxMessage);
  beast::error_code ec;
  ws.accept(ec);
  FUZZ_REQUIRE(!ec, ec.message());
  client.write_some(net::buffer(bytes));
  client.close();  // the peer goes away after its bytes
  for (;;) {
    beast::flat_buffer in;
    ws.read(in, ec);
    if (ec) return;
    FUZZ_REQUIRE(in.size() <= kMaxMessage, "a message over the limit");
    if (ws.got_text()) (void)parse_client_message(beast::buffers_to_string(in.data()));
  }
}

std::string unparse(const ClientMessage& m) {
  nlohmann::json j;
  if (const auto* h = std::get_if<HelloMessage>(&m)) {
    j = {{"type", "hello"}, {"version", h->version}};
  } else if (const auto* s = std::get_if<SubscribeMessage>(&m)) {
    j = {{"type", "subscribe"}};
    if (s->target) j[s->target->kind == Target::Kind::kSession ? "session" : "map"] = s->target->id;
  } else {
    j = {{"type", "ack"}, {"tiles", nlohmann::json::array()}};
    for (const auto& [k, v] : std::get<AckMessage>(m).tiles)
      j["tiles"].push_back({k.x, k.y, k.z, v});
  }
  return j.dump();
}

bool same(const ClientMessage& a, const ClientMessage& b) {
  return unparse(a) == unparse(b);
}

void check_client_message(const std::string& text) {
  const ClientMessage m = parse_client_message(text);
  if (const auto* bad = std::get_if<BadMessage>(&m)) {
    FUZZ_REQUIRE(!bad->error.empty() && bad->error.size() < 200, bad->error);
    return;
  }
  const ClientMessage again = parse_client_message(unparse(m));
  FUZZ_REQUIRE(!std::holds_alternative<BadMessage>(again) && same(m, again), text);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static std::map<std::string, std::string> files;
  static const HttpOptions options{kToken, make_web_root(&files)};
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    check_http(bytes, options, files);
    check_websocket(bytes);
    check_client_message(bytes);
  } catch (const std::exception& e) {
    fuzz_fail("unexpected exception", e.what());
  }
  return 0;
}
