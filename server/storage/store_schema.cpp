#include "storage/store_schema.hpp"

#include <chrono>
#include <stdexcept>

#include "core/error.hpp"

namespace rmgs::storage {
namespace {

// Version 1: the initial schema. Ids: maps "map-<seq>", sessions "ses-<seq>" (seq counts
// from 1 per table and is never reused; nothing is deleted). Poses are 7 REAL columns each,
// t (metres) then the quaternion w x y z (DESIGN.md §4). Times are int64 ns since the epoch.
constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE maps (
  id             TEXT PRIMARY KEY,
  seq            INTEGER NOT NULL UNIQUE,
  name           TEXT NOT NULL,
  created_ns     INTEGER NOT NULL,
  updated_ns     INTEGER NOT NULL,
  sh_degree      INTEGER CHECK (sh_degree BETWEEN 0 AND 3),  -- NULL until a segment is stored
  gaussian_count INTEGER NOT NULL DEFAULT 0
);
CREATE TABLE sessions (
  id                 TEXT PRIMARY KEY,
  seq                INTEGER NOT NULL UNIQUE,
  map_id             TEXT NOT NULL REFERENCES maps(id),
  created_ns         INTEGER NOT NULL,
  finished_ns        INTEGER,
  state              TEXT NOT NULL CHECK (state IN ('open', 'finished')),
  sensor_config_yaml TEXT NOT NULL DEFAULT '',
  report_json        TEXT,
  checkpoints        INTEGER NOT NULL DEFAULT 0,
  last_checkpoint_ns INTEGER
);
CREATE INDEX sessions_by_map ON sessions(map_id);
CREATE TABLE segments (
  map_id         TEXT NOT NULL REFERENCES maps(id),
  segment_id     INTEGER NOT NULL,
  session_id     TEXT NOT NULL REFERENCES sessions(id),  -- the session that wrote it last
  updated_ns     INTEGER NOT NULL,
  sh_degree      INTEGER NOT NULL,
  gaussian_count INTEGER NOT NULL,
  gaussians      BLOB NOT NULL,                           -- gaussian_blob.hpp format
  opened_by      INTEGER,
  closed_by      INTEGER,
  fx REAL, fy REAL, cx REAL, cy REAL,                     -- pinhole of its keyframe images
  PRIMARY KEY (map_id, segment_id)
);
CREATE TABLE keyframes (
  map_id       TEXT NOT NULL REFERENCES maps(id),
  keyframe_id  INTEGER NOT NULL,
  session_id   TEXT NOT NULL REFERENCES sessions(id),
  frame_id     INTEGER NOT NULL,
  segment_id   INTEGER NOT NULL,
  stamp_ns     INTEGER NOT NULL,
  imu_tx REAL NOT NULL, imu_ty REAL NOT NULL, imu_tz REAL NOT NULL,
  imu_qw REAL NOT NULL, imu_qx REAL NOT NULL, imu_qy REAL NOT NULL, imu_qz REAL NOT NULL,
  cam_tx REAL NOT NULL, cam_ty REAL NOT NULL, cam_tz REAL NOT NULL,
  cam_qw REAL NOT NULL, cam_qx REAL NOT NULL, cam_qy REAL NOT NULL, cam_qz REAL NOT NULL,
  held_out     INTEGER NOT NULL,
  is_loopframe INTEGER NOT NULL,
  width        INTEGER NOT NULL,
  height       INTEGER NOT NULL,
  image_format TEXT NOT NULL CHECK (image_format IN ('jpeg', 'png')),
  image        BLOB NOT NULL,                             -- RGB8 encoded as image_format
  depth        BLOB,                                      -- zstd float32 metres; NULL: none
  PRIMARY KEY (map_id, keyframe_id)
);
CREATE INDEX keyframes_by_stamp ON keyframes(map_id, stamp_ns);
CREATE TABLE edges (
  map_id      TEXT NOT NULL REFERENCES maps(id),
  from_id     INTEGER NOT NULL,
  to_id       INTEGER NOT NULL,
  kind        TEXT NOT NULL CHECK (kind IN ('odometry', 'loop')),
  session_id  TEXT NOT NULL REFERENCES sessions(id),
  tx REAL NOT NULL, ty REAL NOT NULL, tz REAL NOT NULL,
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  information BLOB NOT NULL,                              -- 36 float64, row-major
  PRIMARY KEY (map_id, from_id, to_id, kind)
);
)sql";

// Version 2: each segment's bounding box (segment_bounds.hpp: the means near the segment's
// median, so the sky shell does not swamp it), for MapInfo's bounds. NULL for segments
// written before: unknown until a session re-writes them.
constexpr const char* kSchemaV2 = R"sql(
ALTER TABLE segments ADD COLUMN min_x REAL;
ALTER TABLE segments ADD COLUMN min_y REAL;
ALTER TABLE segments ADD COLUMN min_z REAL;
ALTER TABLE segments ADD COLUMN max_x REAL;
ALTER TABLE segments ADD COLUMN max_y REAL;
ALTER TABLE segments ADD COLUMN max_z REAL;
)sql";

constexpr const char* kVersionTable = R"sql(
CREATE TABLE IF NOT EXISTS schema_version (
  version     INTEGER PRIMARY KEY,
  applied_ns  INTEGER NOT NULL,
  description TEXT NOT NULL
);
)sql";

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

const std::vector<Migration>& store_migrations() {
  static const std::vector<Migration> kMigrations = {
      {1, "initial schema: maps, sessions, segments, keyframes, edges", kSchemaV1},
      {2, "segment bounding boxes", kSchemaV2},
  };
  return kMigrations;
}

int store_schema_version() {
  return store_migrations().back().version;
}

int read_schema_version(Database& db) {
  if (!db.table_exists("schema_version")) {
    if (db.query_int("SELECT count(*) FROM sqlite_master") == 0) return 0;
    throw core::InputError(db.path() +
                           ": not an RMGS map store (it has tables but no schema_version)");
  }
  return static_cast<int>(db.query_int("SELECT COALESCE(MAX(version), 0) FROM schema_version"));
}

int migrate(Database& db, const std::vector<Migration>& migrations) {
  for (std::size_t i = 0; i < migrations.size(); ++i)
    if (migrations[i].version != static_cast<int>(i) + 1)
      throw std::logic_error("store migrations must be numbered 1, 2, 3, ... in order");
  const int target = static_cast<int>(migrations.size());
  int before = 0;
  {
    // Read and create the version table under the write lock, so two processes opening a
    // fresh file do not both run migration 1.
    Transaction tx(db);
    before = read_schema_version(db);
    if (before > target)
      throw core::InputError(db.path() + ": the map store has schema version " +
                             std::to_string(before) + ", this build supports up to version " +
                             std::to_string(target) + " (it was written by a newer RMGS)");
    db.exec(kVersionTable);
    tx.commit();
  }
  for (const Migration& m : migrations) {
    if (m.version <= before) continue;
    Transaction tx(db);
    if (read_schema_version(db) >= m.version) continue;  // another process got here first
    db.exec(m.sql);
    Statement s = db.prepare(
        "INSERT INTO schema_version (version, applied_ns, description) VALUES (?, ?, ?)");
    s.bind(1, static_cast<std::int64_t>(m.version)).bind(2, now_ns()).bind(3, m.description);
    s.run();
    tx.commit();
  }
  return before;
}

}  // namespace rmgs::storage
