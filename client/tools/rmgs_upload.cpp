// rmgs-upload: streams a ROS1 bag to an RMGS server (the Slam service) as one session, at
// the recorded pace or as fast as the server takes it, with a progress bar and the live
// session status; finishes the session and prints its report.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "bag/bag_reader.hpp"
#include "bag/dataset_config.hpp"
#include "core/command_line.hpp"
#include "core/error.hpp"
#include "core/progress_bar.hpp"
#include "core/stream_pacer.hpp"
#include "lib/rpc_error.hpp"
#include "lib/sensor_stream.hpp"
#include "lib/session_watcher.hpp"
#include "lib/slam_client.hpp"
#include "lib/status_format.hpp"
#include "sensors/sensor_config.hpp"

namespace {

using namespace rmgs;

constexpr const char* kUsage =
    "usage: rmgs-upload BAG --server HOST:PORT --dataset D.yaml --sensors S.yaml\n"
    "                   [--rate R|max] [--token-file F] [--name NAME] [--mode auto|lio|livo]\n"
    "                   [--extend-map MAP [--initial-pose 'TX TY TZ QX QY QZ QW']]\n"
    "                   [--refine-iters N]\n"
    "\n"
    "Streams the bag's IMU, LiDAR and camera packets (topics from the dataset config) to the\n"
    "server as one session, with a progress bar and the live session status (frames,\n"
    "Gaussians, real-time factor, queue depths), then finishes the session (final\n"
    "refinement, map stored) and prints the report. After streaming, one line\n"
    "  throughput: packets=<n> messages=<n> mib=<x> wall_s=<s> blocked_s=<s> packets_per_s=<x>\n"
    "  mib_per_s=<x> unblocked_mib_per_s=<x> sensor_s=<s> x_real_time=<x>\n"
    "(wall_s: first packet read to the server's answer; blocked_s: held by the server's\n"
    "backpressure); the last line printed is\n"
    "  session=<id> map=<id> frames=<n> rejected=<n>\n"
    "\n"
    "  BAG               ROS1 bag\n"
    "  --server H:P      the RMGS server (required)\n"
    "  --dataset FILE    the bag's topics (config/datasets/*.yaml) (required)\n"
    "  --sensors FILE    the rig calibration (config/sensors/*.yaml) (required)\n"
    "  --rate R|max      R x the recorded pace (default 1: live), or max: as fast as the\n"
    "                    server reads (it pushes back when its queues are full)\n"
    "  --token-file F    bearer token: the first line of F (sent as authorization metadata)\n"
    "  --name NAME       session name (default: the bag's file name)\n"
    "  --mode M          auto (default: livo with a camera, else lio), lio or livo\n"
    "  --extend-map MAP  extend a stored map instead of starting a new one: the session\n"
    "                    starts from its Gaussians and keyframes and adds to it\n"
    "  --initial-pose P  with --extend-map: the session's first IMU pose in the stored map\n"
    "                    (TUM order: metres, then the quaternion x y z w; spaces or commas).\n"
    "                    Default: the session's world frame is the map's (same start)\n"
    "  --refine-iters N  final refinement iterations (default 0: the server's default)\n"
    "  -h, --help        this text\n"
    "\n"
    "Exit status: 0 success, 1 bad input, server error or failed session, 2 bad usage.\n";

[[noreturn]] void usage_error(const std::string& message) {
  std::fprintf(stderr, "rmgs-upload: %s\n%s", message.c_str(), kUsage);
  std::exit(2);
}

struct Options {
  std::string bag, server, dataset, sensors, token_file, name, extend_map;
  std::optional<core::SE3> initial_pose;
  std::string mode = "auto";
  double rate = 1.0;  // 0: max
  std::uint32_t refine_iters = 0;
};

// "TX TY TZ QX QY QZ QW" (a TUM line's pose; commas allowed): nullopt unless 7 finite numbers
// with a quaternion of unit length (within 1e-3).
std::optional<core::SE3> parse_tum_pose(std::string text) {
  std::replace(text.begin(), text.end(), ',', ' ');
  std::vector<double> v;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && text[i] == ' ')
      ++i;
    std::size_t j = i;
    while (j < text.size() && text[j] != ' ')
      ++j;
    if (j > i) {
      const auto x = core::parse_decimal(text.substr(i, j - i));
      if (!x || !std::isfinite(*x)) return std::nullopt;
      v.push_back(*x);
    }
    i = j;
  }
  if (v.size() != 7) return std::nullopt;
  const Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  if (std::abs(q.norm() - 1.0) > 1e-3) return std::nullopt;
  return core::SE3(core::SO3(q), core::Vec3(v[0], v[1], v[2]));
}

