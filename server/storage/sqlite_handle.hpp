// RAII wrappers for SQLite: a connection, prepared statements and transactions. Every
// failing call throws SqliteError with the SQLite error text, the extended result code and
// what was being done (the SQL, or the file). sqlite3.h stays out of this header.
//
// Ownership: a Database owns its sqlite3 connection; a Statement owns its sqlite3_stmt and
// must not outlive the Database it came from. Neither is thread-safe: one thread at a time
// per connection (MapStore serializes its calls with a mutex).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

struct sqlite3;
struct sqlite3_stmt;

namespace rmgs::storage {

class SqliteError : public std::runtime_error {
 public:
  SqliteError(const std::string& what, int code) : std::runtime_error(what), code_(code) {}
  // The extended SQLite result code (SQLITE_BUSY = 5, SQLITE_CORRUPT = 11, ...).
  int code() const { return code_; }

 private:
  int code_;
};

class Statement {
 public:
  Statement() = default;
  Statement(sqlite3* db, std::string_view sql);
  ~Statement();
  Statement(Statement&& o) noexcept;
  Statement& operator=(Statement&& o) noexcept;
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // Parameters are 1-based, as in SQLite. Text and blobs are copied (SQLITE_TRANSIENT).
  Statement& bind(int i, std::int64_t v);
  Statement& bind(int i, double v);
  Statement& bind(int i, std::string_view text);
  Statement& bind(int i, const char* text) { return bind(i, std::string_view(text)); }
  Statement& bind_blob(int i, const void* data, std::size_t bytes);
  Statement& bind_blob(int i, const std::vector<std::uint8_t>& b) {
    return bind_blob(i, b.data(), b.size());
  }
  Statement& bind_null(int i);

  // Steps once: true when a row is available, false when done. Throws on error.
  bool step();
  // Steps to completion (for statements that return no rows).
  void run();
  // Back to before the first step, bindings cleared, ready for reuse.
  void reset();

  // Columns are 0-based, as in SQLite.
  bool is_null(int c) const;
  std::int64_t column_int(int c) const;
  double column_double(int c) const;
  std::string column_text(int c) const;  // "" for NULL
  std::vector<std::uint8_t> column_blob(int c) const;

  const std::string& sql() const { return sql_; }

 private:
  [[noreturn]] void fail(int rc, const std::string& doing) const;

  sqlite3* db_ = nullptr;
  sqlite3_stmt* stmt_ = nullptr;
  std::string sql_;
};

class Database {
 public:
  // Opens (creating when missing) the database file at `path`. Throws SqliteError naming
  // the path when it cannot be opened.
  explicit Database(const std::string& path);
  ~Database();
  Database(const Database&) = delete;
  Database& operator=(const Database&) = delete;

  // Runs one or more statements that return no rows of interest.
  void exec(std::string_view sql);
  Statement prepare(std::string_view sql) { return Statement(db_, sql); }
  // The single value of a one-row, one-column query (e.g. "PRAGMA journal_mode=WAL").
  std::string query_text(std::string_view sql);
  std::int64_t query_int(std::string_view sql);
  bool table_exists(const std::string& name);
  bool in_transaction() const;

  const std::string& path() const { return path_; }
  sqlite3* handle() { return db_; }

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
};

// A transaction that rolls back unless commit() is called. BEGIN IMMEDIATE by default: the
// write lock is taken at the start, so a concurrent writer fails (after the busy timeout) at
// BEGIN rather than halfway through.
class Transaction {
 public:
  explicit Transaction(Database& db, bool immediate = true);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit();

 private:
  Database& db_;
  bool done_ = false;
};

}  // namespace rmgs::storage
