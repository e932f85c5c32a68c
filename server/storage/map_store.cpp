// MapStore: opening, maps, sessions and checkpoints (the writing half). Loading and
// exports: map_store_load.cpp.
#include "storage/map_store.hpp"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <tuple>

#include "core/error.hpp"
#include "storage/gaussian_blob.hpp"
#include "storage/map_store_rows.hpp"
#include "storage/sqlite_handle.hpp"
#include "storage/store_schema.hpp"

namespace rmgs::storage {

using detail::id_to_sql;
using detail::now_ns;

namespace {

void check_json(const std::string& text, const std::string& what) {
  if (!nlohmann::json::accept(text)) throw std::invalid_argument(what + " is not valid JSON");
}

void check_options(const MapStoreOptions& o) {
  if (o.jpeg_quality < 1 || o.jpeg_quality > 100)
    throw std::invalid_argument("MapStoreOptions: jpeg_quality " + std::to_string(o.jpeg_quality) +
                                " outside [1, 100]");
  if (o.zstd_level < 1 || o.zstd_level > 19)
    throw std::invalid_argument("MapStoreOptions: zstd_level " + std::to_string(o.zstd_level) +
                                " outside [1, 19]");
  if (o.busy_timeout_ms < 0)
    throw std::invalid_argument("MapStoreOptions: busy_timeout_ms must be >= 0");
}

// Everything checkable before a row is written; `map_degree` is the map's SH degree (-1:
// none yet). Returns the SH degree the map has after this checkpoint.
int validate_checkpoint(const CheckpointData& d, int map_degree, const std::string& where) {
  const auto fail = [&](const std::string& what) { throw std::invalid_argument(where + what); };
  int degree = map_degree;
  std::set<std::uint64_t> seen;
  for (const SegmentRecord& s : d.segments) {
    const std::string what = "segment " + std::to_string(s.id);
    id_to_sql(s.id, where + what);
    if (!seen.insert(s.id).second) fail(what + " appears twice");
    if (s.gaussians.sh_degree < 0 || s.gaussians.sh_degree > map::kMaxShDegree)
      fail(what + ": SH degree " + std::to_string(s.gaussians.sh_degree) + " outside 0..3");
    if (degree < 0) degree = s.gaussians.sh_degree;
    if (s.gaussians.sh_degree != degree)
      fail(what + ": SH degree " + std::to_string(s.gaussians.sh_degree) + ", the map's is " +
           std::to_string(degree));
    try {
      s.gaussians.check_consistent();
    } catch (const std::invalid_argument& e) {
      fail(what + ": " + e.what());
    }
    if (s.opened_by) id_to_sql(*s.opened_by, where + what + " opened_by");
    if (s.closed_by) id_to_sql(*s.closed_by, where + what + " closed_by");
    if (s.intrinsics) {
      const Pinhole& p = *s.intrinsics;
      if (!std::isfinite(p.fx) || !std::isfinite(p.fy) || !std::isfinite(p.cx) ||
          !std::isfinite(p.cy) || p.fx <= 0 || p.fy <= 0)
        fail(what + ": intrinsics need finite values and fx, fy > 0");
    }
  }
  seen.clear();
  for (const map::Keyframe& k : d.keyframes) {
    const std::string what = "keyframe " + std::to_string(k.id);
    id_to_sql(k.id, where + what);
    id_to_sql(k.frame_id, where + what + " frame_id");
    id_to_sql(k.segment_id, where + what + " segment_id");
    if (!seen.insert(k.id).second) fail(what + " appears twice");
    try {
      k.check_consistent();
    } catch (const std::invalid_argument& e) {
      fail(e.what());
    }
    if (!detail::pose_finite(k.T_world_imu) || !detail::pose_finite(k.T_world_camera))
      fail(what + ": pose is not finite");
  }
  std::set<std::tuple<std::uint64_t, std::uint64_t, int>> edges;
  for (const PoseGraphEdge& e : d.edges) {
    const std::string what = std::string(edge_kind_name(e.kind)) + " edge " +
                             std::to_string(e.from) + " -> " + std::to_string(e.to);
    id_to_sql(e.from, where + what);
    id_to_sql(e.to, where + what);
    if (e.kind != EdgeKind::kOdometry && e.kind != EdgeKind::kLoop) fail(what + ": bad kind");
    if (!edges.insert({e.from, e.to, static_cast<int>(e.kind)}).second)
      fail(what + " appears twice");
    if (!detail::pose_finite(e.T_from_to)) fail(what + ": transform is not finite");
    if (!e.information.allFinite()) fail(what + ": information matrix is not finite");
  }
  if (d.report_json) check_json(*d.report_json, where + "report");
  return degree;
}

}  // namespace

const char* edge_kind_name(EdgeKind k) {
  return k == EdgeKind::kLoop ? "loop" : "odometry";
}

MapStore::MapStore(const std::string& path, const MapStoreOptions& options)
    : path_(path), options_(options) {
  check_options(options_);
  db_ = std::make_unique<Database>(path);
  db_->exec("PRAGMA busy_timeout = " + std::to_string(options_.busy_timeout_ms));
  // Reading anything fails here for a file that is not a database at all.
  const std::string mode = db_->query_text("PRAGMA journal_mode = WAL");
  if (mode != "wal")
    throw core::InputError(path + ": cannot use WAL mode (journal_mode is '" + mode +
                           "'); the map store needs a file on a local file system");
  db_->exec(options_.synchronous_full ? "PRAGMA synchronous = FULL"
                                      : "PRAGMA synchronous = NORMAL");
  db_->exec("PRAGMA foreign_keys = ON");
  opened_schema_version_ = migrate(*db_, store_migrations());
  schema_version_ = read_schema_version(*db_);
}

std::unique_ptr<MapStore> MapStore::open_dir(const std::string& dir,
                                             const MapStoreOptions& options) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw core::InputError(dir + ": cannot create the data directory: " + ec.message());
  return std::make_unique<MapStore>((std::filesystem::path(dir) / kFileName).string(), options);
}