Options parse(int argc, char** argv) {
  Options o;
  core::CommandLine cl(argc, argv, "rmgs-upload");
  while (cl.next()) {
    const std::string a = cl.arg();
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      std::exit(0);
    } else if (a == "--server") {
      o.server = cl.value();
    } else if (a == "--dataset") {
      o.dataset = cl.value();
    } else if (a == "--sensors") {
      o.sensors = cl.value();
    } else if (a == "--token-file") {
      o.token_file = cl.value();
    } else if (a == "--name") {
      o.name = cl.value();
    } else if (a == "--extend-map") {
      o.extend_map = cl.value();
    } else if (a == "--initial-pose") {
      const std::string v = cl.value();
      o.initial_pose = parse_tum_pose(v);
      if (!o.initial_pose)
        usage_error(
            "--initial-pose needs 7 numbers 'TX TY TZ QX QY QZ QW' with a unit "
            "quaternion, got '" +
            v + "'");
    } else if (a == "--mode") {
      o.mode = cl.value();
      if (o.mode != "auto" && o.mode != "lio" && o.mode != "livo")
        usage_error("--mode must be auto, lio or livo, got '" + o.mode + "'");
    } else if (a == "--rate") {
      const std::string v = cl.value();
      if (v == "max") {
        o.rate = 0;
      } else {
        const auto r = core::parse_decimal(v);
        if (!r || *r <= 0 || *r > 1000)
          usage_error("--rate must be a number in (0, 1000] or max, got '" + v + "'");
        o.rate = *r;
      }
    } else if (a == "--refine-iters") {
      const std::string v = cl.value();
      const auto n = core::parse_decimal(v);
      if (!n || *n < 0 || *n > 1e9 || *n != static_cast<double>(static_cast<long long>(*n)))
        usage_error("--refine-iters must be a whole number >= 0, got '" + v + "'");
      o.refine_iters = static_cast<std::uint32_t>(*n);
    } else if (!a.empty() && a[0] == '-') {
      usage_error("unknown option '" + a + "'");
    } else if (o.bag.empty()) {
      o.bag = a;
    } else {
      usage_error("unexpected argument '" + a + "' (one bag at a time)");
    }
  }
  if (o.bag.empty()) usage_error("no BAG given");
  if (o.server.empty()) usage_error("--server is required");
  if (o.dataset.empty()) usage_error("--dataset is required");
  if (o.sensors.empty()) usage_error("--sensors is required");
  if (o.initial_pose && o.extend_map.empty())
    usage_error("--initial-pose is only meaningful with --extend-map");
  if (o.name.empty()) {
    const auto slash = o.bag.find_last_of('/');
    o.name = slash == std::string::npos ? o.bag : o.bag.substr(slash + 1);
  }
  return o;
}

// The progress bar's detail: a compact form of the live status.
std::string live_detail(const std::optional<v1::SessionStatus>& s, double blocked_s) {
  char buf[64];
  std::string d;
  if (s) {
    d = client::state_name(s->state()) + " frames " + std::to_string(s->frames()) + " gauss " +
        client::human_count(static_cast<double>(s->gaussians()));
    std::snprintf(buf, sizeof buf, " rtf %.2f", s->real_time_factor());
    d += buf;
    if (s->queues_size() > 0) {
      d += " q";
      for (const auto& q : s->queues())
        d += " " + std::to_string(q.depth()) + "/" + std::to_string(q.capacity());
    }
    if (s->packets_rejected() > 0) d += " rej " + std::to_string(s->packets_rejected());
  }
  if (blocked_s >= 0.1) {
    std::snprintf(buf, sizeof buf, "%swait %.1fs", d.empty() ? "" : " ", blocked_s);
    d += buf;
  }
  return d;
}

// One machine-readable line on the streaming phase (first packet read to the server's
// answer to the half-close): what crossed the wire, how fast, and how long push() was held
// by the server (backpressure). unblocked_mib_per_s is the rate over the time the client
// was not held: what this client reads, converts and sends on its own.
void print_throughput(const client::StreamStats& st, double wall_s, double sensor_s) {
  const double mib = static_cast<double>(st.bytes) / (1024.0 * 1024.0);
  const double blocked_s = std::chrono::duration<double>(st.blocked).count();
  const auto per = [](double x, double s) { return s > 0 ? x / s : 0.0; };
  std::printf(
      "throughput: packets=%llu messages=%llu mib=%.2f wall_s=%.3f blocked_s=%.3f "
      "packets_per_s=%.1f mib_per_s=%.2f unblocked_mib_per_s=%.2f sensor_s=%.3f "
      "x_real_time=%.2f\n",
      static_cast<unsigned long long>(st.packets), static_cast<unsigned long long>(st.messages),
      mib, wall_s, blocked_s, per(static_cast<double>(st.packets), wall_s), per(mib, wall_s),
      per(mib, wall_s - blocked_s), sensor_s, per(sensor_s, wall_s));
}

