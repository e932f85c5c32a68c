#include "viewer/client_message.hpp"

#include <algorithm>
#include <limits>
#include <nlohmann/json.hpp>

namespace rmgs::viewer {
namespace {

using nlohmann::json;

// An integer JSON value in [lo, hi], else nullopt.
std::optional<std::int64_t> integer_in(const json& v, std::int64_t lo, std::int64_t hi) {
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

ClientMessage parse_hello(const json& msg) {
  const auto v = msg.contains("version") ? integer_in(msg["version"], 0, 1 << 30) : std::nullopt;
  if (!v) return BadMessage{"hello needs an integer \"version\""};
  return HelloMessage{*v};
}

ClientMessage parse_subscribe(const json& msg) {
  const bool by_session = msg.contains("session"), by_map = msg.contains("map");
  if (by_session && by_map) return BadMessage{"subscribe names a session or a map, not both"};
  if (!by_session && !by_map) return SubscribeMessage{};
  const json& id = msg[by_session ? "session" : "map"];
  if (!id.is_string() || id.get<std::string>().empty())
    return BadMessage{std::string("subscribe: \"") + (by_session ? "session" : "map") +
                      "\" must be a non-empty string"};
  return SubscribeMessage{
      Target{by_session ? Target::Kind::kSession : Target::Kind::kMap, id.get<std::string>()}};
}

ClientMessage parse_ack(const json& msg) {
  if (!msg.contains("tiles") || !msg["tiles"].is_array())
    return BadMessage{"ack needs \"tiles\": [[kx, ky, kz, version], ...]"};
  const std::int64_t i32lo = std::numeric_limits<std::int32_t>::min();
  const std::int64_t i32hi = std::numeric_limits<std::int32_t>::max();
  AckMessage ack;
  for (const json& t : msg["tiles"]) {
    std::optional<std::int64_t> k[3], v;
    if (t.is_array() && t.size() == 4) {
      for (int a = 0; a < 3; ++a)
        k[a] = integer_in(t[a], i32lo, i32hi);
      v = integer_in(t[3], 0, std::numeric_limits<std::uint32_t>::max());
    }
    if (!k[0] || !k[1] || !k[2] || !v)
      return BadMessage{"ack: each tile is [kx, ky, kz, version] of integers (int32, uint32)"};
    ack.tiles.push_back(
        {{std::int32_t(*k[0]), std::int32_t(*k[1]), std::int32_t(*k[2])}, std::uint32_t(*v)});
  }
  return ack;
}

// The deepest nesting of arrays and objects in `text` (outside strings). A client message
// is 3 deep; a megabyte of '[' would be a million levels for the JSON library to build and
// tear down, so such a message is refused before it is parsed.
int nesting_depth(std::string_view text) {
  int depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

}  // namespace

ClientMessage parse_client_message(std::string_view text) {
  if (nesting_depth(text) > 16) return BadMessage{"message nests too deeply"};
  const json msg = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (msg.is_discarded()) return BadMessage{"message is not JSON"};
  if (!msg.is_object() || !msg.contains("type") || !msg["type"].is_string())
    return BadMessage{"message is not a JSON object with a string \"type\""};
  const std::string type = msg["type"];
  if (type == "hello") return parse_hello(msg);
  if (type == "subscribe") return parse_subscribe(msg);
  if (type == "ack") return parse_ack(msg);
  return BadMessage{"unknown message type \"" + type.substr(0, 40) + "\""};
}

}  // namespace rmgs::viewer
