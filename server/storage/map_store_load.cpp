// MapStore: loading a stored map and the PLY / TUM exports (the reading half).
#include <algorithm>
#include <cstring>

#include "core/error.hpp"
#include "storage/gaussian_blob.hpp"
#include "storage/gaussian_ply.hpp"
#include "storage/map_store.hpp"
#include "storage/map_store_rows.hpp"
#include "storage/sqlite_handle.hpp"
#include "storage/tum_trajectory.hpp"

namespace rmgs::storage {

using detail::id_from_sql;

namespace {

// Collects or throws a problem with one stored item.
struct Problems {
  const LoadOptions& options;
  std::vector<std::string>& list;
  void report(const std::string& what) {
    if (!options.skip_corrupt) throw core::InputError(what);
    list.push_back(what);
  }
};

void load_segments(Database& db, const std::string& map_id, StoredMap& out, Problems& problems) {
  Statement s = db.prepare(
      "SELECT segment_id, session_id, updated_ns, sh_degree, gaussian_count, gaussians,"
      " opened_by, closed_by, fx, fy, cx, cy FROM segments WHERE map_id = ? ORDER BY segment_id");
  s.bind(1, map_id);
  const int degree = std::max(out.info.sh_degree, 0);
  out.gaussians = map::Gaussians(degree);
  while (s.step()) {
    const std::string where = "map " + map_id + ", segment " + std::to_string(s.column_int(0));
    try {
      SegmentInfo seg;
      seg.id = id_from_sql(s.column_int(0), "id");
      out.next_segment_id = std::max(out.next_segment_id, seg.id + 1);
      seg.session_id = s.column_text(1);
      seg.updated_ns = s.column_int(2);
      const std::vector<std::uint8_t> blob = s.column_blob(5);
      map::Gaussians g = decode_gaussian_blob(blob);
      if (g.sh_degree != degree || s.column_int(3) != degree)
        throw core::InputError("SH degree " + std::to_string(g.sh_degree) + ", the map's is " +
                               std::to_string(degree));
      if (static_cast<std::int64_t>(g.size()) != s.column_int(4))
        throw core::InputError("the blob holds " + std::to_string(g.size()) +
                               " Gaussians, the row records " + std::to_string(s.column_int(4)));
      if (!s.is_null(6)) seg.opened_by = id_from_sql(s.column_int(6), "opened_by");
      if (!s.is_null(7)) seg.closed_by = id_from_sql(s.column_int(7), "closed_by");
      if (!s.is_null(8))
        seg.intrinsics = Pinhole{s.column_double(8), s.column_double(9), s.column_double(10),
                                 s.column_double(11)};
      seg.gaussian_offset = out.gaussians.size();
      seg.gaussian_count = g.size();
      out.gaussians.append(g);
      out.gaussian_segment.insert(out.gaussian_segment.end(), g.size(), seg.id);
      out.segments.push_back(std::move(seg));
    } catch (const core::InputError& e) {
      problems.report(where + ": " + e.what());
    }
  }
}

void load_keyframes(Database& db, const std::string& map_id, const LoadOptions& o, bool by_stamp,
                    StoredMap& out, Problems& problems) {
  std::string sql =
      "SELECT keyframe_id, frame_id, segment_id, stamp_ns, imu_tx, imu_ty, imu_tz, imu_qw,"
      " imu_qx, imu_qy, imu_qz, cam_tx, cam_ty, cam_tz, cam_qw, cam_qx, cam_qy, cam_qz,"
      " held_out, is_loopframe, width, height, image_format";
  sql += o.images ? ", image" : ", NULL";
  sql += o.depth ? ", depth" : ", NULL";
  sql += " FROM keyframes WHERE map_id = ?";
  sql += by_stamp ? " ORDER BY stamp_ns, keyframe_id" : " ORDER BY keyframe_id";
  Statement s = db.prepare(sql);
  s.bind(1, map_id);
  while (s.step()) {
    const std::string where = "map " + map_id + ", keyframe " + std::to_string(s.column_int(0));
    try {
      map::Keyframe k;
      k.id = id_from_sql(s.column_int(0), "id");
      out.next_keyframe_id = std::max(out.next_keyframe_id, k.id + 1);
      k.frame_id = id_from_sql(s.column_int(1), "frame_id");
      k.segment_id = id_from_sql(s.column_int(2), "segment_id");
      k.stamp = s.column_int(3);
      k.T_world_imu = detail::read_pose(s, 4, "T_world_imu");
      k.T_world_camera = detail::read_pose(s, 11, "T_world_camera");
      k.held_out = s.column_int(18) != 0;
      k.is_loopframe = s.column_int(19) != 0;
      const std::int64_t w = s.column_int(20), h = s.column_int(21);
      if (w <= 0 || h <= 0 || w > 65535 || h > 65535)
        throw core::InputError("bad image size " + std::to_string(w) + " x " + std::to_string(h));
      k.width = static_cast<int>(w);
      k.height = static_cast<int>(h);
      const ImageCodec codec = parse_image_codec(s.column_text(22));
      if (o.images) {
        try {
          k.rgb = decode_rgb_image(s.column_blob(23), k.width, k.height, codec);
        } catch (const core::InputError& e) {
          throw core::InputError(std::string("image: ") + e.what());
        }
      }
      if (o.depth && !s.is_null(24)) {
        try {
          k.depth = decode_depth(s.column_blob(24), k.pixels());
        } catch (const core::InputError& e) {
          throw core::InputError(std::string("depth: ") + e.what());
        }
      }
      if (k.held_out && k.is_loopframe)
        throw core::InputError("a held-out keyframe cannot be a loopframe");
      out.keyframes.push_back(std::move(k));
    } catch (const core::InputError& e) {
      problems.report(where + ": " + e.what());
    }
  }
}

void load_edges(Database& db, const std::string& map_id, StoredMap& out, Problems& problems) {
  Statement s = db.prepare(
      "SELECT from_id, to_id, kind, tx, ty, tz, qw, qx, qy, qz, information FROM edges"
      " WHERE map_id = ? ORDER BY from_id, to_id, kind");
  s.bind(1, map_id);
  while (s.step()) {
    const std::string where = "map " + map_id + ", " + s.column_text(2) + " edge " +
                              std::to_string(s.column_int(0)) + " -> " +
                              std::to_string(s.column_int(1));
    try {
      PoseGraphEdge e;
      e.from = id_from_sql(s.column_int(0), "from");
      e.to = id_from_sql(s.column_int(1), "to");
      const std::string kind = s.column_text(2);
      if (kind != "odometry" && kind != "loop") throw core::InputError("unknown kind " + kind);
      e.kind = kind == "loop" ? EdgeKind::kLoop : EdgeKind::kOdometry;
      e.T_from_to = detail::read_pose(s, 3, "transform");
      const std::vector<std::uint8_t> info = s.column_blob(10);
      if (info.size() != 36 * sizeof(double))
        throw core::InputError("information blob of " + std::to_string(info.size()) +
                               " bytes, expected 288");
      core::Mat6 rm;
      std::memcpy(rm.data(), info.data(), info.size());
      e.information = rm.transpose();
      if (!e.information.allFinite()) throw core::InputError("information is not finite");
      out.edges.push_back(e);
    } catch (const core::InputError& err) {
      problems.report(where + ": " + err.what());
    }
  }
}

}  // namespace

std::vector<map::Segment> segment_structures(const StoredMap& m) {
  std::vector<map::Segment> out;
  out.reserve(m.segments.size());
  for (const SegmentInfo& info : m.segments) {
    map::Segment seg;
    seg.id = info.id;
    for (const map::Keyframe& k : m.keyframes) {
      if (k.segment_id != info.id) continue;
      (k.held_out ? seg.held_out_keyframe_ids : seg.keyframe_ids).push_back(k.id);
    }
    seg.opened_by = info.opened_by             ? *info.opened_by
                    : seg.keyframe_ids.empty() ? 0
                                               : seg.keyframe_ids.front();
    seg.closed_by = info.closed_by;
    out.push_back(std::move(seg));
  }
  return out;
}

StoredMap MapStore::load_locked(const std::string& map_id, const LoadOptions& options) {
  StoredMap out;
  Problems problems{options, out.problems};
  Transaction tx(*db_, false);  // deferred: one read snapshot of the WAL
  out.info = map_info_locked(map_id);
  load_segments(*db_, map_id, out, problems);
  load_keyframes(*db_, map_id, options, false, out, problems);
  load_edges(*db_, map_id, out, problems);
  tx.commit();
  return out;
}

StoredMap MapStore::load_map(const std::string& map_id, const LoadOptions& options) {
  std::lock_guard<std::mutex> lock(mutex_);
  return load_locked(map_id, options);
}

std::size_t MapStore::export_ply(const std::string& map_id, const std::string& path) {
  StoredMap m;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const LoadOptions o;
    Problems problems{o, m.problems};
    Transaction tx(*db_, false);
    m.info = map_info_locked(map_id);
    load_segments(*db_, map_id, m, problems);
    tx.commit();
  }
  write_gaussian_ply(path, m.gaussians);
  return m.gaussians.size();
}

std::size_t MapStore::export_tum(const std::string& map_id, const std::string& path) {
  StoredMap m;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    LoadOptions o;
    o.images = o.depth = false;
    Problems problems{o, m.problems};
    Transaction tx(*db_, false);
    m.info = map_info_locked(map_id);
    load_keyframes(*db_, map_id, o, true, m, problems);
    tx.commit();
  }
  TumTrajectory traj;
  traj.reserve(m.keyframes.size());
  for (std::size_t i = 0; i < m.keyframes.size(); ++i) {
    const map::Keyframe& k = m.keyframes[i];
    if (i && k.stamp == m.keyframes[i - 1].stamp)
      throw std::invalid_argument(
          "export_tum " + map_id + ": keyframes " + std::to_string(m.keyframes[i - 1].id) +
          " and " + std::to_string(k.id) + " share the stamp " + std::to_string(k.stamp));
    traj.push_back({k.stamp, k.T_world_imu});
  }
  write_tum_trajectory(path, traj);
  return traj.size();
}

}  // namespace rmgs::storage
