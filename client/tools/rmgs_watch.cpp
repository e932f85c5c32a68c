// rmgs-watch: the live status of an RMGS session in the terminal, until it finishes.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/command_line.hpp"
#include "core/error.hpp"
#include "lib/rpc_error.hpp"
#include "lib/session_watcher.hpp"
#include "lib/slam_client.hpp"
#include "lib/status_format.hpp"

namespace {

using namespace rmgs;

constexpr const char* kUsage =
    "usage: rmgs-watch --server HOST:PORT [--token-file F] [--rate HZ] SESSION\n"
    "\n"
    "Shows the status of session SESSION as it changes: state, frames, keyframes, Gaussians,\n"
    "real-time factor, queue depths (depth/capacity), rejected packets; on a terminal one\n"
    "line redrawn in place, otherwise one line per update. Ends when the session finishes\n"
    "(printing the final status) or on Ctrl-C.\n"
    "\n"
    "  --server H:P     the RMGS server (required)\n"
    "  --token-file F   bearer token: the first line of F (sent as authorization metadata)\n"
    "  --rate HZ        updates per second at most (default 0: the server's default)\n"
    "  -h, --help       this text\n"
    "\n"
    "Exit status: 0 the session finished, 1 bad input, unknown session or server error,\n"
    "2 bad usage.\n";

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "rmgs-watch: %s\n%s", message.c_str(), kUsage);
  std::exit(2);
}

struct Options {
  std::string server, token_file, session;
  double rate_hz = 0;
};

Options parse(int argc, char** argv) {
  Options o;
  core::CommandLine cl(argc, argv, "rmgs-watch");
  while (cl.next()) {
    const std::string a = cl.arg();
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--server") {
      o.server = cl.value();
    } else if (a == "--token-file") {
      o.token_file = cl.value();
    } else if (a == "--rate") {
      const std::string v = cl.value();
      const auto r = core::parse_decimal(v);
      if (!r || *r < 0 || *r > 1000)
        usage_error("--rate must be a number in [0, 1000], got '" + v + "'");
      o.rate_hz = *r;
    } else if (!a.empty() && a[0] == '-') {
      usage_error("unknown option '" + a + "'");
    } else if (o.session.empty()) {
      o.session = a;
    } else {
      usage_error("unexpected argument '" + a + "' (one session at a time)");
    }
  }
  if (o.session.empty()) usage_error("no SESSION given");
  if (o.server.empty()) usage_error("--server is required");
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  const bool tty = isatty(fileno(stdout)) != 0;
  try {
    client::ClientOptions co;
    co.target = o.server;
    if (!o.token_file.empty()) co.token = client::read_token_file(o.token_file);
    const client::SlamClient slam(co);
    v1::SessionStatus last;
    bool any = false;
    client::SessionWatcher watcher(
        slam, o.session,
        [&](const v1::SessionUpdate& u) {
          last = u.status();
          any = true;
          const std::string line = client::status_line(last);
          if (tty)
            std::printf("\r%s\033[K", line.c_str());
          else
            std::printf("%s\n", line.c_str());
          std::fflush(stdout);
        },
        o.rate_hz);
    try {
      watcher.wait();
    } catch (...) {
      if (tty && any) std::printf("\n");
      throw;
    }
    if (tty && any) std::printf("\n");
    if (!any) {
      std::printf("session %s: the server sent no update\n", o.session.c_str());
    } else {
      const std::string id = last.session_id().empty() ? o.session : last.session_id();
      std::printf("%s state=%s\n", client::summary_line(id, last.map_id(), last).c_str(),
                  client::state_name(last.state()).c_str());
    }
    return 0;
  } catch (const std::exception& e) {
    std::fflush(stdout);
    std::fprintf(stderr, "rmgs-watch: %s\n", e.what());
    return 1;
  }
}
