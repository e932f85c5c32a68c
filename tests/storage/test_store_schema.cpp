// Schema versioning of the map store (store_schema.hpp): a fresh file gets the current
// version, an older file is migrated in order (a simulated version 2), a failing migration
// rolls back to the version before, a newer file and a foreign database are refused.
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

// This build's migrations plus a version 2 that adds a column and fills it.
std::vector<Migration> with_v2() {
  std::vector<Migration> m = store_migrations();
  m.push_back({2, "test: maps.note",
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
  EXPECT_EQ(store_schema_version(), 1);
  Database db(db_path());
  EXPECT_EQ(db.query_text("PRAGMA journal_mode"), "wal");
  for (const char* t : {"maps", "sessions", "segments", "keyframes", "edges", "schema_version"})
    EXPECT_TRUE(db.table_exists(t)) << t;
}

TEST_F(StoreSchema, ReopenDoesNotMigrateAgain) {
  { MapStore s(db_path()); }
  MapStore s(db_path());
  EXPECT_EQ(s.opened_schema_version(), 1);
  Database db(db_path());
  EXPECT_EQ(db.query_int("SELECT count(*) FROM schema_version"), 1);
}

TEST_F(StoreSchema, VersionZeroIsMigratedStepByStep) {
  Database db(db_path());
  EXPECT_EQ(read_schema_version(db), 0);
  EXPECT_EQ(migrate(db, with_v2()), 0);
  EXPECT_EQ(read_schema_version(db), 2);
  EXPECT_EQ(db.query_int("SELECT count(*) FROM schema_version"), 2);
  EXPECT_EQ(db.query_text("SELECT description FROM schema_version WHERE version = 2"),
            "test: maps.note");
}

TEST_F(StoreSchema, VersionOneStoreIsUpgradedKeepingItsData) {
  std::string map_id;
  {
    MapStore s(db_path());  // this build: version 1
    map_id = s.create_map("campus");
    const std::string ses = s.create_session(map_id, "imu: {}");
    storage::CheckpointData d;
    d.segments.push_back(make_segment(0, 1, 50, 3));
    d.keyframes.push_back(make_keyframe(0, 0));
    s.checkpoint(ses, d);
  }
  {
    Database db(db_path());
    EXPECT_EQ(migrate(db, with_v2()), 1);
    EXPECT_EQ(read_schema_version(db), 2);
    EXPECT_EQ(db.query_text("SELECT note FROM maps"), "migrated campus");
    EXPECT_EQ(db.query_int("SELECT gaussian_count FROM segments"), 50);
    EXPECT_EQ(migrate(db, with_v2()), 2);  // nothing left to do
  }
  // This build (version 1) now refuses the file, naming both versions.
  const std::string err = error_of([&] { MapStore s(db_path()); });
  EXPECT_NE(err.find("schema version 2, this build supports up to version 1"), std::string::npos)
      << err;
  EXPECT_NE(err.find(db_path()), std::string::npos) << err;
}

TEST_F(StoreSchema, FailingMigrationRollsBackToThePreviousVersion) {
  { MapStore s(db_path()); }
  std::vector<Migration> m = store_migrations();
  m.push_back({2, "broken", "ALTER TABLE maps ADD COLUMN extra INTEGER; SELECT * FROM nowhere;"});
  Database db(db_path());
  EXPECT_THROW(migrate(db, m), SqliteError);
  EXPECT_EQ(read_schema_version(db), 1);
  // The ALTER of the failed migration is gone with it.
  EXPECT_NE(error_of([&] { db.exec("SELECT extra FROM maps"); }).find("no such column"),
            std::string::npos);
  MapStore s(db_path());  // still a valid version-1 store
  EXPECT_EQ(s.schema_version(), 1);
}

TEST_F(StoreSchema, NewerSchemaIsRefused) {
  { MapStore s(db_path()); }
  {
    Database db(db_path());
    db.exec("INSERT INTO schema_version VALUES (7, 0, 'from the future')");
  }
  const std::string err = error_of([&] { MapStore s(db_path()); });
  EXPECT_NE(err.find("schema version 7, this build supports up to version 1"), std::string::npos)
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
  m.push_back({3, "skips 2", "SELECT 1"});
  EXPECT_THROW(migrate(db, m), std::logic_error);
}

}  // namespace
