#include "iwm/scheduler/store.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <chrono>
#include <random>
#include <unordered_map>

#include <memory>

namespace iwm::scheduler {

namespace {

// Throws StoreError with the SQL's message.
sqlite3_stmt* prepare(sqlite3* db, const char* sql) {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, sql, -1, &st, nullptr) != SQLITE_OK) {
    throw StoreError(std::string("sqlite prepare: ") + sqlite3_errmsg(db) + " in: " + sql);
  }
  return st;
}

}  // namespace

/// The store's prepared statements, one per SQL text, kept for the connection's life: a visit
/// writes a dozen rows, and preparing each statement anew cost as much as running it.
struct Store::Statements {
  explicit Statements(sqlite3* d) : db(d) {}
  ~Statements() {
    for (auto& [sql, e] : cache) sqlite3_finalize(e.stmt);
  }
  Statements(const Statements&) = delete;
  Statements& operator=(const Statements&) = delete;
  struct Entry {
    sqlite3_stmt* stmt = nullptr;
    bool in_use = false;
  };
  sqlite3* db;
  std::unordered_map<std::string, Entry> cache;
};

namespace {

// A prepared statement with positional binds; throws StoreError with the SQL's message.
class Stmt {
 public:
  /// The cached statement of `sql`, reset and unbound; a fresh one (finalized after) when that
  /// one is in use further up the stack.
  Stmt(Store::Statements& c, const char* sql) : db_(c.db) {
    auto& e = c.cache[sql];
    if (e.stmt != nullptr && !e.in_use) {
      stmt_ = e.stmt;
      entry_ = &e;
      e.in_use = true;
      return;
    }
    stmt_ = prepare(db_, sql);
    if (e.stmt == nullptr) {
      e.stmt = stmt_;
      entry_ = &e;
      e.in_use = true;
    }
  }
  ~Stmt() {
    if (entry_ == nullptr) {
      sqlite3_finalize(stmt_);
      return;
    }
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
    entry_->in_use = false;
  }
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
  Stmt& bind(int i, int v) {
    sqlite3_bind_int(stmt_, i, v);
    return *this;
  }
  Stmt& bind_null(int i) {
    sqlite3_bind_null(stmt_, i);
    return *this;
  }
  /// Steps once: true while a row is available.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw StoreError(std::string("sqlite step: ") + sqlite3_errmsg(db_));
  }
  void run() {
    while (step()) {
    }
  }
  std::string text(int c) const {
    const auto* p = sqlite3_column_text(stmt_, c);
    return p == nullptr ? std::string() : std::string(reinterpret_cast<const char*>(p));
  }
  double real(int c) const { return sqlite3_column_double(stmt_, c); }
  int integer(int c) const { return sqlite3_column_int(stmt_, c); }
  bool is_null(int c) const { return sqlite3_column_type(stmt_, c) == SQLITE_NULL; }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  Store::Statements::Entry* entry_ = nullptr;  ///< null: not cached, finalized here
};

const char* kSchemaV1 = R"SQL(
CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS containers(
  id TEXT PRIMARY KEY, slot TEXT NOT NULL, texture TEXT NOT NULL, location TEXT NOT NULL,
  depletion_mm REAL NOT NULL, variance_mm2 REAL NOT NULL, belief_time_s REAL NOT NULL,
  last_visit_s REAL NOT NULL, last_irrigation_l REAL NOT NULL, visits INTEGER NOT NULL);
