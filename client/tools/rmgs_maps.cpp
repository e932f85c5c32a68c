// rmgs-maps: lists the maps an RMGS server stores, or exports one as a file (INRIA 3DGS
// PLY or the keyframe trajectory as TUM).
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/command_line.hpp"
#include "core/error.hpp"
#include "lib/rpc_error.hpp"
#include "lib/slam_client.hpp"
#include "lib/status_format.hpp"

namespace {

using namespace rmgs;

constexpr const char* kUsage =
    "usage: rmgs-maps --server HOST:PORT [--token-file F] list\n"
    "       rmgs-maps --server HOST:PORT [--token-file F] export MAP --format ply|tum --out FILE\n"
    "                 [--chunk-bytes N]\n"
    "\n"
    "list:   the stored maps: id, name, last update (UTC), sessions, Gaussians, keyframes,\n"
    "        segments, bounds\n"
    "export: downloads map MAP as FILE: ply (INRIA 3DGS, binary little-endian) or tum (the\n"
    "        keyframe trajectory, t tx ty tz qx qy qz qw). The file appears only once it is\n"
    "        complete (written as FILE.part, chunk offsets checked, then renamed).\n"
    "\n"
    "  --server H:P       the RMGS server (required)\n"
    "  --token-file F     bearer token: the first line of F (sent as authorization metadata)\n"
    "  --format ply|tum   export format (required for export)\n"
    "  --out FILE         export destination (required for export)\n"
    "  --chunk-bytes N    export chunk size asked of the server (default: the server's, 1 MiB)\n"
    "  -h, --help         this text\n"
    "\n"
    "Exit status: 0 success, 1 bad input or server error, 2 bad usage.\n";

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "rmgs-maps: %s\n%s", message.c_str(), kUsage);
  std::exit(2);
}

struct Options {
  std::string server, token_file, command, map, format, out;
  std::uint32_t chunk_bytes = 0;
};

Options parse(int argc, char** argv) {
  Options o;
  core::CommandLine cl(argc, argv, "rmgs-maps");
  while (cl.next()) {
    const std::string a = cl.arg();
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--server") {
      o.server = cl.value();
    } else if (a == "--token-file") {
      o.token_file = cl.value();
    } else if (a == "--format") {
      o.format = cl.value();
      if (o.format != "ply" && o.format != "tum")
        usage_error("--format must be ply or tum, got '" + o.format + "'");
    } else if (a == "--out") {
      o.out = cl.value();
    } else if (a == "--chunk-bytes") {
      const std::string v = cl.value();
      const auto n = core::parse_decimal(v);
      if (!n || *n < 1 || *n > 64.0 * 1024 * 1024 ||
          *n != static_cast<double>(static_cast<long long>(*n)))
        usage_error("--chunk-bytes must be a whole number in [1, 67108864], got '" + v + "'");
      o.chunk_bytes = static_cast<std::uint32_t>(*n);
    } else if (!a.empty() && a[0] == '-') {
      usage_error("unknown option '" + a + "'");
    } else if (o.command.empty()) {
      o.command = a;
      if (o.command != "list" && o.command != "export")
        usage_error("unknown command '" + a + "' (list or export)");
    } else if (o.command == "export" && o.map.empty()) {
      o.map = a;
    } else {
      usage_error("unexpected argument '" + a + "'");
    }
  }
  if (o.command.empty()) usage_error("no command given (list or export)");
  if (o.server.empty()) usage_error("--server is required");
  if (o.command == "export") {
    if (o.map.empty()) usage_error("export needs MAP");
    if (o.format.empty()) usage_error("export needs --format ply|tum");
    if (o.out.empty()) usage_error("export needs --out FILE");
  } else if (!o.format.empty() || !o.out.empty() || o.chunk_bytes != 0) {
    usage_error("--format, --out and --chunk-bytes go with export");
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  try {
    client::ClientOptions co;
    co.target = o.server;
    if (!o.token_file.empty()) co.token = client::read_token_file(o.token_file);
    const client::SlamClient slam(co);
    if (o.command == "list") {
      std::fputs(client::format_map_list(slam.list_maps()).c_str(), stdout);
      return 0;
    }
    const auto r =
        slam.export_map(o.map, client::parse_export_format(o.format), o.out, o.chunk_bytes);
    std::printf("wrote %s (%s, %llu bytes in %llu chunks)\n", o.out.c_str(), o.format.c_str(),
                static_cast<unsigned long long>(r.bytes),
                static_cast<unsigned long long>(r.chunks));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmgs-maps: %s\n", e.what());
    return 1;
  }
}