MapStore::~MapStore() = default;

std::string MapStore::create_map(const std::string& name) {
  if (name.empty()) throw std::invalid_argument("create_map: the name is empty");
  std::lock_guard<std::mutex> lock(mutex_);
  Transaction tx(*db_);
  const std::int64_t seq = db_->query_int("SELECT COALESCE(MAX(seq), 0) + 1 FROM maps");
  const std::string id = "map-" + std::to_string(seq);
  const std::int64_t now = now_ns();
  Statement s = db_->prepare(
      "INSERT INTO maps (id, seq, name, created_ns, updated_ns) VALUES (?, ?, ?, ?, ?)");
  s.bind(1, id).bind(2, seq).bind(3, name).bind(4, now).bind(5, now);
  s.run();
  tx.commit();
  return id;
}

namespace {

constexpr const char* kMapInfoSql =
    "SELECT m.id, m.name, m.created_ns, m.updated_ns, m.sh_degree, m.gaussian_count,"
    " (SELECT count(*) FROM segments x WHERE x.map_id = m.id),"
    " (SELECT count(*) FROM keyframes x WHERE x.map_id = m.id),"
    " (SELECT count(*) FROM sessions x WHERE x.map_id = m.id),"
    " (SELECT count(*) FROM edges x WHERE x.map_id = m.id),"
    " b.lo_x, b.lo_y, b.lo_z, b.hi_x, b.hi_y, b.hi_z"
    " FROM maps m LEFT JOIN (SELECT map_id, MIN(min_x) lo_x, MIN(min_y) lo_y, MIN(min_z) lo_z,"
    " MAX(max_x) hi_x, MAX(max_y) hi_y, MAX(max_z) hi_z FROM segments"
    " WHERE min_x IS NOT NULL GROUP BY map_id) b ON b.map_id = m.id";

MapInfo read_map_info(const Statement& s) {
  MapInfo m;
  m.id = s.column_text(0);
  m.name = s.column_text(1);
  m.created_ns = s.column_int(2);
  m.updated_ns = s.column_int(3);
  m.sh_degree = s.is_null(4) ? -1 : static_cast<int>(s.column_int(4));
  m.gaussians = static_cast<std::uint64_t>(s.column_int(5));
  m.segments = static_cast<std::uint64_t>(s.column_int(6));
  m.keyframes = static_cast<std::uint64_t>(s.column_int(7));
  m.sessions = static_cast<std::uint64_t>(s.column_int(8));
  m.edges = static_cast<std::uint64_t>(s.column_int(9));
  if (!s.is_null(10))
    m.bounds = Box{{s.column_double(10), s.column_double(11), s.column_double(12)},
                   {s.column_double(13), s.column_double(14), s.column_double(15)}};
  return m;
}

constexpr const char* kSessionSql =
    "SELECT id, map_id, created_ns, finished_ns, state, sensor_config_yaml, report_json,"
    " checkpoints, last_checkpoint_ns FROM sessions";

SessionInfo read_session(const Statement& s) {
  SessionInfo r;
  r.id = s.column_text(0);
  r.map_id = s.column_text(1);
  r.created_ns = s.column_int(2);
  r.finished_ns = s.is_null(3) ? 0 : s.column_int(3);
  r.finished = s.column_text(4) == "finished";
  r.sensor_config_yaml = s.column_text(5);
  r.report_json = s.column_text(6);
  r.checkpoints = static_cast<std::uint64_t>(s.column_int(7));
  r.last_checkpoint_ns = s.is_null(8) ? 0 : s.column_int(8);
  return r;
}

}  // namespace