CREATE TABLE IF NOT EXISTS visits(
  id TEXT PRIMARY KEY, container_id TEXT NOT NULL REFERENCES containers(id),
  started_s REAL NOT NULL, ended_s REAL NOT NULL, status TEXT NOT NULL, reason TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS measurements(
  id INTEGER PRIMARY KEY AUTOINCREMENT, visit_id TEXT NOT NULL, kind TEXT NOT NULL,
  request_id TEXT NOT NULL, status TEXT NOT NULL, time_s REAL NOT NULL, payload TEXT NOT NULL,
  UNIQUE(kind, request_id));
CREATE TABLE IF NOT EXISTS assessments(
  id INTEGER PRIMARY KEY AUTOINCREMENT, visit_id TEXT NOT NULL, container_id TEXT NOT NULL,
  time_s REAL NOT NULL, available_water_pct REAL NOT NULL, band TEXT NOT NULL,
  confidence REAL NOT NULL, detail TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS decisions(
  id INTEGER PRIMARY KEY AUTOINCREMENT, visit_id TEXT NOT NULL, container_id TEXT NOT NULL,
  time_s REAL NOT NULL, irrigate INTEGER NOT NULL, volume_l REAL NOT NULL,
  depletion_mm REAL NOT NULL, reason TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS missions(
  id TEXT PRIMARY KEY, visit_id TEXT NOT NULL, type TEXT NOT NULL, container_id TEXT NOT NULL,
  state TEXT NOT NULL, reason TEXT NOT NULL, updated TEXT NOT NULL DEFAULT CURRENT_TIMESTAMP);
CREATE TABLE IF NOT EXISTS irrigations(
  command_id TEXT PRIMARY KEY, visit_id TEXT NOT NULL, container_id TEXT NOT NULL,
  volume_l REAL NOT NULL, status TEXT NOT NULL, reason TEXT NOT NULL, time_s REAL NOT NULL);
CREATE TABLE IF NOT EXISTS water_log(
  container_id TEXT NOT NULL, time_s REAL NOT NULL, depletion_mm REAL NOT NULL,
  sigma_mm REAL NOT NULL, PRIMARY KEY(container_id, time_s));
CREATE INDEX IF NOT EXISTS visits_container ON visits(container_id);
CREATE INDEX IF NOT EXISTS assessments_container ON assessments(container_id);
)SQL";

// Version 2: each container's learned per-modality offsets of the assessment (history).
const char* kSchemaV2 = R"SQL(
CREATE TABLE IF NOT EXISTS modality_offsets(
  container_id TEXT NOT NULL REFERENCES containers(id), modality TEXT NOT NULL,
  offset_pct REAL NOT NULL, variance_pct2 REAL NOT NULL, updates INTEGER NOT NULL,
  time_s REAL NOT NULL, scatter_ratio_sum REAL NOT NULL, PRIMARY KEY(container_id, modality));
)SQL";

// Version 3: the greenhouse-wide refitted texture lines and each container's ET scale.
const char* kSchemaV3 = R"SQL(
CREATE TABLE IF NOT EXISTS texture_refits(
  texture TEXT NOT NULL, modality TEXT NOT NULL, j00 REAL NOT NULL, j01 REAL NOT NULL,
  j11 REAL NOT NULL, h0 REAL NOT NULL, h1 REAL NOT NULL, updates INTEGER NOT NULL,
  residual2_sum REAL NOT NULL, anchor2_sum REAL NOT NULL, time_s REAL NOT NULL,
  PRIMARY KEY(texture, modality));
CREATE TABLE IF NOT EXISTS et_scales(
  container_id TEXT PRIMARY KEY REFERENCES containers(id), scale REAL NOT NULL,
  variance REAL NOT NULL, updates INTEGER NOT NULL, time_s REAL NOT NULL);
)SQL";

// Version 4: each container's joint filter of water and sensor biases (container_filter.hpp).
const char* kSchemaV4 = R"SQL(
CREATE TABLE IF NOT EXISTS container_filters(
  container_id TEXT PRIMARY KEY REFERENCES containers(id), state TEXT NOT NULL,
  time_s REAL NOT NULL);
)SQL";

// Version 5: the drain gauge's reading of each applied irrigation (once per command), and
// the per-visit scatter of each modality learned from the filter's innovations.
const char* kSchemaV5 = R"SQL(
CREATE TABLE IF NOT EXISTS innovation_scatter(
  container_id TEXT NOT NULL, modality INTEGER NOT NULL, n INTEGER NOT NULL,
  weight REAL NOT NULL, sum REAL NOT NULL, time_s REAL NOT NULL,
  PRIMARY KEY(container_id, modality));
CREATE TABLE IF NOT EXISTS drainage(
  command_id TEXT PRIMARY KEY, container_id TEXT NOT NULL, drained_l REAL NOT NULL,
  sigma_l REAL NOT NULL, overflowed INTEGER NOT NULL, time_s REAL NOT NULL,
  anchor_sigma_pct REAL, err_probe REAL, err_feel REAL, err_appearance REAL);
)SQL";

// Version 6: operators' commands (the dashboard, scripts) and what became of them.
const char* kSchemaV6 = R"SQL(
CREATE TABLE IF NOT EXISTS operator_commands(
  command_id TEXT PRIMARY KEY, action TEXT NOT NULL, container_id TEXT NOT NULL,
  volume_l REAL NOT NULL, hours REAL NOT NULL, source TEXT NOT NULL, status TEXT NOT NULL,
  reason TEXT NOT NULL, time_s REAL NOT NULL, visit_id TEXT NOT NULL);
)SQL";

// Version 7: each container's newest measured canopy (the crop coefficient from its cover).
const char* kSchemaV7 = R"SQL(
CREATE TABLE IF NOT EXISTS canopies(
  container_id TEXT PRIMARY KEY REFERENCES containers(id), request_id TEXT NOT NULL,
  cover_frac REAL NOT NULL, height_m REAL NOT NULL, kc REAL NOT NULL, time_s REAL NOT NULL);
)SQL";

// v8 (issue 16): the UGV each visit was dispatched to (a fleet shares the mission topics; a
// visit interrupted with its UGV goes on with that one).
const char* kSchemaV8 = R"SQL(
CREATE TABLE IF NOT EXISTS visit_ugvs(
  visit_id TEXT PRIMARY KEY REFERENCES visits(id), ugv_id TEXT NOT NULL);
)SQL";

