// rmgs-viewer-probe: a WebSocket client of rmgs-server's viewer for the integration test
// (tests/integration/viewer_live.sh): hello, subscribe (the default, or --session /
// --map), then for --seconds it decodes every frame with the C++ decoders, acks every
// tile, and prints one summary line:
//   probe: tiles=<live tiles> gaussians=<in them> tile_frames=<n> max_version=<v>
//     keyframes=<last trajectory's K> current_pose=<0|1> statuses=<n> live=<0|1>
//     latency_count=<n> latency_p50_ms=<x> latency_p95_ms=<x> frames_seen=<status frames>
// Exit status 1 on a protocol error (an error message, a frame that does not decode).
#include <sys/socket.h>

#include <atomic>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "core/command_line.hpp"
#include "storage/tile_codec.hpp"
#include "viewer/frames.hpp"

namespace {

namespace net = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = net::ip::tcp;
using namespace rmgs;

struct Options {
  std::string host = "127.0.0.1", port, token;
  nlohmann::json subscribe = {{"type", "subscribe"}};
  double seconds = 10;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  core::CommandLine cl(argc, argv, "rmgs-viewer-probe");
  while (cl.next()) {
    const std::string a = cl.arg();
    if (a == "--addr") {
      const std::string v = cl.value();
      const auto colon = v.rfind(':');
      if (colon == std::string::npos) cl.usage_error("--addr needs HOST:PORT");
      o.host = v.substr(0, colon);
      o.port = v.substr(colon + 1);
    } else if (a == "--token") {
      o.token = cl.value();
    } else if (a == "--session") {
      o.subscribe["session"] = cl.value();
    } else if (a == "--map") {
      o.subscribe["map"] = cl.value();
    } else if (a == "--seconds") {
      const auto v = core::parse_decimal(cl.value());
      if (!v || *v <= 0) cl.usage_error("--seconds needs a positive number");
      o.seconds = *v;
    } else {
      cl.usage_error("unknown argument " + a);
    }
  }
  if (o.port.empty()) cl.usage_error("--addr HOST:PORT is required");
  try {
    net::io_context ioc;
    websocket::stream<tcp::socket> ws(ioc);
    tcp::resolver resolver(ioc);
    net::connect(ws.next_layer(), resolver.resolve(o.host, o.port));
    ws.handshake(o.host + ":" + o.port, o.token.empty() ? "/ws" : "/ws?token=" + o.token);
    ws.text(true);
    ws.write(net::buffer(nlohmann::json{{"type", "hello"}, {"version", 1}}.dump()));
    ws.write(net::buffer(o.subscribe.dump()));

    // The deadline ends the blocking read by shutting the socket down.
    std::atomic<bool> done{false};
    const int fd = ws.next_layer().native_handle();
    std::thread deadline([&] {
      const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.seconds);
      while (!done && std::chrono::steady_clock::now() < end)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      ::shutdown(fd, SHUT_RDWR);
    });

    std::map<storage::TileKey, std::uint32_t> counts;
    std::size_t tile_frames = 0, statuses = 0, keyframes = 0;
    std::uint32_t max_version = 0;
    bool current = false, live = false, failed = false;
    nlohmann::json last_status, latency;
    for (;;) {
      beast::flat_buffer b;
      beast::error_code ec;
      ws.read(b, ec);
      if (ec) break;
      const auto* p = static_cast<const std::uint8_t*>(b.data().data());
      const std::size_t n = b.size();
      if (ws.got_text()) {
        const auto j = nlohmann::json::parse(p, p + n);
        if (j["type"] == "error") {
          std::fprintf(stderr, "probe: server error: %s\n", j.dump().c_str());
          failed = true;
          break;
        }
        if (j["type"] == "subscribed") live = j.value("live", false);
        continue;
      }
      if (n == 0) continue;
      if (p[0] == storage::kTileOpcode) {
        const storage::DecodedTile t = storage::decode_tile(p, n);
        counts[t.header.key] = t.header.count;
        max_version = std::max(max_version, t.header.version);
        ++tile_frames;
        ws.text(true);
        ws.write(
            net::buffer(nlohmann::json{
                {"type", "ack"},
                {"tiles", {{t.header.key.x, t.header.key.y, t.header.key.z, t.header.version}}}}
                            .dump()),
            ec);
      } else if (p[0] == viewer::kTrajectoryOpcode) {
        const viewer::Trajectory t = viewer::decode_trajectory(p, n);
        keyframes = t.keyframe_poses.size();
        current = current || t.current_pose.has_value();
      } else if (p[0] == viewer::kStatusOpcode) {
        last_status = viewer::decode_status(p, n);
        if (last_status.contains("tile_latency_ms")) latency = last_status["tile_latency_ms"];
        ++statuses;
      } else {
        std::fprintf(stderr, "probe: unknown opcode %d\n", int(p[0]));
        failed = true;
        break;
      }
    }
    done = true;
    deadline.join();
    std::size_t tiles = 0, gaussians = 0;
    for (const auto& [k, c] : counts) {
      tiles += c > 0;
      gaussians += c;
    }
    std::printf(
        "probe: tiles=%zu gaussians=%zu tile_frames=%zu max_version=%u keyframes=%zu "
        "current_pose=%d statuses=%zu live=%d latency_count=%d latency_p50_ms=%.1f "
        "latency_p95_ms=%.1f frames_seen=%d\n",
        tiles, gaussians, tile_frames, max_version, keyframes, int(current), statuses, int(live),
        latency.is_null() ? 0 : latency["count"].get<int>(),
        latency.is_null() ? 0.0 : latency["p50"].get<double>(),
        latency.is_null() ? 0.0 : latency["p95"].get<double>(),
        last_status.is_null() ? 0 : last_status.value("frames", 0));
    return failed ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmgs-viewer-probe: %s\n", e.what());
    return 1;
  }
}
