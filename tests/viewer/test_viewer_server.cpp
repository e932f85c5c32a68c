// The viewer server over loopback with Beast's own client: tokens, the JSON API, the web
// app's files, and a WebSocket session (hello, subscribe, tile / trajectory / status
// frames, acks, changes and removals), its errors, and a slow client next to a fast one.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <vector>

#include "fake_catalog.hpp"
#include "loopback_client.hpp"
#include "storage/tile_codec.hpp"
#include "viewer/frames.hpp"
#include "viewer/viewer_server.hpp"

namespace {

using namespace rmgs_viewer_test;
using rmgs::storage::TileKey;
namespace fs = std::filesystem;

const std::string kToken = "s3cret";

class ViewerServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    web_ = fs::path(RMGS_BINARY_DIR) / "tests" / "viewer_web_root" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::create_directories(web_ / "assets");
    std::ofstream(web_ / "index.html") << "<!doctype html><title>RMGS</title>";
    std::ofstream(web_ / "assets" / "app.js") << "console.log('rmgs');";
    feed_ = std::make_shared<FakeFeed>(true);
    feed_->set_map(gaussians_in_tiles(3, 10, 8.0f));
    const rmgs::core::SE3 kf(rmgs::core::SO3(), rmgs::core::Vec3(1, 2, 3));
    feed_->set_poses({kf, kf}, kf);
    catalog_.session_feeds["ses-1"] = feed_;
    catalog_.map_feeds["map-1"] = std::make_shared<FakeFeed>(false);
    cfg_.publish_period_s = 0.05;
  }
  int start(const std::string& web_root) {
    ViewerServerOptions o;
    o.host = "127.0.0.1";
    o.port = 0;
    o.token = kToken;
    o.web_root = web_root;
    o.server_name = "rmgs-server test";
    server_ = std::make_unique<ViewerServer>(catalog_, cfg_, o);
    return server_->start();
  }
  // Reads frames until every tile of `expect` (key → version at least) has come; returns
  // what came, by kind.
  struct Received {
    std::map<TileKey, rmgs::storage::DecodedTile> tiles;
    std::vector<nlohmann::json> statuses;
    std::vector<Trajectory> trajectories;
  };
  static void take(const WsClient::Message& m, Received* r) {
    ASSERT_FALSE(m.text) << std::string(m.bytes.begin(), m.bytes.end());
    ASSERT_FALSE(m.bytes.empty());
    if (m.bytes[0] == 0x01) {
      auto d = rmgs::storage::decode_tile(m.bytes.data(), m.bytes.size());
      r->tiles[d.header.key] = std::move(d);
    } else if (m.bytes[0] == 0x02) {
      r->trajectories.push_back(decode_trajectory(m.bytes.data(), m.bytes.size()));
    } else {
      ASSERT_EQ(m.bytes[0], 0x03);
      r->statuses.push_back(decode_status(m.bytes.data(), m.bytes.size()));
    }
  }

  fs::path web_;
  FakeCatalog catalog_;
  std::shared_ptr<FakeFeed> feed_;
  ViewerConfig cfg_;
  std::unique_ptr<ViewerServer> server_;
  Watchdog watchdog_{60};
};

TEST_F(ViewerServerTest, ApiNeedsTheTokenAndAnswersJson) {
  const int port = start(web_.string());
  ASSERT_GT(port, 0);
  auto r = http_get(port, "/api/v1/sessions");
  EXPECT_EQ(r.result(), http::status::unauthorized);
  EXPECT_TRUE(nlohmann::json::parse(r.body()).contains("error"));
  r = http_get(port, "/api/v1/sessions", {{http::field::authorization, "Bearer wrong"}});
  EXPECT_EQ(r.result(), http::status::unauthorized);
  r = http_get(port, "/api/v1/sessions?token=wrong");
  EXPECT_EQ(r.result(), http::status::unauthorized);

  r = http_get(port, "/api/v1/sessions", {{http::field::authorization, "Bearer " + kToken}});
  ASSERT_EQ(r.result(), http::status::ok);
  EXPECT_EQ(r[http::field::content_type], "application/json");
  auto j = nlohmann::json::parse(r.body());
  ASSERT_EQ(j["sessions"].size(), 1u);
  EXPECT_EQ(j["sessions"][0]["id"], "ses-1");
  r = http_get(port, "/api/v1/maps?token=" + kToken);
  ASSERT_EQ(r.result(), http::status::ok);
  EXPECT_EQ(nlohmann::json::parse(r.body())["maps"][0]["id"], "map-1");
  r = http_get(port, "/api/v1/default?token=" + kToken);
  EXPECT_EQ(nlohmann::json::parse(r.body()), (nlohmann::json{{"session", "ses-1"}}));
  r = http_get(port, "/api/v1/sessions/ses-1?token=" + kToken);
  ASSERT_EQ(r.result(), http::status::ok);
  EXPECT_EQ(nlohmann::json::parse(r.body())["live"], true);
  r = http_get(port, "/api/v1/sessions/nope?token=" + kToken);
  EXPECT_EQ(r.result(), http::status::not_found);
  EXPECT_EQ(nlohmann::json::parse(r.body())["error"], "unknown session nope");
  r = http_get(port, "/api/v1/bogus?token=" + kToken);
  EXPECT_EQ(r.result(), http::status::not_found);
  r = http_get(port, "/api/v1/sessions?token=" + kToken, {}, http::verb::post);
  EXPECT_EQ(r.result(), http::status::method_not_allowed);
}

