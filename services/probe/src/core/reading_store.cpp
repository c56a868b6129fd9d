#include "iwm/probe/reading_store.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>

namespace iwm::probe {
namespace {

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) {
      throw ReadingStoreError(std::string("probe store: sqlite prepare: ") + sqlite3_errmsg(db));
    }
  }
  ~Stmt() { sqlite3_finalize(stmt_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& bind(int i, const std::string& v) {
    sqlite3_bind_text(stmt_, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& bind(int i, double v) {
    sqlite3_bind_double(stmt_, i, v);
    return *this;
  }
  Stmt& bind_int(int i, std::int64_t v) {
    sqlite3_bind_int64(stmt_, i, v);
    return *this;
  }
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw ReadingStoreError(std::string("probe store: sqlite step: ") + sqlite3_errmsg(db_));
  }
  std::string text(int c) const {
    const auto* p = sqlite3_column_text(stmt_, c);
    return p == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(p));
  }
  double real(int c) const { return sqlite3_column_double(stmt_, c); }
  std::int64_t integer(int c) const { return sqlite3_column_int64(stmt_, c); }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

constexpr const char* kSchema = R"SQL(
CREATE TABLE IF NOT EXISTS probe_readings(
  scope TEXT NOT NULL, request_id TEXT NOT NULL, container_id TEXT NOT NULL,
  insertion_depth_m REAL NOT NULL, window_s REAL NOT NULL,
  quality TEXT NOT NULL, reason TEXT NOT NULL, raw REAL NOT NULL, resistance_ohm REAL NOT NULL,
  vwc REAL NOT NULL, vwc_std REAL NOT NULL, samples INTEGER NOT NULL, texture TEXT NOT NULL,
  stamp_ns INTEGER NOT NULL, seq INTEGER NOT NULL, stored_wall_ns INTEGER NOT NULL,
  PRIMARY KEY(scope, request_id));
)SQL";

}  // namespace

bool same_request(const StoredReading& r, const std::string& container_id, double depth_m,
                  double window_s) {
  return r.container_id == container_id && r.insertion_depth_m == depth_m &&
         r.window_s == window_s;
}

std::string resolve_state_path(const std::string& configured) {
  if (configured != "auto") return configured;
  const char* xdg = std::getenv("XDG_STATE_HOME");
  if (xdg != nullptr && *xdg != '\0') return std::string(xdg) + "/iwm/probe.db";
  return "/tmp/iwm-state-" + std::to_string(static_cast<long>(::getuid())) + "/probe.db";
}

ReadingStore::ReadingStore(const std::string& path, std::string scope)
    : path_(path), scope_(std::move(scope)) {
  if (path_.empty()) throw ReadingStoreError("probe store: empty database path");
  if (path_ != ":memory:") {
    const auto dir = std::filesystem::path(path_).parent_path();
    std::error_code ec;
    if (!dir.empty()) std::filesystem::create_directories(dir, ec);
    if (ec) {
      throw ReadingStoreError("probe store: cannot create " + dir.string() + ": " + ec.message());
    }
  }
  if (sqlite3_open(path_.c_str(), &db_) != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw ReadingStoreError("probe store: cannot open " + path_ + ": " + msg);
  }
  sqlite3_busy_timeout(db_, 5000);
  char* err = nullptr;
  const std::string setup = std::string("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;") +
                            kSchema;
  if (sqlite3_exec(db_, setup.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    sqlite3_close(db_);
    db_ = nullptr;
    throw ReadingStoreError("probe store: " + path_ + ": " + msg);
  }
}

ReadingStore::~ReadingStore() { sqlite3_close(db_); }

std::optional<StoredReading> ReadingStore::find(const std::string& request_id) const {
  Stmt s(db_,
         "SELECT container_id, insertion_depth_m, window_s, quality, reason, raw, resistance_ohm, "
         "vwc, vwc_std, samples, texture, stamp_ns, seq FROM probe_readings "
         "WHERE scope=? AND request_id=?");
  s.bind(1, scope_).bind(2, request_id);
  if (!s.step()) return std::nullopt;
  StoredReading r;
  r.request_id = request_id;
  r.container_id = s.text(0);
  r.insertion_depth_m = s.real(1);
  r.window_s = s.real(2);
  r.quality = s.text(3);
  r.reason = s.text(4);
  r.raw = s.real(5);
  r.resistance_ohm = s.real(6);
  r.vwc = s.real(7);
  r.vwc_std = s.real(8);
  r.samples = static_cast<std::uint32_t>(s.integer(9));
  r.texture = s.text(10);
  r.stamp_ns = s.integer(11);
  r.seq = static_cast<std::uint64_t>(s.integer(12));
  return r;
}

void ReadingStore::put(const StoredReading& r) {
  Stmt s(db_,
         "INSERT OR REPLACE INTO probe_readings(scope, request_id, container_id, "
         "insertion_depth_m, window_s, quality, reason, raw, resistance_ohm, vwc, vwc_std, "
         "samples, texture, stamp_ns, seq, stored_wall_ns) "
         "VALUES(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
  s.bind(1, scope_)
      .bind(2, r.request_id)
      .bind(3, r.container_id)
      .bind(4, r.insertion_depth_m)
      .bind(5, r.window_s)
      .bind(6, r.quality)
      .bind(7, r.reason)
      .bind(8, r.raw)
      .bind(9, r.resistance_ohm)
      .bind(10, r.vwc)
      .bind(11, r.vwc_std)
      .bind_int(12, r.samples)
      .bind(13, r.texture)
      .bind_int(14, r.stamp_ns)
      .bind_int(15, static_cast<std::int64_t>(r.seq))
      .bind_int(16, wall_ns());
  s.step();
}

std::size_t ReadingStore::prune_older_than(double age_s) {
  Stmt s(db_, "DELETE FROM probe_readings WHERE scope=? AND stored_wall_ns < ?");
  s.bind(1, scope_).bind_int(2, wall_ns() - static_cast<std::int64_t>(age_s * 1e9));
  s.step();
  return static_cast<std::size_t>(sqlite3_changes(db_));
}

std::size_t ReadingStore::size() const {
  Stmt s(db_, "SELECT COUNT(*) FROM probe_readings WHERE scope=?");
  s.bind(1, scope_);
  s.step();
  return static_cast<std::size_t>(s.integer(0));
}

std::uint64_t ReadingStore::max_seq() const {
  Stmt s(db_, "SELECT COALESCE(MAX(seq), 0) FROM probe_readings WHERE scope=?");
  s.bind(1, scope_);
  s.step();
  return static_cast<std::uint64_t>(s.integer(0));
}

}  // namespace iwm::probe
