#include "iwm/common/ledger.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include "iwm/common/config.hpp"
#include "iwm/common/log.hpp"

namespace iwm::common {
namespace {

double wall_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) {
      throw LedgerError(std::string("ledger: sqlite prepare: ") + sqlite3_errmsg(db));
    }
  }
  ~Stmt() { sqlite3_finalize(stmt_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;

  Stmt& text(int i, const std::string& v) {
    sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& blob(int i, const std::string& v) {
    sqlite3_bind_blob(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& real(int i, double v) {
    sqlite3_bind_double(stmt_, i, v);
    return *this;
  }
  Stmt& integer(int i, std::int64_t v) {
    sqlite3_bind_int64(stmt_, i, v);
    return *this;
  }
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw LedgerError(std::string("ledger: sqlite step: ") + sqlite3_errmsg(db_));
  }
  std::string col_text(int c) const {
    const auto* p = sqlite3_column_text(stmt_, c);
    return p == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(p));
  }
  std::string col_blob(int c) const {
    const void* p = sqlite3_column_blob(stmt_, c);
    const int n = sqlite3_column_bytes(stmt_, c);
    return p == nullptr ? std::string() : std::string(static_cast<const char*>(p), n);
  }
  double col_real(int c) const { return sqlite3_column_double(stmt_, c); }
  std::int64_t col_int(int c) const { return sqlite3_column_int64(stmt_, c); }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

constexpr const char* kSchema = R"SQL(
CREATE TABLE IF NOT EXISTS command_ledger(
  scope TEXT NOT NULL, id TEXT NOT NULL, signature TEXT NOT NULL, state TEXT NOT NULL,
  answer BLOB, admitted_wall_s REAL NOT NULL, finished_wall_s REAL,
  PRIMARY KEY(scope, id));
CREATE INDEX IF NOT EXISTS command_ledger_age ON command_ledger(scope, admitted_wall_s);
CREATE TABLE IF NOT EXISTS ledger_counters(
  scope TEXT NOT NULL, name TEXT NOT NULL, value INTEGER NOT NULL, PRIMARY KEY(scope, name));
CREATE TABLE IF NOT EXISTS ledger_values(
  scope TEXT NOT NULL, name TEXT NOT NULL, value TEXT NOT NULL, PRIMARY KEY(scope, name));
)SQL";

LedgerState state_from(const std::string& s) {
  if (s == "done") return LedgerState::Done;
  if (s == "interrupted") return LedgerState::Interrupted;
  return LedgerState::InProgress;
}

}  // namespace

const char* to_string(LedgerState s) {
  switch (s) {
    case LedgerState::Done:
      return "done";
    case LedgerState::Interrupted:
      return "interrupted";
    default:
      return "in_progress";
  }
}

void add_ledger_keys(Schema& schema, const std::string& file) {
  schema
      .add_string("state.database", "auto",
                  "SQLite file of the command ledger (every command id executed once, its answer "
                  "kept for repeats, also across restarts): auto = $XDG_STATE_HOME/iwm/" +
                      file + ", else /tmp/iwm-state-<uid>/" + file +
                      "; :memory: keeps it only while the process runs")
      .add_double("state.retention_days", 14.0, "day", 0.01, 36500.0,
                  "ledger entries finished longer ago are deleted")
      .add_int("state.max_entries", 20000, "", 10, 10000000,
               "at most this many finished entries are kept (the oldest go first)");
}

LedgerOptions ledger_options(const Params& p) {
  LedgerOptions o;
  o.database = p.get_string("state.database");
  if (o.database.empty()) {
    throw ConfigError("state.database", "must be auto, :memory: or a file path");
  }
  o.retention_days = p.get_double("state.retention_days");
  o.max_entries = p.get_int("state.max_entries");
  return o;
}

std::string resolve_state_path(const std::string& database, const std::string& file) {
  if (database != "auto") return database;
  const char* xdg = std::getenv("XDG_STATE_HOME");
  if (xdg != nullptr && *xdg != '\0') return std::string(xdg) + "/iwm/" + file;
  return "/tmp/iwm-state-" + std::to_string(static_cast<long>(::getuid())) + "/" + file;
}

CommandLedger::CommandLedger(const std::string& path, std::string scope, LedgerOptions bounds)
    : path_(path), scope_(std::move(scope)), bounds_(std::move(bounds)) {
  if (path_.empty()) throw LedgerError("ledger: empty database path");
  if (path_ != ":memory:") {
    const auto dir = std::filesystem::path(path_).parent_path();
    std::error_code ec;
    if (!dir.empty()) std::filesystem::create_directories(dir, ec);
    if (ec) throw LedgerError("ledger: cannot create " + dir.string() + ": " + ec.message());
  }
  if (sqlite3_open(path_.c_str(), &db_) != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw LedgerError("ledger: cannot open " + path_ + ": " + msg);
  }
  sqlite3_busy_timeout(db_, 5000);
  try {
    // FULL: an entry is on disk before the command runs (a SIGKILL or power cut right after
    // admit() must not let the command run a second time).
    exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=FULL;");
    exec(kSchema);
    Stmt s(db_,
           "UPDATE command_ledger SET state='interrupted' WHERE scope=? AND state='in_progress'");
    s.text(1, scope_).step();
    interrupted_at_open_ = static_cast<std::size_t>(sqlite3_changes(db_));
    prune_locked();
  } catch (const LedgerError& e) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw LedgerError(std::string(e.what()) + " (" + path_ + ")");
  }
}