ContainerRow row_from(const Stmt& s) {
  ContainerRow r;
  r.id = s.text(0);
  r.slot = s.text(1);
  r.texture = s.text(2);
  r.location = s.text(3);
  r.water.depletion_mm = s.real(4);
  r.water.variance_mm2 = s.real(5);
  r.water.time_s = s.real(6);
  r.last_visit_s = s.real(7);
  r.last_irrigation_l = s.real(8);
  r.visits = s.integer(9);
  return r;
}

constexpr const char* kContainerColumns =
    "id, slot, texture, location, depletion_mm, variance_mm2, belief_time_s, last_visit_s, "
    "last_irrigation_l, visits";

}  // namespace

Store::Store(const std::string& path) {
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
      SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw StoreError("cannot open database '" + path + "': " + msg);
  }
  sqlite3_busy_timeout(db_, 5000);
  stmts_ = std::make_unique<Statements>(db_);
  exec("PRAGMA journal_mode=WAL;");
  // FULL: a committed transaction survives power loss, not only a process crash.
  exec("PRAGMA synchronous=FULL;");
  exec("PRAGMA foreign_keys=ON;");
  migrate();
}

Store::~Store() {
  stmts_.reset();  // finalized before the connection closes
  sqlite3_close(db_);
}

void Store::exec(const std::string& sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw StoreError("sqlite: " + msg);
  }
}

void Store::migrate() {
  exec("BEGIN IMMEDIATE;");
  try {
    exec("CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);");
    int version = 0;
    {
      Stmt s(*stmts_, "SELECT value FROM meta WHERE key='schema_version'");
      if (s.step()) version = std::stoi(s.text(0));
    }
    if (version > kSchemaVersion) {
      throw StoreError("database schema version " + std::to_string(version) +
                       " is newer than this scheduler (" + std::to_string(kSchemaVersion) + ")");
    }
    // Each step brings the schema one version forward, in the same transaction.
    if (version < 1) {
      exec(kSchemaV1);
      exec("INSERT OR REPLACE INTO meta(key, value) VALUES('schema_version', '1');");
    }
    if (version < 2) {
      exec(kSchemaV2);
      exec("INSERT OR REPLACE INTO meta(key, value) VALUES('schema_version', '2');");
    }
    if (version < 3) {
      exec(kSchemaV3);
      exec("INSERT OR REPLACE INTO meta(key, value) VALUES('schema_version', '3');");
    }
    if (version < 4) {
      exec(kSchemaV4);
      exec("INSERT OR REPLACE INTO meta(key, value) VALUES('schema_version', '4');");
    }
    if (version < 5) {
      exec(kSchemaV5);
      exec("INSERT OR REPLACE INTO meta(key, value) VALUES('schema_version', '5');");
    }
    if (version < 6) {
      exec(kSchemaV6);
      exec("INSERT OR REPLACE INTO meta(key, value) VALUES('schema_version', '6');");
    }
    if (version < 7) {
      exec(kSchemaV7);
      exec("INSERT OR REPLACE INTO meta(key, value) VALUES('schema_version', '7');");
    }
    if (version < 8) {
      exec(kSchemaV8);
      exec("INSERT OR REPLACE INTO meta(key, value) VALUES('schema_version', '8');");
    }
    {
      // This database's instance tag, in every command id it sends: executors keep their
      // command ledgers across restarts, so a scheduler started on a new database must never
      // reuse the ids of an earlier one ("v00001-c01/fetch-1" again would be answered from the
      // old ledger entry instead of executed).
      std::random_device rd;
      char tag[16];
      std::snprintf(tag, sizeof(tag), "i%08x", static_cast<unsigned>(rd()));
      Stmt s(*stmts_, "INSERT OR IGNORE INTO meta(key, value) VALUES('instance', ?)");
      s.bind(1, std::string(tag)).step();
    }
    exec("COMMIT;");
  } catch (...) {
    exec("ROLLBACK;");
    throw;
  }
}

std::string Store::instance_tag() const {
  Stmt s(*stmts_, "SELECT value FROM meta WHERE key='instance'");
  return s.step() ? s.text(0) : std::string();
}

std::optional<std::string> Store::meta(const std::string& key) const {
  Stmt s(*stmts_, "SELECT value FROM meta WHERE key=?");
  s.bind(1, key);
  if (!s.step()) return std::nullopt;
  return s.text(0);
}

void Store::set_meta(const std::string& key, const std::string& value) {
  if (key == "schema_version" || key == "instance") {
    throw StoreError("meta key '" + key + "' is the store's own");
  }
  Stmt s(*stmts_, "INSERT OR REPLACE INTO meta(key, value) VALUES(?, ?)");
  s.bind(1, key).bind(2, value).step();
}

