#include "lib/status_format.hpp"

#include <cctype>
#include <cstdio>
#include <ctime>

namespace rmgs::client {
namespace {

std::string printf_string(const char* fmt, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, a);
  return buf;
}

}  // namespace

std::string state_name(v1::SessionState state) {
  std::string s = v1::SessionState_Name(state);
  const std::string prefix = "SESSION_STATE_";
  if (s.empty()) return "state " + std::to_string(static_cast<int>(state));
  if (s.compare(0, prefix.size(), prefix) == 0) s.erase(0, prefix.size());
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string human_count(double n) {
  if (n >= 1e9) return printf_string("%.2fG", n / 1e9);
  if (n >= 1e6) return printf_string("%.2fM", n / 1e6);
  if (n >= 1e4) return printf_string("%.1fk", n / 1e3);
  return printf_string("%.0f", n);
}

std::string utc_time(std::int64_t ns) {
  if (ns == 0) return "-";
  const std::time_t t = static_cast<std::time_t>(ns / 1'000'000'000);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", &tm);
  return buf;
}

std::string status_line(const v1::SessionStatus& s) {
  std::string line = state_name(s.state());
  line += " frames " + std::to_string(s.frames());
  line += " kf " + std::to_string(s.keyframes());
  line += " gaussians " + human_count(static_cast<double>(s.gaussians()));
  line += " rtf " + printf_string("%.2f", s.real_time_factor());
  if (s.loop_closures() > 0) line += " loops " + std::to_string(s.loop_closures());
  if (s.has_tracking() && s.tracking().frames() > 0) {
    const auto& t = s.tracking();
    line += " track p99 " + printf_string("%.0f", t.latency_p99_ms()) + "ms";
    if (t.frames_late() > 0) line += " late " + std::to_string(t.frames_late());
    if (t.resets() > 0) line += " resets " + std::to_string(t.resets());
    if (t.shed_level() > 0) line += " shed " + std::to_string(t.shed_level());
  }
  if (s.queues_size() > 0) {
    line += " queues";
    for (const auto& q : s.queues())
      line += " " + q.name() + " " + std::to_string(q.depth()) + "/" + std::to_string(q.capacity());
  }
  if (s.packets_rejected() > 0) line += " rejected " + std::to_string(s.packets_rejected());
  if (s.errors_size() > 0) line += " errors " + std::to_string(s.errors_size());
  return line;
}

std::string format_report(const v1::SessionReport& r) {
  const auto& s = r.status();
  std::string out;
  const auto row = [&out](const char* key, const std::string& value) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%-18s ", key);
    out += buf + value + "\n";
  };
  row("session", s.session_id());
  row("map", s.map_id());
  row("state", state_name(s.state()));
  row("packets", std::to_string(s.packets_accepted()) + " accepted, " +
                     std::to_string(s.packets_rejected()) + " rejected");
  for (const auto& rc : s.rejections())
    row("  rejected", std::to_string(rc.count()) + "  " + rc.reason());
  row("frames", std::to_string(s.frames()));
  row("keyframes", std::to_string(s.keyframes()));
  row("segments", std::to_string(s.segments()));
  row("gaussians", std::to_string(s.gaussians()));
  row("loop closures", std::to_string(s.loop_closures()));
  if (s.has_tracking()) {
    const auto& t = s.tracking();
    row("tracking latency", "p50 " + printf_string("%.1f", t.latency_p50_ms()) + " / p90 " +
                                printf_string("%.1f", t.latency_p90_ms()) + " / p99 " +
                                printf_string("%.1f", t.latency_p99_ms()) + " / max " +
                                printf_string("%.1f", t.latency_max_ms()) + " ms");
    row("tracking frames", std::to_string(t.frames()) + " poses, " +
                               std::to_string(t.frames_late()) + " late, " +
                               std::to_string(t.frames_dropped()) + " dropped, " +
                               std::to_string(t.resets()) + " resets");
    row("mapping shed", "max level " + std::to_string(t.shed_max_level()) + ", " +
                            std::to_string(t.optimizer_iterations_shed()) +
                            " optimizer iterations, " + std::to_string(t.keyframes_shed()) +
                            " keyframes");
    row("waited on mapper", printf_string("%.0f ms", t.waited_on_mapper_ms()) + " in " +
                                std::to_string(t.waits_on_mapper()) + " waits");
  }
  if (s.aligned_to_stored_map()) row("aligned", "to the stored map");
  row("sensor time", printf_string("%.2f s", r.duration_s()));
  row("processing time", printf_string("%.2f s", r.processing_s()));
  row("real-time factor", printf_string("%.3f", s.real_time_factor()));
  row("final PSNR", r.final_psnr_db() > 0 ? printf_string("%.2f dB", r.final_psnr_db())
                                          : std::string("- (no held-out views)"));
  for (const auto& e : s.errors())
    row("error", e);
  return out;
}

std::string format_map_list(const std::vector<v1::MapInfo>& maps) {
  if (maps.empty()) return "no maps\n";
  std::string out;
  char buf[512];
  std::snprintf(buf, sizeof buf, "%-24s %-20s %-19s %8s %10s %9s %8s  %s\n", "map", "name",
                "updated (UTC)", "sessions", "gaussians", "keyframes", "segments",
                "bounds min .. max [m]");
  out += buf;
  for (const auto& m : maps) {
    char bounds[160] = "-";  // a server that does not know them leaves them unset
    if (m.has_bounds_min() && m.has_bounds_max())
      std::snprintf(bounds, sizeof bounds, "(%.1f, %.1f, %.1f) .. (%.1f, %.1f, %.1f)",
                    m.bounds_min().x(), m.bounds_min().y(), m.bounds_min().z(), m.bounds_max().x(),
                    m.bounds_max().y(), m.bounds_max().z());
    std::snprintf(buf, sizeof buf, "%-24s %-20s %-19s %8u %10llu %9u %8u  %s\n", m.map_id().c_str(),
                  m.name().c_str(), utc_time(m.updated_ns()).c_str(), m.session_count(),
                  static_cast<unsigned long long>(m.gaussian_count()), m.keyframe_count(),
                  m.segment_count(), bounds);
    out += buf;
  }
  return out;
}

std::string summary_line(const std::string& session_id, const std::string& map_id,
                         const v1::SessionStatus& s) {
  return "session=" + session_id + " map=" + map_id + " frames=" + std::to_string(s.frames()) +
         " rejected=" + std::to_string(s.packets_rejected());
}

}  // namespace rmgs::client