CommandLedger::~CommandLedger() { sqlite3_close(db_); }

void CommandLedger::exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw LedgerError("ledger: " + msg);
  }
}

std::optional<LedgerEntry> CommandLedger::find_locked(const std::string& id) const {
  Stmt s(db_,
         "SELECT signature, state, answer, admitted_wall_s, finished_wall_s FROM command_ledger "
         "WHERE scope=? AND id=?");
  s.text(1, scope_).text(2, id);
  if (!s.step()) return std::nullopt;
  LedgerEntry e;
  e.id = id;
  e.signature = s.col_text(0);
  e.state = state_from(s.col_text(1));
  e.answer = s.col_blob(2);
  e.admitted_wall_s = s.col_real(3);
  e.finished_wall_s = s.col_real(4);
  return e;
}

CommandLedger::Admission CommandLedger::admit(const std::string& id,
                                              const std::string& signature) {
  std::lock_guard<std::mutex> lock(mutex_);
  Admission a;
  if (auto e = find_locked(id)) {
    a.entry = *e;
    if (e->signature != signature) {
      a.action = Action::Conflict;
      ++stats_.conflicts;
    } else if (e->state == LedgerState::Done) {
      a.action = Action::Repeat;
      ++stats_.repeats;
    } else if (e->state == LedgerState::Interrupted) {
      a.action = Action::Interrupted;
      ++stats_.interrupted;
    } else {
      a.action = Action::InProgress;
      ++stats_.in_progress;
    }
    return a;
  }
  try {
    Stmt s(db_,
           "INSERT INTO command_ledger(scope, id, signature, state, answer, admitted_wall_s) "
           "VALUES(?, ?, ?, 'in_progress', NULL, ?)");
    s.text(1, scope_).text(2, id).text(3, signature).real(4, wall_s()).step();
  } catch (const LedgerError&) {
    ++stats_.write_errors;
    throw;
  }
  ++stats_.executed;
  a.action = Action::Execute;
  a.entry.id = id;
  a.entry.signature = signature;
  return a;
}

void CommandLedger::finish(const std::string& id, const std::string& answer) {
  std::lock_guard<std::mutex> lock(mutex_);
  try {
    Stmt s(db_,
           "UPDATE command_ledger SET state='done', answer=?, finished_wall_s=? "
           "WHERE scope=? AND id=?");
    s.blob(1, answer).real(2, wall_s()).text(3, scope_).text(4, id).step();
    if (sqlite3_changes(db_) == 0) {
      // Finished without admit (a refusal answered before admission): on record all the same.
      Stmt i(db_,
             "INSERT INTO command_ledger(scope, id, signature, state, answer, admitted_wall_s, "
             "finished_wall_s) VALUES(?, ?, '', 'done', ?, ?, ?)");
      const double now = wall_s();
      i.text(1, scope_).text(2, id).blob(3, answer).real(4, now).real(5, now).step();
    }
  } catch (const LedgerError&) {
    ++stats_.write_errors;
    throw;
  }
  if (++finishes_since_prune_ >= 64) {
    finishes_since_prune_ = 0;
    prune_locked();
  }
}