MapInfo MapStore::map_info_locked(const std::string& map_id) {
  Statement s = db_->prepare(std::string(kMapInfoSql) + " WHERE m.id = ?");
  s.bind(1, map_id);
  if (!s.step()) throw NotFoundError("no map '" + map_id + "' in " + path_);
  return read_map_info(s);
}

std::vector<MapInfo> MapStore::list_maps() {
  std::lock_guard<std::mutex> lock(mutex_);
  Statement s = db_->prepare(std::string(kMapInfoSql) + " ORDER BY m.seq");
  std::vector<MapInfo> out;
  while (s.step())
    out.push_back(read_map_info(s));
  return out;
}

MapInfo MapStore::map_info(const std::string& map_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  return map_info_locked(map_id);
}

std::string MapStore::create_session(const std::string& map_id,
                                     const std::string& sensor_config_yaml) {
  std::lock_guard<std::mutex> lock(mutex_);
  Transaction tx(*db_);
  map_info_locked(map_id);  // NotFoundError
  const std::int64_t seq = db_->query_int("SELECT COALESCE(MAX(seq), 0) + 1 FROM sessions");
  const std::string id = "ses-" + std::to_string(seq);
  Statement s = db_->prepare(
      "INSERT INTO sessions (id, seq, map_id, created_ns, state, sensor_config_yaml)"
      " VALUES (?, ?, ?, ?, 'open', ?)");
  s.bind(1, id).bind(2, seq).bind(3, map_id).bind(4, now_ns()).bind(5, sensor_config_yaml);
  s.run();
  tx.commit();
  return id;
}

SessionInfo MapStore::session_info_locked(const std::string& session_id) {
  Statement s = db_->prepare(std::string(kSessionSql) + " WHERE id = ?");
  s.bind(1, session_id);
  if (!s.step()) throw NotFoundError("no session '" + session_id + "' in " + path_);
  return read_session(s);
}

SessionInfo MapStore::session_info(const std::string& session_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  return session_info_locked(session_id);
}

std::vector<SessionInfo> MapStore::list_sessions(const std::string& map_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  Transaction tx(*db_, false);
  map_info_locked(map_id);
  Statement s = db_->prepare(std::string(kSessionSql) + " WHERE map_id = ? ORDER BY seq");
  s.bind(1, map_id);
  std::vector<SessionInfo> out;
  while (s.step())
    out.push_back(read_session(s));
  tx.commit();
  return out;
}

