#include "storage/sqlite_handle.hpp"

#include <sqlite3.h>

#include <utility>

namespace rmgs::storage {
namespace {

std::string message(sqlite3* db, int rc) {
  std::string m = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  return m + " (SQLite code " + std::to_string(rc) + ")";
}

std::string clip(std::string_view sql) {
  constexpr std::size_t kMax = 200;
  return sql.size() <= kMax ? std::string(sql) : std::string(sql.substr(0, kMax)) + "...";
}

}  // namespace

Statement::Statement(sqlite3* db, std::string_view sql) : db_(db), sql_(sql) {
  const int rc =
      sqlite3_prepare_v2(db, sql_.data(), static_cast<int>(sql_.size()), &stmt_, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(stmt_);
    stmt_ = nullptr;
    throw SqliteError("SQLite: preparing '" + clip(sql) + "': " + message(db, rc), rc);
  }
}

Statement::~Statement() {
  sqlite3_finalize(stmt_);
}

Statement::Statement(Statement&& o) noexcept
    : db_(std::exchange(o.db_, nullptr)),
      stmt_(std::exchange(o.stmt_, nullptr)),
      sql_(std::move(o.sql_)) {}

Statement& Statement::operator=(Statement&& o) noexcept {
  if (this != &o) {
    sqlite3_finalize(stmt_);
    db_ = std::exchange(o.db_, nullptr);
    stmt_ = std::exchange(o.stmt_, nullptr);
    sql_ = std::move(o.sql_);
  }
  return *this;
}

void Statement::fail(int rc, const std::string& doing) const {
  throw SqliteError("SQLite: " + doing + " '" + clip(sql_) + "': " + message(db_, rc), rc);
}

Statement& Statement::bind(int i, std::int64_t v) {
  if (const int rc = sqlite3_bind_int64(stmt_, i, v); rc != SQLITE_OK) fail(rc, "binding");
  return *this;
}

Statement& Statement::bind(int i, double v) {
  if (const int rc = sqlite3_bind_double(stmt_, i, v); rc != SQLITE_OK) fail(rc, "binding");
  return *this;
}

Statement& Statement::bind(int i, std::string_view text) {
  const int rc =
      sqlite3_bind_text64(stmt_, i, text.data(), text.size(), SQLITE_TRANSIENT, SQLITE_UTF8);
  if (rc != SQLITE_OK) fail(rc, "binding");
  return *this;
}

Statement& Statement::bind_blob(int i, const void* data, std::size_t bytes) {
  // A zero-length blob is still a blob (not NULL): SQLite needs a non-null pointer for that.
  static const char kEmpty = 0;
  const int rc = sqlite3_bind_blob64(stmt_, i, bytes ? data : &kEmpty, bytes, SQLITE_TRANSIENT);
  if (rc != SQLITE_OK) fail(rc, "binding");
  return *this;
}

Statement& Statement::bind_null(int i) {
  if (const int rc = sqlite3_bind_null(stmt_, i); rc != SQLITE_OK) fail(rc, "binding");
  return *this;
}

bool Statement::step() {
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  fail(rc, "running");
}

void Statement::run() {
  while (step()) {
  }
}

void Statement::reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
}

bool Statement::is_null(int c) const {
  return sqlite3_column_type(stmt_, c) == SQLITE_NULL;
}

std::int64_t Statement::column_int(int c) const {
  return sqlite3_column_int64(stmt_, c);
}

double Statement::column_double(int c) const {
  return sqlite3_column_double(stmt_, c);
}

std::string Statement::column_text(int c) const {
  const unsigned char* p = sqlite3_column_text(stmt_, c);
  const int n = sqlite3_column_bytes(stmt_, c);
  return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(n))
           : std::string();
}

std::vector<std::uint8_t> Statement::column_blob(int c) const {
  const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, c));
  const int n = sqlite3_column_bytes(stmt_, c);
  return p ? std::vector<std::uint8_t>(p, p + n) : std::vector<std::uint8_t>();
}

Database::Database(const std::string& path) : path_(path) {
  const int rc =
      sqlite3_open_v2(path.c_str(), &db_,
                      SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    const std::string m = message(db_, rc);
    sqlite3_close(db_);
    db_ = nullptr;
    throw SqliteError("SQLite: cannot open '" + path + "': " + m, rc);
  }
  sqlite3_extended_result_codes(db_, 1);
}

Database::~Database() {
  sqlite3_close_v2(db_);
}

void Database::exec(std::string_view sql) {
  const std::string s(sql);
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, s.c_str(), nullptr, nullptr, &err);
  if (rc != SQLITE_OK) {
    const std::string m = err ? std::string(err) : message(db_, rc);
    sqlite3_free(err);
    throw SqliteError("SQLite: running '" + clip(sql) + "' on '" + path_ + "': " + m +
                          (err ? " (SQLite code " + std::to_string(rc) + ")" : ""),
                      rc);
  }
}

std::string Database::query_text(std::string_view sql) {
  Statement s = prepare(sql);
  if (!s.step()) throw SqliteError("SQLite: '" + clip(sql) + "' returned no row", 0);
  return s.column_text(0);
}

std::int64_t Database::query_int(std::string_view sql) {
  Statement s = prepare(sql);
  if (!s.step()) throw SqliteError("SQLite: '" + clip(sql) + "' returned no row", 0);
  return s.column_int(0);
}

bool Database::table_exists(const std::string& name) {
  Statement s = prepare("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?");
  s.bind(1, name);
  return s.step();
}

bool Database::in_transaction() const {
  return sqlite3_get_autocommit(db_) == 0;
}

Transaction::Transaction(Database& db, bool immediate) : db_(db) {
  db_.exec(immediate ? "BEGIN IMMEDIATE" : "BEGIN");
}

Transaction::~Transaction() {
  if (done_) return;
  // An error may already have rolled the transaction back (SQLite does on some errors).
  if (db_.in_transaction()) sqlite3_exec(db_.handle(), "ROLLBACK", nullptr, nullptr, nullptr);
}

void Transaction::commit() {
  db_.exec("COMMIT");
  done_ = true;
}

}  // namespace rmgs::storage