bool Store::writable() {
  try {
    exec("BEGIN IMMEDIATE;");
    try {
      Stmt s(*stmts_, "INSERT OR REPLACE INTO meta(key, value) VALUES('writable_probe', ?)");
      s.bind(1, std::to_string(std::chrono::duration_cast<std::chrono::seconds>(
                                   std::chrono::system_clock::now().time_since_epoch())
                                   .count()))
          .step();
      exec("COMMIT;");
      return true;
    } catch (const StoreError&) {
      exec("ROLLBACK;");
      return false;
    }
  } catch (const StoreError&) {
    return false;
  }
}

int Store::schema_version() const {
  Stmt s(*stmts_, "SELECT value FROM meta WHERE key='schema_version'");
  return s.step() ? std::stoi(s.text(0)) : 0;
}

int Store::register_containers(const common::Greenhouse& g, const WaterState& initial) {
  int added = 0;
  exec("BEGIN IMMEDIATE;");
  try {
    for (const auto& c : g.containers) {
      Stmt s(*stmts_,
             "INSERT OR IGNORE INTO containers(id, slot, texture, location, depletion_mm, "
             "variance_mm2, belief_time_s, last_visit_s, last_irrigation_l, visits) "
             "VALUES(?,?,?,'slot',?,?,?,-1,0,0)");
      s.bind(1, c.id).bind(2, c.slot).bind(3, std::string(common::texture_name(c.texture)));
      s.bind(4, initial.depletion_mm).bind(5, initial.variance_mm2).bind(6, initial.time_s);
      s.run();
      added += sqlite3_changes(db_);
    }
    exec("COMMIT;");
  } catch (...) {
    exec("ROLLBACK;");
    throw;
  }
  return added;
}

std::vector<ContainerRow> Store::containers() const {
  Stmt s(*stmts_, (std::string("SELECT ") + kContainerColumns + " FROM containers ORDER BY id").c_str());
  std::vector<ContainerRow> out;
  while (s.step()) out.push_back(row_from(s));
  return out;
}

std::optional<ContainerRow> Store::container(const std::string& id) const {
  Stmt s(*stmts_, (std::string("SELECT ") + kContainerColumns + " FROM containers WHERE id=?").c_str());
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return row_from(s);
}

void Store::save_container(const ContainerRow& r) {
  Stmt s(*stmts_,
         "UPDATE containers SET slot=?, texture=?, location=?, depletion_mm=?, variance_mm2=?, "
         "belief_time_s=?, last_visit_s=?, last_irrigation_l=?, visits=? WHERE id=?");
  s.bind(1, r.slot).bind(2, r.texture).bind(3, r.location).bind(4, r.water.depletion_mm);
  s.bind(5, r.water.variance_mm2).bind(6, r.water.time_s).bind(7, r.last_visit_s);
  s.bind(8, r.last_irrigation_l).bind(9, r.visits).bind(10, r.id);
  s.run();
  if (sqlite3_changes(db_) == 0) throw StoreError("unknown container '" + r.id + "'");
}

void Store::begin_visit(const VisitRow& v) {
  Stmt s(*stmts_, "INSERT INTO visits(id, container_id, started_s, ended_s, status, reason) "
              "VALUES(?,?,?,-1,'running','')");
  s.bind(1, v.id).bind(2, v.container_id).bind(3, v.started_s);
  s.run();
}

void Store::end_visit(const std::string& visit_id, double ended_s, const std::string& status,
                      const std::string& reason) {
  Stmt s(*stmts_, "UPDATE visits SET ended_s=?, status=?, reason=? WHERE id=?");
  s.bind(1, ended_s).bind(2, status).bind(3, reason).bind(4, visit_id);
  s.run();
}

void Store::set_visit_ugv(const std::string& visit_id, const std::string& ugv_id) {
  Stmt s(*stmts_, "INSERT OR REPLACE INTO visit_ugvs(visit_id, ugv_id) VALUES(?, ?)");
  s.bind(1, visit_id).bind(2, ugv_id);
  s.run();
}

std::optional<std::string> Store::visit_ugv(const std::string& visit_id) const {
  Stmt s(*stmts_, "SELECT ugv_id FROM visit_ugvs WHERE visit_id=?");
  s.bind(1, visit_id);
  if (!s.step()) return std::nullopt;
  return s.text(0);
}

std::vector<VisitRow> Store::visits(const std::string& container_id) const {
  Stmt s(*stmts_, container_id.empty()
                  ? "SELECT id, container_id, started_s, ended_s, status, reason FROM visits "
                    "ORDER BY started_s"
                  : "SELECT id, container_id, started_s, ended_s, status, reason FROM visits "
                    "WHERE container_id=? ORDER BY started_s");
  if (!container_id.empty()) s.bind(1, container_id);
  std::vector<VisitRow> out;
  while (s.step()) out.push_back({s.text(0), s.text(1), s.real(2), s.real(3), s.text(4), s.text(5)});
  return out;
}