void CommandLedger::forget(const std::string& id) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "DELETE FROM command_ledger WHERE scope=? AND id=? AND state='in_progress'");
  s.text(1, scope_).text(2, id).step();
}

std::optional<LedgerEntry> CommandLedger::find(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return find_locked(id);
}

std::size_t CommandLedger::prune() {
  std::lock_guard<std::mutex> lock(mutex_);
  return prune_locked();
}

std::size_t CommandLedger::prune_locked() {
  std::size_t removed = 0;
  {
    // Unfinished entries age out too (by when they were admitted): an interrupted command
    // weeks old is not coming back.
    Stmt s(db_,
           "DELETE FROM command_ledger WHERE scope=? AND "
           "COALESCE(finished_wall_s, admitted_wall_s) < ?");
    s.text(1, scope_).real(2, wall_s() - bounds_.retention_days * 86400.0).step();
    removed += static_cast<std::size_t>(sqlite3_changes(db_));
  }
  {
    Stmt s(db_,
           "DELETE FROM command_ledger WHERE scope=?1 AND state!='in_progress' AND rowid IN ("
           "SELECT rowid FROM command_ledger WHERE scope=?1 AND state!='in_progress' "
           "ORDER BY admitted_wall_s ASC LIMIT max(0, (SELECT count(*) FROM command_ledger "
           "WHERE scope=?1) - ?2))");
    s.text(1, scope_).integer(2, bounds_.max_entries).step();
    removed += static_cast<std::size_t>(sqlite3_changes(db_));
  }
  stats_.pruned += removed;
  return removed;
}

std::size_t CommandLedger::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "SELECT count(*) FROM command_ledger WHERE scope=?");
  s.text(1, scope_).step();
  return static_cast<std::size_t>(s.col_int(0));
}

LedgerStats CommandLedger::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
}

std::uint64_t CommandLedger::counter(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "SELECT value FROM ledger_counters WHERE scope=? AND name=?");
  s.text(1, scope_).text(2, name);
  return s.step() ? static_cast<std::uint64_t>(s.col_int(0)) : 0;
}

void CommandLedger::set_counter(const std::string& name, std::uint64_t value) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_,
         "INSERT INTO ledger_counters(scope, name, value) VALUES(?, ?, ?) "
         "ON CONFLICT(scope, name) DO UPDATE SET value=excluded.value");
  s.text(1, scope_).text(2, name).integer(3, static_cast<std::int64_t>(value)).step();
}

std::optional<std::string> CommandLedger::value(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_, "SELECT value FROM ledger_values WHERE scope=? AND name=?");
  s.text(1, scope_).text(2, name);
  if (!s.step()) return std::nullopt;
  return s.col_text(0);
}

void CommandLedger::set_value(const std::string& name, const std::string& value) {
  std::lock_guard<std::mutex> lock(mutex_);
  Stmt s(db_,
         "INSERT INTO ledger_values(scope, name, value) VALUES(?, ?, ?) "
         "ON CONFLICT(scope, name) DO UPDATE SET value=excluded.value");
  s.text(1, scope_).text(2, name).text(3, value).step();
}

std::unique_ptr<CommandLedger> open_ledger(const LedgerOptions& options, const std::string& file,
                                           const std::string& scope) {
  const std::string path = resolve_state_path(options.database, file);
  try {
    auto l = std::make_unique<CommandLedger>(path, scope, options);
    IWM_LOG_INFO("ledger_opened", "path={} scope={} entries={} interrupted={}", path, scope,
                 l->size(), l->interrupted_at_open());
    return l;
  } catch (const LedgerError& e) {
    IWM_LOG_ERROR("ledger_unavailable",
                  "path={} error=\"{}\" (commands are remembered in memory only: a restart "
                  "forgets them)",
                  path, e.what());
    return std::make_unique<CommandLedger>(":memory:", scope, options);
  }
}

}  // namespace iwm::common