int run(const Options& o) {
  const sensors::SensorConfig rig = sensors::load_sensor_config(o.sensors);
  const bag::DatasetConfig dataset = bag::load_dataset_config(o.dataset);
  bag::BagReader reader(o.bag, dataset);

  client::ClientOptions co;
  co.target = o.server;
  if (!o.token_file.empty()) co.token = client::read_token_file(o.token_file);
  const client::SlamClient slam(co);
  const client::SessionIds ids = slam.create_session(
      o.name, rig, client::parse_tracking_mode(o.mode), o.extend_map, o.initial_pose);
  char rate[32] = "max";
  if (o.rate > 0) std::snprintf(rate, sizeof rate, "%gx", o.rate);
  std::printf("rmgs-upload: %s -> %s: session %s, map %s%s, rig %s, %zu messages, rate %s\n",
              o.bag.c_str(), o.server.c_str(), ids.session_id.c_str(), ids.map_id.c_str(),
              o.extend_map.empty() ? " (new)" : " (extended)", rig.name.c_str(),
              reader.message_count(), rate);
  std::fflush(stdout);

  std::mutex mu;
  std::optional<v1::SessionStatus> live;
  client::SessionWatcher watcher(slam, ids.session_id, [&](const v1::SessionUpdate& u) {
    std::lock_guard<std::mutex> lock(mu);
    live = u.status();
  });
  const auto latest = [&] {
    std::lock_guard<std::mutex> lock(mu);
    return live;
  };

  const bool tty = isatty(fileno(stderr)) != 0;  // the progress bar redraws one line there
  client::StreamOptions so;
  client::SensorStream stream(slam, ids.session_id, so);
  using clock = std::chrono::steady_clock;
  std::uint64_t n = 0, unreadable = 0;
  core::TimeNs first = 0, newest = 0;
  clock::time_point wall0;
  core::StreamPacer pacer(o.rate);
  {
    core::ProgressBar bar("upload", reader.message_count());
    for (;;) {
      std::optional<sensors::SensorPacket> p;
      try {
        p = reader.next();
      } catch (const core::InputError& e) {
        if (unreadable++ < 10)
          std::fprintf(stderr, "%srmgs-upload: skipped: %s\n", tty ? "\r\033[K" : "", e.what());
        continue;
      }
      if (!p) break;
      const core::TimeNs stamp = sensors::packet_stamp(*p);
      if (n == 0) {
        first = newest = stamp;
        wall0 = clock::now();
      }
      newest = std::max(newest, stamp);
      if (pacer.paced()) {
        const auto target = pacer.due(stamp);
        const auto now = clock::now();
        if (target > now) {
          if (target - now >= so.max_delay) stream.flush();  // do not hold data while idle
          std::this_thread::sleep_until(target);
        }
      }
      stream.push(*p);
      if (++n % 50 == 0)
        bar.update(n, live_detail(latest(),
                                  std::chrono::duration<double>(stream.stats().blocked).count()));
    }
    bar.finish(
        live_detail(latest(), std::chrono::duration<double>(stream.stats().blocked).count()));
  }
  const v1::StreamSensorsResponse streamed = stream.close();
  const double stream_wall_s =
      n == 0 ? 0.0 : std::chrono::duration<double>(clock::now() - wall0).count();
  const auto& st = stream.stats();
  std::printf(
      "streamed: %llu packets in %llu messages (%.1f MiB), %.2f s of sensor time; server "
      "accepted %llu, rejected %llu; waited %.1f s on the server\n",
      static_cast<unsigned long long>(st.packets), static_cast<unsigned long long>(st.messages),
      static_cast<double>(st.bytes) / (1024.0 * 1024.0), core::to_seconds(newest - first),
      static_cast<unsigned long long>(streamed.accepted()),
      static_cast<unsigned long long>(streamed.rejected()),
      std::chrono::duration<double>(st.blocked).count());
  print_throughput(st, stream_wall_s, core::to_seconds(newest - first));
  for (const auto& r : streamed.rejections())
    std::printf("  rejected %llu: %s\n", static_cast<unsigned long long>(r.count()),
                r.reason().c_str());
  if (unreadable > 0)
    std::printf("bag: %llu message(s) could not be decoded and were skipped\n",
                static_cast<unsigned long long>(unreadable));
  std::printf("finishing the session (final refinement, storing the map) ...\n");
  std::fflush(stdout);

  const v1::SessionReport report = slam.finish_session(ids.session_id, o.refine_iters);
  const bool watch_failed = watcher.finished();
  watcher.stop();
  if (watch_failed) {
    try {
      watcher.wait();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "rmgs-upload: warning: live status unavailable: %s\n", e.what());
    }
  }
  v1::SessionReport shown = report;  // the ids CreateSession gave, if the report lacks them
  if (shown.status().session_id().empty()) shown.mutable_status()->set_session_id(ids.session_id);
  if (shown.status().map_id().empty()) shown.mutable_status()->set_map_id(ids.map_id);
  std::fputs(client::format_report(shown).c_str(), stdout);
  std::printf("%s\n", client::summary_line(ids.session_id, ids.map_id, report.status()).c_str());
  if (report.status().state() == v1::SESSION_STATE_FAILED) {
    std::fprintf(stderr, "rmgs-upload: the session failed\n");
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  try {
    return run(o);
  } catch (const std::exception& e) {
    std::fflush(stdout);
    std::fprintf(stderr, "rmgs-upload: %s\n", e.what());
    return 1;
  }
}