std::vector<VisitRow> Store::unfinished_visits() const {
  std::vector<VisitRow> out;
  for (auto& v : visits()) {
    if (v.status == "running") out.push_back(v);
  }
  return out;
}

void Store::add_measurement(const std::string& visit_id, const std::string& kind,
                            const std::string& request_id, const std::string& status,
                            double time_s, const std::string& payload_json) {
  // A repeated sample of the same request (a republished result) is stored once.
  Stmt s(*stmts_, "INSERT OR IGNORE INTO measurements(visit_id, kind, request_id, status, time_s, "
              "payload) VALUES(?,?,?,?,?,?)");
  s.bind(1, visit_id).bind(2, kind).bind(3, request_id).bind(4, status).bind(5, time_s);
  s.bind(6, payload_json);
  s.run();
}

int Store::count_measurements(const std::string& visit_id, const std::string& kind) const {
  Stmt s(*stmts_, "SELECT COUNT(*) FROM measurements WHERE visit_id=? AND kind=?");
  s.bind(1, visit_id).bind(2, kind);
  return s.step() ? s.integer(0) : 0;
}

std::vector<Store::Measurement> Store::measurements(const std::string& visit_id) const {
  Stmt s(*stmts_, "SELECT visit_id, kind, request_id, status, time_s, payload FROM measurements "
              "WHERE visit_id=? ORDER BY id");
  s.bind(1, visit_id);
  std::vector<Measurement> out;
  while (s.step()) out.push_back({s.text(0), s.text(1), s.text(2), s.text(3), s.real(4), s.text(5)});
  return out;
}

void Store::add_assessment(const AssessmentRow& a) {
  Stmt s(*stmts_, "INSERT INTO assessments(visit_id, container_id, time_s, available_water_pct, "
              "band, confidence, detail) VALUES(?,?,?,?,?,?,?)");
  s.bind(1, a.visit_id).bind(2, a.container_id).bind(3, a.time_s).bind(4, a.available_water_pct);
  s.bind(5, a.band).bind(6, a.confidence).bind(7, a.detail_json);
  s.run();
}

std::vector<AssessmentRow> Store::assessments(const std::string& container_id) const {
  Stmt s(*stmts_, "SELECT visit_id, container_id, time_s, available_water_pct, band, confidence, "
              "detail FROM assessments WHERE container_id=? ORDER BY time_s");
  s.bind(1, container_id);
  std::vector<AssessmentRow> out;
  while (s.step()) {
    out.push_back({s.text(0), s.text(1), s.real(2), s.real(3), s.text(4), s.real(5), s.text(6)});
  }
  return out;
}

void Store::add_decision(const std::string& visit_id, const std::string& container_id,
                         double time_s, bool irrigate, double volume_l, double depletion_mm,
                         const std::string& reason) {
  Stmt s(*stmts_, "INSERT INTO decisions(visit_id, container_id, time_s, irrigate, volume_l, "
              "depletion_mm, reason) VALUES(?,?,?,?,?,?,?)");
  s.bind(1, visit_id).bind(2, container_id).bind(3, time_s).bind(4, irrigate ? 1 : 0);
  s.bind(5, volume_l).bind(6, depletion_mm).bind(7, reason);
  s.run();
}

void Store::upsert_mission(const std::string& id, const std::string& visit_id,
                           const std::string& type, const std::string& container_id,
                           const std::string& state, const std::string& reason) {
  Stmt s(*stmts_, "INSERT INTO missions(id, visit_id, type, container_id, state, reason) "
              "VALUES(?,?,?,?,?,?) ON CONFLICT(id) DO UPDATE SET state=excluded.state, "
              "reason=excluded.reason, updated=CURRENT_TIMESTAMP");
  s.bind(1, id).bind(2, visit_id).bind(3, type).bind(4, container_id).bind(5, state).bind(6, reason);
  s.run();
}

std::vector<MissionRow> Store::missions(const std::string& visit_id) const {
  Stmt s(*stmts_, "SELECT id, visit_id, type, state, reason FROM missions WHERE visit_id=? "
              "ORDER BY rowid");
  s.bind(1, visit_id);
  std::vector<MissionRow> out;
  while (s.step()) out.push_back({s.text(0), s.text(1), s.text(2), s.text(3), s.text(4)});
  return out;
}

std::optional<DecisionRow> Store::decision(const std::string& visit_id) const {
  Stmt s(*stmts_, "SELECT visit_id, time_s, irrigate, volume_l, reason FROM decisions "
              "WHERE visit_id=? ORDER BY id DESC LIMIT 1");
  s.bind(1, visit_id);
  if (!s.step()) return std::nullopt;
  return DecisionRow{s.text(0), s.real(1), s.integer(2) != 0, s.real(3), s.text(4)};
}

