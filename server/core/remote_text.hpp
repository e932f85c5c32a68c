// Text that leaves the server for a remote client (gRPC status messages, session errors, the
// viewer's JSON and WebSocket errors). Internal messages name files to help whoever reads
// the server's log; a remote client must not learn the server's layout from them.
#pragma once

#include <string>
#include <string_view>

namespace rmgs::core {

// `message` with every absolute file-system path replaced by "<server path>". A path is a
// '/' that starts the text or follows a space, quote, bracket, '=', ':' or ',', up to the
// next space, quote or closing bracket, when it holds a second '/' or a '.' ("/tmp/x",
// "/rmgs.sqlite"); so "m/s", "1/3" and a lone "/" are left as they are. Control characters
// become spaces, so one message cannot forge extra log or terminal lines.
std::string without_paths(std::string_view message);

}  // namespace rmgs::core