TEST_F(ViewerServerTest, ServesTheWebAppWithoutToken) {
  const int port = start(web_.string());
  auto r = http_get(port, "/");
  ASSERT_EQ(r.result(), http::status::ok);
  EXPECT_EQ(r.body(), "<!doctype html><title>RMGS</title>");
  EXPECT_EQ(r[http::field::content_type], "text/html; charset=utf-8");
  r = http_get(port, "/?session=ses-1&token=" + kToken);
  EXPECT_EQ(r.result(), http::status::ok);
  r = http_get(port, "/assets/app.js");
  ASSERT_EQ(r.result(), http::status::ok);
  EXPECT_EQ(r[http::field::content_type], "text/javascript; charset=utf-8");
  EXPECT_EQ(http_get(port, "/assets/missing.js").result(), http::status::not_found);
  EXPECT_EQ(http_get(port, "/assets/../index.html").result(), http::status::not_found);
  EXPECT_EQ(http_get(port, "/assets/%2e%2e/index.html").result(), http::status::not_found);
  EXPECT_EQ(r["X-Content-Type-Options"], "nosniff");
}

// Issue 18: "GET //etc/hostname" served the machine's file, and "//<token file>" the token.
// Every spelling of a path outside the web root is 404, with or without the token, and the
// answer is the same as for a missing file.
TEST_F(ViewerServerTest, NoSpellingOfAPathReadsAFileOutsideTheWebRoot) {
  const fs::path token_file = web_.parent_path() / (web_.filename().string() + ".token");
  std::ofstream(token_file) << kToken << "\n";
  const int port = start(web_.string());
  const std::string abs = token_file.string();  // starts with '/'
  std::string encoded;
  for (const char c : abs)
    encoded += c == '/' ? std::string("%2F") : std::string(1, c);
  const std::string up = "/../" + token_file.filename().string();
  const std::vector<std::string> targets = {
      "/" + abs,
      "//" + abs,
      "///" + abs,
      "/" + encoded,
      "/%2F" + abs.substr(1),
      "/%2f%2e%2e/" + token_file.filename().string(),
      up,
      "/assets/.." + up,
      "/assets/%2e%2e/%2E%2E/" + token_file.filename().string(),
      "/assets/..%2F..%2F" + token_file.filename().string(),
      "/assets\\..\\..\\" + token_file.filename().string(),
      "/assets%5C..%5C..%5C" + token_file.filename().string(),
      "/index.html%00.js",
      "/%00" + abs,
      "/assets/%252e%252e/index.html",
      "/.." + abs,
      "//etc/hostname",
      "/%2Fetc%2Fhostname"};
  for (const std::string& target : targets) {
    for (const bool with_token : {false, true}) {
      const auto r = http_get(port, with_token ? target + "?token=" + kToken : target);
      EXPECT_EQ(r.result(), http::status::not_found) << target;
      EXPECT_EQ(r.body(), "not found\n") << target;
    }
  }
  fs::remove(token_file);
}

TEST_F(ViewerServerTest, MissingBuildAnswers503SayingHowToBuild) {
  const int port = start((web_ / "empty").string());
  const auto r = http_get(port, "/");
  EXPECT_EQ(r.result(), http::status::service_unavailable);
  EXPECT_NE(r.body().find("npm run build"), std::string::npos);
  // The API still works.
  EXPECT_EQ(http_get(port, "/api/v1/maps?token=" + kToken).result(), http::status::ok);
}