bool Store::add_operator_command(const OperatorRow& r) {
  Stmt s(*stmts_, "INSERT OR IGNORE INTO operator_commands(command_id, action, container_id, "
              "volume_l, hours, source, status, reason, time_s, visit_id) "
              "VALUES(?,?,?,?,?,?,?,?,?,?)");
  s.bind(1, r.command_id).bind(2, r.action).bind(3, r.container_id).bind(4, r.volume_l);
  s.bind(5, r.hours).bind(6, r.source).bind(7, r.status).bind(8, r.reason).bind(9, r.time_s);
  s.bind(10, r.visit_id);
  s.run();
  return sqlite3_changes(db_) > 0;
}

void Store::update_operator_command(const std::string& command_id, const std::string& status,
                                    const std::string& reason, const std::string& visit_id) {
  Stmt s(*stmts_, "UPDATE operator_commands SET status=?, reason=?, visit_id=? WHERE command_id=?");
  s.bind(1, status).bind(2, reason).bind(3, visit_id).bind(4, command_id);
  s.run();
}

namespace {
constexpr const char* kOperatorColumns =
    "SELECT command_id, action, container_id, volume_l, hours, source, status, reason, time_s, "
    "visit_id FROM operator_commands ";
OperatorRow operator_row_from(const Stmt& s) {
  return {s.text(0), s.text(1), s.text(2), s.real(3), s.real(4),
          s.text(5), s.text(6), s.text(7), s.real(8), s.text(9)};
}
}  // namespace

std::optional<OperatorRow> Store::operator_command(const std::string& command_id) const {
  const std::string sql = std::string(kOperatorColumns) + "WHERE command_id=?";
  Stmt s(*stmts_, sql.c_str());
  s.bind(1, command_id);
  if (!s.step()) return std::nullopt;
  return operator_row_from(s);
}

std::vector<OperatorRow> Store::operator_commands(const std::string& container_id) const {
  const std::string sql =
      std::string(kOperatorColumns) +
      (container_id.empty() ? "ORDER BY rowid" : "WHERE container_id=? ORDER BY rowid");
  Stmt s(*stmts_, sql.c_str());
  if (!container_id.empty()) s.bind(1, container_id);
  std::vector<OperatorRow> out;
  while (s.step()) out.push_back(operator_row_from(s));
  return out;
}

std::vector<IrrigationRow> Store::visit_irrigations(const std::string& visit_id) const {
  Stmt s(*stmts_, "SELECT command_id, visit_id, container_id, volume_l, status, reason, time_s "
              "FROM irrigations WHERE visit_id=? ORDER BY rowid");
  s.bind(1, visit_id);
  std::vector<IrrigationRow> out;
  while (s.step()) {
    out.push_back({s.text(0), s.text(1), s.text(2), s.real(3), s.text(4), s.text(5), s.real(6)});
  }
  return out;
}

void Store::upsert_irrigation(const IrrigationRow& r) {
  Stmt s(*stmts_, "INSERT INTO irrigations(command_id, visit_id, container_id, volume_l, status, "
              "reason, time_s) VALUES(?,?,?,?,?,?,?) ON CONFLICT(command_id) DO UPDATE SET "
              "status=excluded.status, reason=excluded.reason, volume_l=excluded.volume_l");
  s.bind(1, r.command_id).bind(2, r.visit_id).bind(3, r.container_id).bind(4, r.volume_l);
  s.bind(5, r.status).bind(6, r.reason).bind(7, r.time_s);
  s.run();
}

bool Store::add_drainage(const DrainageRow& d) {
  Stmt s(*stmts_, "INSERT OR IGNORE INTO drainage(command_id, container_id, drained_l, sigma_l, "
              "overflowed, time_s) VALUES(?,?,?,?,?,?)");
  s.bind(1, d.command_id).bind(2, d.container_id).bind(3, d.drained_l).bind(4, d.sigma_l);
  s.bind(5, d.overflowed ? 1 : 0).bind(6, d.time_s);
  s.run();
  return sqlite3_changes(db_) > 0;
}

namespace {
constexpr const char* kDrainageColumns =
    "SELECT command_id, container_id, drained_l, sigma_l, overflowed, time_s, "
    "anchor_sigma_pct, err_probe, err_feel, err_appearance FROM drainage ";

double real_or_nan(const Stmt& s, int c) {
  return s.is_null(c) ? std::numeric_limits<double>::quiet_NaN() : s.real(c);
}

DrainageRow drainage_from(const Stmt& s) {
  DrainageRow d{s.text(0), s.text(1), s.real(2), s.real(3), s.integer(4) != 0, s.real(5)};
  d.anchor_sigma_pct = real_or_nan(s, 6);
  for (int m = 0; m < 3; ++m) d.error_pct[static_cast<std::size_t>(m)] = real_or_nan(s, 7 + m);
  return d;
}
}  // namespace