void MapStore::checkpoint(const std::string& session_id, const CheckpointData& data) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string where = "checkpoint of " + session_id + ": ";
  Transaction tx(*db_);
  const SessionInfo ses = session_info_locked(session_id);
  if (ses.finished) throw std::invalid_argument(where + "the session is finished");
  const MapInfo info = map_info_locked(ses.map_id);
  const int degree = validate_checkpoint(data, info.sh_degree, where);
  const std::int64_t now = now_ns();
  std::size_t rows = 0;
  const auto row_done = [&] {
    ++rows;
    if (options_.on_checkpoint_row) options_.on_checkpoint_row(rows);
  };

  Statement seg = db_->prepare(
      "INSERT OR REPLACE INTO segments (map_id, segment_id, session_id, updated_ns, sh_degree,"
      " gaussian_count, gaussians, opened_by, closed_by, fx, fy, cx, cy,"
      " min_x, min_y, min_z, max_x, max_y, max_z)"
      " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  for (const SegmentRecord& r : data.segments) {
    std::vector<std::uint8_t> blob;
    try {
      blob = encode_gaussian_blob(r.gaussians, options_.zstd_level);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + "segment " + std::to_string(r.id) + ": " + e.what());
    }
    seg.reset();
    seg.bind(1, ses.map_id).bind(2, static_cast<std::int64_t>(r.id)).bind(3, session_id);
    seg.bind(4, now).bind(5, static_cast<std::int64_t>(r.gaussians.sh_degree));
    seg.bind(6, static_cast<std::int64_t>(r.gaussians.size())).bind_blob(7, blob);
    if (r.opened_by) seg.bind(8, static_cast<std::int64_t>(*r.opened_by));
    if (r.closed_by) seg.bind(9, static_cast<std::int64_t>(*r.closed_by));
    if (r.intrinsics) {
      seg.bind(10, r.intrinsics->fx).bind(11, r.intrinsics->fy);
      seg.bind(12, r.intrinsics->cx).bind(13, r.intrinsics->cy);
    }
    if (const std::optional<Box> b = segment_bounds(r.gaussians)) {
      for (int a = 0; a < 3; ++a) {
        seg.bind(14 + a, b->min[a]);
        seg.bind(17 + a, b->max[a]);
      }
    }
    seg.run();
    row_done();
  }

  Statement kf = db_->prepare(
      "INSERT OR REPLACE INTO keyframes (map_id, keyframe_id, session_id, frame_id, segment_id,"
      " stamp_ns, imu_tx, imu_ty, imu_tz, imu_qw, imu_qx, imu_qy, imu_qz,"
      " cam_tx, cam_ty, cam_tz, cam_qw, cam_qx, cam_qy, cam_qz,"
      " held_out, is_loopframe, width, height, image_format, image, depth)"
      " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  for (const map::Keyframe& k : data.keyframes) {
    const std::vector<std::uint8_t> image =
        encode_rgb_image(k.rgb, k.width, k.height, options_.image_codec, options_.jpeg_quality);
    kf.reset();
    kf.bind(1, ses.map_id).bind(2, static_cast<std::int64_t>(k.id)).bind(3, session_id);
    kf.bind(4, static_cast<std::int64_t>(k.frame_id));
    kf.bind(5, static_cast<std::int64_t>(k.segment_id)).bind(6, k.stamp);
    detail::bind_pose(kf, 7, k.T_world_imu);
    detail::bind_pose(kf, 14, k.T_world_camera);
    kf.bind(21, static_cast<std::int64_t>(k.held_out));
    kf.bind(22, static_cast<std::int64_t>(k.is_loopframe));
    kf.bind(23, static_cast<std::int64_t>(k.width)).bind(24, static_cast<std::int64_t>(k.height));
    kf.bind(25, image_codec_name(options_.image_codec)).bind_blob(26, image);
    if (k.has_depth()) kf.bind_blob(27, encode_depth(k.depth, options_.zstd_level));
    kf.run();
    row_done();
  }

  Statement edge = db_->prepare(
      "INSERT OR REPLACE INTO edges (map_id, from_id, to_id, kind, session_id,"
      " tx, ty, tz, qw, qx, qy, qz, information) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  for (const PoseGraphEdge& e : data.edges) {
    edge.reset();
    edge.bind(1, ses.map_id).bind(2, static_cast<std::int64_t>(e.from));
    edge.bind(3, static_cast<std::int64_t>(e.to)).bind(4, edge_kind_name(e.kind));
    edge.bind(5, session_id);
    detail::bind_pose(edge, 6, e.T_from_to);
    // Row-major 36 float64 (Eigen is column-major: write the transpose's storage).
    const core::Mat6 rm = e.information.transpose();
    edge.bind_blob(13, rm.data(), sizeof(double) * 36);
    edge.run();
    row_done();
  }

  Statement up = db_->prepare(
      "UPDATE sessions SET checkpoints = checkpoints + 1, last_checkpoint_ns = ?,"
      " report_json = COALESCE(?, report_json) WHERE id = ?");
  up.bind(1, now);
  if (data.report_json) up.bind(2, *data.report_json);
  up.bind(3, session_id);
  up.run();

  Statement m = db_->prepare(
      "UPDATE maps SET updated_ns = ?, sh_degree = ?,"
      " gaussian_count = (SELECT COALESCE(SUM(gaussian_count), 0) FROM segments WHERE map_id = ?)"
      " WHERE id = ?");
  m.bind(1, now);
  if (degree >= 0) m.bind(2, static_cast<std::int64_t>(degree));
  m.bind(3, ses.map_id).bind(4, ses.map_id);
  m.run();
  tx.commit();
}

void MapStore::finish_session(const std::string& session_id, const std::string& report_json) {
  const std::string where = "finish_session " + session_id + ": ";
  if (!report_json.empty()) check_json(report_json, where + "report");
  std::lock_guard<std::mutex> lock(mutex_);
  Transaction tx(*db_);
  const SessionInfo ses = session_info_locked(session_id);
  if (ses.finished) throw std::invalid_argument(where + "the session is already finished");
  Statement s = db_->prepare(
      "UPDATE sessions SET state = 'finished', finished_ns = ?,"
      " report_json = COALESCE(?, report_json) WHERE id = ?");
  s.bind(1, now_ns());
  if (!report_json.empty()) s.bind(2, report_json);
  s.bind(3, session_id);
  s.run();
  Statement m = db_->prepare("UPDATE maps SET updated_ns = ? WHERE id = ?");
  m.bind(1, now_ns()).bind(2, ses.map_id);
  m.run();
  tx.commit();
}

}  // namespace rmgs::storage
