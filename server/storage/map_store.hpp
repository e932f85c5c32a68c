// storage::MapStore: the embedded map store, one SQLite file (DESIGN.md §6).
//
// File: `DIR/rmgs.db` (open_dir) or any path, in WAL mode (readers never block the writer),
// synchronous=NORMAL (a crash of the process loses nothing committed; a power loss may lose
// the last transactions but never corrupts the file; `synchronous_full` makes every commit
// durable), foreign keys on, a busy timeout for other processes. The schema is versioned
// (store_schema.hpp): an older file is migrated at open, a newer one is refused.
//
// Contents: maps, sessions (a run of the SLAM pipeline that extends one map), segments with
// their Gaussians (gaussian_blob.hpp, zstd), keyframes (pose, JPEG or PNG image, zstd float32
// depth), pose-graph edges, and each session's report (JSON text). Nothing is ever deleted.
//
// Ids: maps are "map-1", "map-2", ...; sessions "ses-1", "ses-2", ... (a per-store counter,
// never reused). Segment and keyframe ids are the pipeline's own (map::Segment::id,
// map::Keyframe::id), unique per MAP: a session that extends a stored map continues from
// StoredMap::next_segment_id / next_keyframe_id. Ids must fit int64 (SQLite's integer).
//
// Checkpoints: checkpoint() writes a batch of segments, keyframes and edges (each upserted:
// a segment re-written after optimization or a loop correction replaces the stored one) and
// optionally the report, all in ONE transaction: after a crash the store holds exactly the
// checkpoints that returned. The caller decides how often (checkpoint_buffer.hpp: every N
// segments).
//
// Units and frames (DESIGN.md §4): times int64 ns since the Unix epoch; Gaussians in the
// world frame W, pre-activation (map/gaussians.hpp); keyframe poses T_world_imu and
// T_world_camera; quaternions stored w, x, y, z.
//
// Errors: bad input to a call is std::invalid_argument naming what (NotFoundError, a
// subclass, for an unknown map or session id), thrown before anything is written; a
// damaged stored blob is core::InputError naming map, segment or keyframe, and the problem;
// SQLite failures (disk full, locked beyond the busy timeout) are SqliteError. A failed
// checkpoint rolls back completely; what was committed before stays.
//
// Thread-safety: every method may be called from any thread; calls are serialized by an
// internal mutex (one SQLite connection). Several processes may open the same file; SQLite
// lets one write at a time (others wait up to busy_timeout_ms, then SqliteError).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/se3.hpp"
#include "core/time.hpp"
#include "map/gaussians.hpp"
#include "map/keyframe.hpp"
#include "map/segment.hpp"
#include "storage/keyframe_codec.hpp"
#include "storage/segment_bounds.hpp"

namespace rmgs::storage {

class Database;

// An unknown map or session id (NOT_FOUND at the gRPC edge).
class NotFoundError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Pinhole intrinsics of a segment's keyframe images (undistorted, pixels).
struct Pinhole {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

// A segment as stored: its id, its Gaussians and what a new session needs to train on it.
struct SegmentRecord {
  std::uint64_t id = 0;
  map::Gaussians gaussians;                // world frame; the map's SH degree
  std::optional<std::uint64_t> opened_by;  // loopframe keyframe ids (map::Segment)
  std::optional<std::uint64_t> closed_by;
  std::optional<Pinhole> intrinsics;  // of its keyframes' images; fx, fy > 0
};

enum class EdgeKind { kOdometry, kLoop };
const char* edge_kind_name(EdgeKind k);  // "odometry" / "loop"

// A pose-graph edge between two nodes numbered as the loop closer numbers them (the store
// does not interpret the ids). Upserted by (from, to, kind).
struct PoseGraphEdge {
  std::uint64_t from = 0, to = 0;
  EdgeKind kind = EdgeKind::kOdometry;
  core::SE3 T_from_to;  // measured pose of `to` in `from`'s frame
  // Inverse covariance of the residual ξ = [ρ; φ] (se3.hpp order: metres, radians).
  core::Mat6 information = core::Mat6::Identity();
};

// One checkpoint's content (all optional; an empty checkpoint only counts).
struct CheckpointData {
  std::vector<SegmentRecord> segments;     // upserted by (map, id)
  std::vector<map::Keyframe> keyframes;    // upserted by (map, id); image and depth stored
  std::vector<PoseGraphEdge> edges;        // upserted by (map, from, to, kind)
  std::optional<std::string> report_json;  // replaces the session's report; valid JSON
};

struct MapInfo {
  std::string id, name;
  core::TimeNs created_ns = 0, updated_ns = 0;
  int sh_degree = -1;  // -1 until a segment is stored
  std::uint64_t gaussians = 0, segments = 0, keyframes = 0, sessions = 0, edges = 0;
  // The box of its segments' boxes (segment_bounds.hpp; the sky shell left out); nullopt
  // while no segment with a known box is stored (segments of schema version 1 files have
  // none until re-written).
  std::optional<Box> bounds;
};

struct SessionInfo {
  std::string id, map_id;
  core::TimeNs created_ns = 0;
  core::TimeNs finished_ns = 0;  // 0 while open
  bool finished = false;         // an open session may also be one whose process died
  std::string sensor_config_yaml;
  std::string report_json;  // "" when none
  std::uint64_t checkpoints = 0;
  core::TimeNs last_checkpoint_ns = 0;  // 0 when none
};

struct SegmentInfo {
  std::uint64_t id = 0;
  std::string session_id;  // the session that wrote it last
  core::TimeNs updated_ns = 0;
  std::size_t gaussian_offset = 0;  // its range in StoredMap::gaussians
  std::size_t gaussian_count = 0;
  std::optional<std::uint64_t> opened_by, closed_by;
  std::optional<Pinhole> intrinsics;
};

struct LoadOptions {
  bool images = true;  // false: keyframes come without rgb (width, height kept)
  bool depth = true;   // false: keyframes come without depth
  // false: the first damaged blob throws core::InputError. true: damaged segments and
  // keyframes are left out and described in StoredMap::problems.
  bool skip_corrupt = false;
};

struct StoredMap {
  MapInfo info;
  map::Gaussians gaussians;                     // all segments, in segment id order
  std::vector<std::uint64_t> gaussian_segment;  // segment id of each Gaussian
  std::vector<SegmentInfo> segments;            // segment id order
  std::vector<map::Keyframe> keyframes;         // keyframe id order
  std::vector<PoseGraphEdge> edges;             // (from, to, kind) order
  std::uint64_t next_segment_id = 0;            // 1 + the largest stored id (0: none)
  std::uint64_t next_keyframe_id = 0;
  std::vector<std::string> problems;  // skip_corrupt: what was left out, and why
};

// The map::Segment of each stored segment (in StoredMap::segments order), rebuilt from the
// keyframes' segment ids: training keyframes and held-out ones in id order, opened_by as
// stored (else the first training keyframe), closed_by as stored. Not checked: call
// check_consistent() where the segment must be well-formed. Keyframes whose segment was not
// loaded are ignored.
std::vector<map::Segment> segment_structures(const StoredMap& m);

struct MapStoreOptions {
  ImageCodec image_codec = ImageCodec::kJpeg;  // lossy, 4:2:0; PNG: lossless, larger
  int jpeg_quality = 95;                       // [1, 100]
  int zstd_level = kDefaultZstdLevel;          // Gaussians and depth
  int busy_timeout_ms = 5000;                  // waiting for another process's write lock
  bool synchronous_full = false;               // every commit durable against power loss
  // Diagnostics and tests: called inside the checkpoint transaction after each row is
  // written (argument: rows written so far in this checkpoint). It must not call the store;
  // an exception from it rolls the checkpoint back and propagates.
  std::function<void(std::size_t)> on_checkpoint_row;
};

class MapStore {
 public:
  static constexpr const char* kFileName = "rmgs.db";