std::optional<DrainageRow> Store::drainage(const std::string& command_id) const {
  Stmt s(*stmts_, (std::string(kDrainageColumns) + "WHERE command_id=?").c_str());
  s.bind(1, command_id);
  if (!s.step()) return std::nullopt;
  return drainage_from(s);
}

void Store::set_drainage_anchor(const DrainageRow& d) {
  Stmt s(*stmts_, "UPDATE drainage SET anchor_sigma_pct=?, err_probe=?, err_feel=?, "
              "err_appearance=? WHERE command_id=?");
  const auto bind_or_null = [&s](int i, double v) {
    if (std::isfinite(v)) {
      s.bind(i, v);
    } else {
      s.bind_null(i);
    }
  };
  bind_or_null(1, d.anchor_sigma_pct);
  for (int m = 0; m < 3; ++m) bind_or_null(2 + m, d.error_pct[static_cast<std::size_t>(m)]);
  s.bind(5, d.command_id);
  s.run();
}

void Store::save_innovation_scatter(const InnovationScatterRow& r) {
  Stmt s(*stmts_, "INSERT OR REPLACE INTO innovation_scatter(container_id, modality, n, weight, "
              "sum, time_s) VALUES(?,?,?,?,?,?)");
  s.bind(1, r.container_id).bind(2, r.modality).bind(3, r.n).bind(4, r.weight).bind(5, r.sum);
  s.bind(6, r.time_s);
  s.run();
}

std::vector<InnovationScatterRow> Store::innovation_scatter() const {
  Stmt s(*stmts_, "SELECT container_id, modality, n, weight, sum, time_s FROM innovation_scatter "
              "ORDER BY container_id, modality");
  std::vector<InnovationScatterRow> out;
  while (s.step()) {
    out.push_back({s.text(0), s.integer(1), s.integer(2), s.real(3), s.real(4), s.real(5)});
  }
  return out;
}

std::vector<DrainageRow> Store::drainage_anchors() const {
  Stmt s(*stmts_, (std::string(kDrainageColumns) +
               "WHERE anchor_sigma_pct IS NOT NULL ORDER BY time_s, command_id")
                  .c_str());
  std::vector<DrainageRow> out;
  while (s.step()) out.push_back(drainage_from(s));
  return out;
}

std::optional<IrrigationRow> Store::irrigation(const std::string& command_id) const {
  Stmt s(*stmts_, "SELECT command_id, visit_id, container_id, volume_l, status, reason, time_s "
              "FROM irrigations WHERE command_id=?");
  s.bind(1, command_id);
  if (!s.step()) return std::nullopt;
  return IrrigationRow{s.text(0), s.text(1), s.text(2), s.real(3), s.text(4), s.text(5), s.real(6)};
}

std::vector<IrrigationRow> Store::irrigations(const std::string& container_id) const {
  Stmt s(*stmts_, container_id.empty()
                  ? "SELECT command_id, visit_id, container_id, volume_l, status, reason, time_s "
                    "FROM irrigations ORDER BY time_s"
                  : "SELECT command_id, visit_id, container_id, volume_l, status, reason, time_s "
                    "FROM irrigations WHERE container_id=? ORDER BY time_s");
  if (!container_id.empty()) s.bind(1, container_id);
  std::vector<IrrigationRow> out;
  while (s.step()) {
    out.push_back({s.text(0), s.text(1), s.text(2), s.real(3), s.text(4), s.text(5), s.real(6)});
  }
  return out;
}

double Store::applied_litres() const {
  Stmt s(*stmts_, "SELECT COALESCE(SUM(volume_l), 0) FROM irrigations WHERE status='applied'");
  return s.step() ? s.real(0) : 0.0;
}

void Store::save_offset(const OffsetRow& r) {
  Stmt s(*stmts_, "INSERT INTO modality_offsets(container_id, modality, offset_pct, variance_pct2, "
              "updates, time_s, scatter_ratio_sum) VALUES(?,?,?,?,?,?,?) ON CONFLICT("
              "container_id, modality) DO UPDATE SET offset_pct=excluded.offset_pct, "
              "variance_pct2=excluded.variance_pct2, updates=excluded.updates, "
              "time_s=excluded.time_s, scatter_ratio_sum=excluded.scatter_ratio_sum");
  s.bind(1, r.container_id).bind(2, r.modality).bind(3, r.offset_pct).bind(4, r.variance_pct2);
  s.bind(5, r.updates).bind(6, r.time_s).bind(7, r.scatter_ratio_sum);
  s.run();
}