TEST_F(ViewerServerTest, WebSocketNeedsTheToken) {
  const int port = start(web_.string());
  EXPECT_THROW(WsClient(port, "/ws"), boost::system::system_error);
  EXPECT_THROW(WsClient(port, "/ws?token=wrong"), boost::system::system_error);
  EXPECT_THROW(WsClient(port, "/elsewhere?token=" + kToken), boost::system::system_error);
}

// The other routes with hostile paths: the API and the WebSocket take ids and one fixed
// path, never a file; their answers are JSON errors, and without the token always 401.
TEST_F(ViewerServerTest, TheApiAndTheWebSocketRefuseHostilePaths) {
  const int port = start(web_.string());
  for (const std::string& target : std::vector<std::string>{
           "/api/v1/sessions/..%2F..%2Fetc%2Fhostname", "/api/v1/sessions/../../../etc/hostname",
           "/api/v1/sessions/%00", "/api/v1/sessions/%2Fetc%2Fhostname", "/api/v1//sessions",
           "/api/v1/../v1/maps", "/api/v1/maps/", "/api/v1/sessions\\x", "/api/v1/sessions/%8A%CE",
           "/api/" + std::string(2000, 'a')}) {
    const auto no_token = http_get(port, target);
    EXPECT_EQ(no_token.result(), http::status::unauthorized) << target;
    const auto r = http_get(port, target, {{http::field::authorization, "Bearer " + kToken}});
    EXPECT_EQ(r.result(), http::status::not_found) << target;
    EXPECT_EQ(r[http::field::content_type], "application/json") << target;
    EXPECT_TRUE(nlohmann::json::parse(r.body()).contains("error")) << target;
  }
  for (const std::string& target : {"//ws", "/ws/..", "/ws/", "/./ws", "/ws%00"})
    EXPECT_THROW(WsClient(port, target + "?token=" + kToken), boost::system::system_error)
        << target;
}

TEST_F(ViewerServerTest, HelloSubscribeTilesTrajectoryStatusAcksAndChanges) {
  const int port = start(web_.string());
  WsClient ws(port, "/ws?token=" + kToken);
  ws.send({{"type", "hello"}, {"version", 1}});
  auto hello = ws.read_json();
  EXPECT_EQ(hello["type"], "hello");
  EXPECT_EQ(hello["version"], 1);
  EXPECT_EQ(hello["server"], "rmgs-server test");
  EXPECT_EQ(hello["tile_size_m"], 8.0);

  ws.send({{"type", "subscribe"}});  // the default: the live session
  auto sub = ws.read_json();
  EXPECT_EQ(sub["type"], "subscribed");
  EXPECT_EQ(sub["session"], "ses-1");
  EXPECT_EQ(sub["live"], true);
  EXPECT_EQ(sub["sh_degree"], 1);

  Received r;
  while (r.tiles.size() < 3 || r.trajectories.empty() || r.statuses.empty())
    take(ws.read(), &r);
  std::size_t count = 0;
  for (const auto& [key, t] : r.tiles) {
    EXPECT_EQ(t.header.version, 1u);
    EXPECT_TRUE(t.header.has_sh1);
    count += t.header.count;
  }
  EXPECT_EQ(count, 30u);
  EXPECT_EQ(r.trajectories[0].keyframe_poses.size(), 2u);
  ASSERT_TRUE(r.trajectories[0].current_pose);
  EXPECT_NEAR(r.trajectories[0].current_pose->translation().z(), 3.0, 1e-6);
  EXPECT_EQ(r.statuses[0]["live"], true);
  EXPECT_EQ(r.statuses[0]["tiles"], 3);
  EXPECT_EQ(r.statuses[0]["state"], "tracking");

  // Acks come back as the latency in a later status.
  nlohmann::json acks = nlohmann::json::array();
  for (const auto& [key, t] : r.tiles)
    acks.push_back({key.x, key.y, key.z, t.header.version});
  ws.send({{"type", "ack"}, {"tiles", acks}});
  nlohmann::json latency;
  while (latency.is_null()) {
    Received more;
    take(ws.read(), &more);
    for (const auto& s : more.statuses)
      if (s.contains("tile_latency_ms")) latency = s["tile_latency_ms"];
  }
  EXPECT_EQ(latency["count"], 3);
  EXPECT_GE(latency["p50"].get<double>(), 0.0);
  EXPECT_LT(latency["max"].get<double>(), 30000.0);

  // The map changes in tile 0 and loses tile 2: a new version of 0, a removal of 2, and
  // nothing for tile 1.
  Gaussians g = gaussians_in_tiles(2, 10, 8.0f);
  g.means[0].z() += 0.5f;
  feed_->set_map(g);
  Received changes;
  while (!changes.tiles.count({0, 0, 0}) || !changes.tiles.count({2, 0, 0}))
    take(ws.read(), &changes);
  EXPECT_EQ(changes.tiles.at({0, 0, 0}).header.version, 2u);
  EXPECT_EQ(changes.tiles.at({2, 0, 0}).header.version, 2u);
  EXPECT_EQ(changes.tiles.at({2, 0, 0}).header.count, 0u);
  EXPECT_FALSE(changes.tiles.count({1, 0, 0}));

  // A new subscribe (a stored map) replaces the first.
  ws.send({{"type", "subscribe"}, {"map", "map-1"}});
  std::vector<WsClient::Message> skipped;
  auto sub2 = ws.read_json(&skipped);
  EXPECT_EQ(sub2["type"], "subscribed");
  EXPECT_EQ(sub2["map"], "map-1");
  EXPECT_EQ(sub2["live"], false);
}