  // Opens or creates the store at `path` and migrates it to this build's schema. Throws
  // std::invalid_argument for bad options, core::InputError when the file is not a map store
  // or has a newer schema (naming both versions), SqliteError when it cannot be opened.
  explicit MapStore(const std::string& path, const MapStoreOptions& options = {});
  // The store `dir`/rmgs.db, creating `dir` when missing.
  static std::unique_ptr<MapStore> open_dir(const std::string& dir,
                                            const MapStoreOptions& options = {});
  ~MapStore();
  MapStore(const MapStore&) = delete;
  MapStore& operator=(const MapStore&) = delete;

  const std::string& path() const { return path_; }
  int schema_version() const { return schema_version_; }
  // The schema version the file had before this open migrated it (0: it was created now).
  int opened_schema_version() const { return opened_schema_version_; }

  // A new, empty map; `name` is free text (not unique), non-empty.
  std::string create_map(const std::string& name);
  std::vector<MapInfo> list_maps();  // by creation
  MapInfo map_info(const std::string& map_id);

  // A new open session extending `map_id`; the sensor config is stored verbatim.
  std::string create_session(const std::string& map_id, const std::string& sensor_config_yaml = "");
  SessionInfo session_info(const std::string& session_id);
  std::vector<SessionInfo> list_sessions(const std::string& map_id);  // by creation

  // Writes `data` into the session's map in one transaction (see the top of this file).
  // Throws NotFoundError for an unknown session, std::invalid_argument (nothing written)
  // for a finished session, duplicate ids within `data`, ids over int64, inconsistent
  // Gaussians or keyframes (their check_consistent), non-finite values or poses, a segment
  // whose SH degree differs from the map's, bad intrinsics, or a report that is not JSON.
  void checkpoint(const std::string& session_id, const CheckpointData& data);
  // Marks the session finished with its report (valid JSON or ""; "" keeps the stored one).
  // Throws as checkpoint() for an unknown or already finished session or a bad report.
  void finish_session(const std::string& session_id, const std::string& report_json = "");

  // Everything stored for `map_id`, read in one transaction (a consistent snapshot).
  StoredMap load_map(const std::string& map_id, const LoadOptions& options = {});
  // INRIA 3DGS PLY of all the map's Gaussians (gaussian_ply.hpp); returns the count.
  std::size_t export_ply(const std::string& map_id, const std::string& path);
  // TUM trajectory of the keyframes' T_world_imu in stamp order (held-out ones included);
  // returns the number of poses. std::invalid_argument when two keyframes share a stamp.
  std::size_t export_tum(const std::string& map_id, const std::string& path);

 private:
  StoredMap load_locked(const std::string& map_id, const LoadOptions& options);
  MapInfo map_info_locked(const std::string& map_id);
  SessionInfo session_info_locked(const std::string& session_id);

  std::string path_;
  MapStoreOptions options_;
  int schema_version_ = 0, opened_schema_version_ = 0;
  std::mutex mutex_;
  std::unique_ptr<Database> db_;
};

}  // namespace rmgs::storage
