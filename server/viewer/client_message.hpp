// The browser's WebSocket control messages (web/PROTOCOL.md "Client messages"), parsed from
// a text frame: hello, subscribe, ack, or what is wrong with it. Pure: no state, no I/O, so
// the WebSocket session and the fuzz target share it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "storage/tile_codec.hpp"
#include "viewer/catalog.hpp"

namespace rmgs::viewer {

struct HelloMessage {
  std::int64_t version = 0;  // in [0, 2^30]
};
struct SubscribeMessage {
  std::optional<Target> target;  // nullopt: the default target (`/`'s choice)
};
struct AckMessage {
  std::vector<std::pair<storage::TileKey, std::uint32_t>> tiles;  // key, version
};
// A message that is not one of the above; `error` is the reply's text (it echoes at most a
// short type name from the message).
struct BadMessage {
  std::string error;
};
using ClientMessage = std::variant<HelloMessage, SubscribeMessage, AckMessage, BadMessage>;

// Never throws; anything but a well-formed message is a BadMessage.
ClientMessage parse_client_message(std::string_view text);

}  // namespace rmgs::viewer