TEST_F(ViewerServerTest, BadMessagesGetErrorsAndAVersionMismatchCloses) {
  const int port = start(web_.string());
  WsClient ws(port, "/ws?token=" + kToken);
  ws.send({{"type", "subscribe"}});
  EXPECT_EQ(ws.read_json()["message"], "send hello first");
  ws.send_text("{not json");
  EXPECT_EQ(ws.read_json()["message"], "message is not JSON");
  ws.send_binary("\x01\x02");
  EXPECT_NE(ws.read_json()["message"].get<std::string>().find("only text"), std::string::npos);
  ws.send({{"type", "hello"}, {"version", 1}});
  EXPECT_EQ(ws.read_json()["type"], "hello");
  ws.send({{"type", "subscribe"}, {"session", "nope"}});
  auto e = ws.read_json();
  EXPECT_EQ(e["type"], "error");
  EXPECT_NE(e["message"].get<std::string>().find("unknown session:nope"), std::string::npos);
  ws.send({{"type", "subscribe"}, {"session", 5}});
  EXPECT_NE(ws.read_json()["message"].get<std::string>().find("non-empty string"),
            std::string::npos);
  ws.send({{"type", "ack"}, {"tiles", {{1, 2}}}});
  EXPECT_NE(ws.read_json()["message"].get<std::string>().find("[kx, ky, kz, version]"),
            std::string::npos);
  ws.send({{"type", "dance"}});
  EXPECT_EQ(ws.read_json()["message"], "unknown message type \"dance\"");

  WsClient old(port, "/ws?token=" + kToken);
  old.send({{"type", "hello"}, {"version", 2}});
  auto err = old.read_json();
  EXPECT_EQ(err["type"], "error");
  EXPECT_NE(err["message"].get<std::string>().find("version 2"), std::string::npos);
  EXPECT_THROW(old.read(), boost::system::system_error);  // closed by the server
}

TEST_F(ViewerServerTest, ASlowClientDoesNotHoldBackAFastOne) {
  cfg_.send_buffer_bytes = 65536;
  feed_->set_map(gaussians_in_tiles(100, 1000, 8.0f));  // ~2 MB of tiles
  const int port = start(web_.string());
  WsClient slow(port, "/ws?token=" + kToken);
  slow.send({{"type", "hello"}, {"version", 1}});
  slow.send({{"type", "subscribe"}});
  // The slow one reads nothing now. The fast one gets every tile.
  WsClient fast(port, "/ws?token=" + kToken);
  fast.send({{"type", "hello"}, {"version", 1}});
  fast.read_json();
  fast.send({{"type", "subscribe"}});
  fast.read_json();
  Received r;
  const auto t0 = std::chrono::steady_clock::now();
  while (r.tiles.size() < 100)
    take(fast.read(), &r);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(20));
  // The slow one, reading at last, gets each tile once (no backlog of versions).
  slow.read_json();  // hello
  slow.read_json();  // subscribed
  Received s;
  std::size_t tile_frames = 0;
  while (s.tiles.size() < 100) {
    const auto m = slow.read();
    tile_frames += !m.text && m.bytes[0] == 0x01;
    take(m, &s);
  }
  EXPECT_EQ(tile_frames, 100u);
}

}  // namespace