std::vector<OffsetRow> Store::offsets(const std::string& container_id) const {
  Stmt s(*stmts_, "SELECT container_id, modality, offset_pct, variance_pct2, updates, time_s, "
              "scatter_ratio_sum FROM modality_offsets WHERE container_id=? ORDER BY modality");
  s.bind(1, container_id);
  std::vector<OffsetRow> out;
  while (s.step()) {
    out.push_back(
        {s.text(0), s.text(1), s.real(2), s.real(3), s.integer(4), s.real(5), s.real(6)});
  }
  return out;
}

void Store::save_refit(const RefitRow& r) {
  Stmt s(*stmts_, "INSERT OR REPLACE INTO texture_refits(texture, modality, j00, j01, j11, h0, h1, "
              "updates, residual2_sum, anchor2_sum, time_s) VALUES(?,?,?,?,?,?,?,?,?,?,?)");
  s.bind(1, r.texture).bind(2, r.modality).bind(3, r.j00).bind(4, r.j01).bind(5, r.j11);
  s.bind(6, r.h0).bind(7, r.h1).bind(8, r.updates).bind(9, r.residual2_sum);
  s.bind(10, r.anchor2_sum).bind(11, r.time_s);
  s.run();
}

std::vector<RefitRow> Store::refits() const {
  Stmt s(*stmts_, "SELECT texture, modality, j00, j01, j11, h0, h1, updates, residual2_sum, "
              "anchor2_sum, time_s FROM texture_refits ORDER BY texture, modality");
  std::vector<RefitRow> out;
  while (s.step()) {
    out.push_back({s.text(0), s.text(1), s.real(2), s.real(3), s.real(4), s.real(5), s.real(6),
                   s.integer(7), s.real(8), s.real(9), s.real(10)});
  }
  return out;
}

void Store::save_canopy(const CanopyRow& r) {
  Stmt s(*stmts_, "INSERT OR REPLACE INTO canopies(container_id, request_id, cover_frac, height_m, "
              "kc, time_s) VALUES(?,?,?,?,?,?)");
  s.bind(1, r.container_id).bind(2, r.request_id).bind(3, r.cover_frac).bind(4, r.height_m);
  s.bind(5, r.kc).bind(6, r.time_s);
  s.run();
}

std::optional<CanopyRow> Store::canopy(const std::string& container_id) const {
  Stmt s(*stmts_, "SELECT container_id, request_id, cover_frac, height_m, kc, time_s FROM canopies "
              "WHERE container_id=?");
  s.bind(1, container_id);
  if (!s.step()) return std::nullopt;
  return CanopyRow{s.text(0), s.text(1), s.real(2), s.real(3), s.real(4), s.real(5)};
}

void Store::save_et_scale(const EtScaleRow& r) {
  Stmt s(*stmts_, "INSERT OR REPLACE INTO et_scales(container_id, scale, variance, updates, time_s) "
              "VALUES(?,?,?,?,?)");
  s.bind(1, r.container_id).bind(2, r.scale).bind(3, r.variance).bind(4, r.updates);
  s.bind(5, r.time_s);
  s.run();
}

std::optional<EtScaleRow> Store::et_scale(const std::string& container_id) const {
  Stmt s(*stmts_, "SELECT container_id, scale, variance, updates, time_s FROM et_scales "
              "WHERE container_id=?");
  s.bind(1, container_id);
  if (!s.step()) return std::nullopt;
  return EtScaleRow{s.text(0), s.real(1), s.real(2), s.integer(3), s.real(4)};
}

void Store::save_filter(const std::string& container_id, const std::string& state,
                        double time_s) {
  Stmt s(*stmts_, "INSERT OR REPLACE INTO container_filters(container_id, state, time_s) "
              "VALUES(?,?,?)");
  s.bind(1, container_id).bind(2, state).bind(3, time_s);
  s.run();
}

std::optional<std::string> Store::filter(const std::string& container_id) const {
  Stmt s(*stmts_, "SELECT state FROM container_filters WHERE container_id=?");
  s.bind(1, container_id);
  if (!s.step()) return std::nullopt;
  return s.text(0);
}

void Store::add_water_sample(const std::string& container_id, const WaterSample& w) {
  Stmt s(*stmts_, "INSERT OR REPLACE INTO water_log(container_id, time_s, depletion_mm, sigma_mm) "
              "VALUES(?,?,?,?)");
  s.bind(1, container_id).bind(2, w.time_s).bind(3, w.depletion_mm).bind(4, w.sigma_mm);
  s.run();
}

std::vector<Store::WaterSample> Store::water_samples(const std::string& container_id) const {
  Stmt s(*stmts_, "SELECT time_s, depletion_mm, sigma_mm FROM water_log WHERE container_id=? "
              "ORDER BY time_s");
  s.bind(1, container_id);
  std::vector<WaterSample> out;
  while (s.step()) out.push_back({s.real(0), s.real(1), s.real(2)});
  return out;
}

}  // namespace iwm::scheduler
