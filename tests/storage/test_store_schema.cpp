// Schema versioning of the map store (store_schema.hpp): a fresh file gets the current
// version, an older file is migrated in order (a simulated next version, and the real
// version 1 → 2 upgrade), a failing migration rolls back to the version before, a newer
// file and a foreign database are refused.
#include <gtest/gtest.h>

#include <fstream>

#include "core/error.hpp"
#include "map_store_test_util.hpp"
#include "storage/sqlite_handle.hpp"
#include "storage/store_schema.hpp"

using namespace rmgs_store_test;
using rmgs::core::InputError;
using namespace rmgs::storage;

namespace {

using StoreSchema = TempDirTest;

const int kNow = store_schema_version();
const int kNext = kNow + 1;

// This build's migrations plus a next version that adds a column and fills it.
std::vector<Migration> with_next() {
  std::vector<Migration> m = store_migrations();
  m.push_back({kNext, "test: maps.note",
               "ALTER TABLE maps ADD COLUMN note TEXT NOT NULL DEFAULT '';"
               "UPDATE maps SET note = 'migrated ' || name;"});
  return m;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST_F(StoreSchema, FreshFileGetsTheCurrentVersion) {
  MapStore s(db_path());
  EXPECT_EQ(s.opened_schema_version(), 0);
  EXPECT_EQ(s.schema_version(), store_schema_version());
  EXPECT_EQ(store_schema_version(), 2);
  Database db(db_path());
  EXPECT_EQ(db.query_text("PRAGMA journal_mode"), "wal");
  for (const char* t : {"maps", "sessions", "segments", "keyframes", "edges", "schema_version"})
    EXPECT_TRUE(db.table_exists(t)) << t;
}

TEST_F(StoreSchema, ReopenDoesNotMigrateAgain) {
  { MapStore s(db_path()); }
  MapStore s(db_path());
  EXPECT_EQ(s.opened_schema_version(), kNow);
  Database db(db_path());
  EXPECT_EQ(db.query_int("SELECT count(*) FROM schema_version"), kNow);
}

TEST_F(StoreSchema, VersionZeroIsMigratedStepByStep) {
  Database db(db_path());
  EXPECT_EQ(read_schema_version(db), 0);
  EXPECT_EQ(migrate(db, with_next()), 0);
  EXPECT_EQ(read_schema_version(db), kNext);
  EXPECT_EQ(db.query_int("SELECT count(*) FROM schema_version"), kNext);
  EXPECT_EQ(db.query_text("SELECT description FROM schema_version WHERE version = " +
                          std::to_string(kNext)),
            "test: maps.note");
}

TEST_F(StoreSchema, CurrentStoreIsUpgradedByALaterBuildKeepingItsData) {
  std::string map_id;
  {
    MapStore s(db_path());  // this build's version
    map_id = s.create_map("campus");
    const std::string ses = s.create_session(map_id, "imu: {}");
    storage::CheckpointData d;
    d.segments.push_back(make_segment(0, 1, 50, 3));
    d.keyframes.push_back(make_keyframe(0, 0));
    s.checkpoint(ses, d);
  }
  {
    Database db(db_path());
    EXPECT_EQ(migrate(db, with_next()), kNow);
    EXPECT_EQ(read_schema_version(db), kNext);
    EXPECT_EQ(db.query_text("SELECT note FROM maps"), "migrated campus");
    EXPECT_EQ(db.query_int("SELECT gaussian_count FROM segments"), 50);
    EXPECT_EQ(migrate(db, with_next()), kNext);  // nothing left to do
  }
  // This build now refuses the file, naming both versions.
  const std::string err = error_of([&] { MapStore s(db_path()); });
  EXPECT_NE(err.find("schema version " + std::to_string(kNext) +
                     ", this build supports up to version " + std::to_string(kNow)),
            std::string::npos)
      << err;
  EXPECT_NE(err.find(db_path()), std::string::npos) << err;
}

TEST_F(StoreSchema, FailingMigrationRollsBackToThePreviousVersion) {
  { MapStore s(db_path()); }
  std::vector<Migration> m = store_migrations();
  m.push_back(
      {kNext, "broken", "ALTER TABLE maps ADD COLUMN extra INTEGER; SELECT * FROM nowhere;"});
  Database db(db_path());
  EXPECT_THROW(migrate(db, m), SqliteError);
  EXPECT_EQ(read_schema_version(db), kNow);
  // The ALTER of the failed migration is gone with it.
  EXPECT_NE(error_of([&] { db.exec("SELECT extra FROM maps"); }).find("no such column"),
            std::string::npos);
  MapStore s(db_path());  // still a valid store of this build's version
  EXPECT_EQ(s.schema_version(), kNow);
}

TEST_F(StoreSchema, NewerSchemaIsRefused) {
  { MapStore s(db_path()); }
  {
    Database db(db_path());
    db.exec("INSERT INTO schema_version VALUES (7, 0, 'from the future')");
  }
  const std::string err = error_of([&] { MapStore s(db_path()); });
  EXPECT_NE(err.find("schema version 7, this build supports up to version " + std::to_string(kNow)),
            std::string::npos)
      << err;
  EXPECT_THROW(MapStore s(db_path()), InputError);
}

TEST_F(StoreSchema, ForeignFilesAreRefused) {
  {
    Database db(path("other.db"));
    db.exec("CREATE TABLE t (x INTEGER)");
  }
  EXPECT_NE(error_of([&] { MapStore s(path("other.db")); }).find("not an RMGS map store"),
            std::string::npos);
  {
    std::ofstream f(path("text.db"));
    f << "this is not a database at all, just some text that is long enough to be a header";
  }
  EXPECT_THROW(MapStore s(path("text.db")), SqliteError);
}

TEST_F(StoreSchema, MigrationListMustBeNumberedInOrder) {
  Database db(db_path());
  std::vector<Migration> m = store_migrations();
  m.push_back({kNext + 1, "skips one", "SELECT 1"});
  EXPECT_THROW(migrate(db, m), std::logic_error);
}

}  // namespace

// A file written by a version-1 build: MapStore adds the bounds columns, the old segment has
// no box (bounds unknown), a segment written now has one and the map reports it.
TEST_F(StoreSchema, VersionOneFileGetsSegmentBounds) {
  {
    Database db(db_path());
    migrate(db, {store_migrations().front()});
    db.exec(
        "INSERT INTO maps (id, seq, name, created_ns, updated_ns, sh_degree, gaussian_count)"
        " VALUES ('map-1', 1, 'old', 1, 1, 1, 1)");
    db.exec(
        "INSERT INTO sessions (id, seq, map_id, created_ns, state)"
        " VALUES ('ses-1', 1, 'map-1', 1, 'open')");
    db.exec(
        "INSERT INTO segments (map_id, segment_id, session_id, updated_ns, sh_degree,"
        " gaussian_count, gaussians) VALUES ('map-1', 0, 'ses-1', 1, 1, 1, x'00')");
  }
  MapStore s(db_path());
  EXPECT_EQ(s.opened_schema_version(), 1);
  EXPECT_EQ(s.schema_version(), 2);
  EXPECT_FALSE(s.map_info("map-1").bounds.has_value());
  storage::CheckpointData d;
  d.segments.push_back(make_segment(1, 1, 50, 3));
  s.checkpoint("ses-1", d);
  const MapInfo info = s.map_info("map-1");
  ASSERT_TRUE(info.bounds.has_value());
  EXPECT_TRUE((info.bounds->min.array() <= info.bounds->max.array()).all());
}
