// The map store's schema (DESIGN.md §6): its tables, the schema version table and the
// migrations that bring an older database up to date.
//
// Version 0 is an empty database. Migration v turns version v - 1 into version v; each runs
// in its own transaction together with the row that records it in `schema_version`, so a
// crash during an upgrade leaves the previous version intact. To change the schema, append
// a migration (version 2 = one more entry in migrations() whose SQL alters version 1) and
// never edit one that has shipped. SQLite cannot toggle foreign keys inside a transaction:
// a migration that rebuilds a referenced table must keep the ids it references.
#pragma once

#include <string>
#include <vector>

#include "storage/sqlite_handle.hpp"

namespace rmgs::storage {

struct Migration {
  int version = 0;          // the version it produces: 1, 2, ...
  std::string description;  // recorded in schema_version
  std::string sql;          // one or more statements
};

// This build's migrations, versions 1..kStoreSchemaVersion in order.
const std::vector<Migration>& store_migrations();
// The version this build writes (the last migration's).
int store_schema_version();

// The database's version: 0 for an empty database (no tables at all), else the highest
// version recorded in schema_version. Throws core::InputError naming the file when the
// database has tables but no schema_version (not a map store).
int read_schema_version(Database& db);

// Brings `db` to the last version of `migrations` (versions must be 1, 2, 3, ... in order,
// else std::logic_error), applying in order every migration newer than the database, each
// in one transaction. Returns the version the database had before. Throws core::InputError
// naming the file and both versions when the database is newer than the last migration (a
// newer RMGS wrote it), and SqliteError (that migration rolled back, earlier ones kept) when
// a migration's SQL fails.
int migrate(Database& db, const std::vector<Migration>& migrations);

}  // namespace rmgs::storage
