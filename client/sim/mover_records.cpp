#include "sim/mover_records.hpp"

#include <cinttypes>
#include <cstdio>

#include "sim/manifest_json.hpp"

namespace rmgs::sim {
namespace {

nlohmann::json part_json(const MoverPart& p) {
  nlohmann::json j;
  const Eigen::Vector3d c = p.center.cast<double>();
  if (p.kind == MoverPart::kBox) {
    j["shape"] = "box";
    j["center_m"] = vector_json(c);
    j["size_m"] = vector_json(2.0 * p.size.cast<double>());
  } else {
    j["shape"] = "vertical_cylinder";
    j["base_m"] = vector_json(c);
    j["radius_m"] = p.size.x();
    j["height_m"] = p.size.z();
  }
  j["albedo_rgb"] = vector_json(p.albedo.cast<double>());
  j["reflectivity"] = p.reflectivity;
  return j;
}

// First and last present time, and the mean speed over the present samples.
void presence(const Mover& m, double& first, double& last, double& speed) {
  first = -1;
  last = -1;
  double path = 0;
  for (std::size_t k = 0; k < m.samples.size(); ++k) {
    if (!m.samples[k].present) continue;
    const double t = m.start_s + static_cast<double>(k) * m.step_s;
    if (first < 0) first = t;
    last = t;
    if (k > 0 && m.samples[k - 1].present)
      path += (m.samples[k].position - m.samples[k - 1].position).norm();
  }
  speed = last > first ? path / (last - first) : 0;
}

}  // namespace

nlohmann::json movers_json(const std::vector<Mover>& movers) {
  nlohmann::json list = nlohmann::json::array();
  for (const Mover& m : movers) {
    double first = 0, last = 0, speed = 0;
    presence(m, first, last, speed);
    nlohmann::json parts = nlohmann::json::array();
    for (const MoverPart& p : m.parts)
      parts.push_back(part_json(p));
    list.push_back({{"id", m.id},
                    {"kind", m.kind},
                    {"parts", parts},
                    {"present_s", {first, last}},
                    {"mean_speed_mps", speed}});
  }
  nlohmann::json out = {
      {"movers", list},
      {"body_frame", "x forward (heading yaw about z), y left, z up; origin on the ground"}};
  // The generator writes the files only for a non-empty list (a footpath with only cars
  // asked for has none).
  if (!movers.empty()) {
    out["tracks"] = "mover_tracks.csv";
    out["per_scan"] = "movers.csv";
  }
  return out;
}

std::string mover_tracks_csv(const std::vector<Mover>& movers) {
  std::string out = "id,t_s,x,y,z,yaw_rad\n";
  char buf[160];
  for (const Mover& m : movers) {
    for (std::size_t k = 0; k < m.samples.size(); ++k) {
      const MoverSample& s = m.samples[k];
      if (!s.present) continue;
      std::snprintf(buf, sizeof buf, "%u,%.4f,%.4f,%.4f,%.4f,%.6f\n", m.id,
                    m.start_s + static_cast<double>(k) * m.step_s, s.position.x(), s.position.y(),
                    s.position.z(), s.yaw);
      out += buf;
    }
  }
  return out;
}

std::string mover_scans_header() {
  return "stamp_ns,returns,mover_returns,fraction\n";
}

std::string mover_scan_line(sensors::TimeNs stamp, std::size_t returns, std::size_t mover_returns) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%" PRId64 ",%zu,%zu,%.6f\n", stamp, returns, mover_returns,
                returns > 0 ? static_cast<double>(mover_returns) / returns : 0.0);
  return buf;
}

}  // namespace rmgs::sim
