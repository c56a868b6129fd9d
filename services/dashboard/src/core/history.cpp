#include "iwm/dashboard/history.hpp"

#include <algorithm>
#include <cmath>

namespace iwm::dashboard {

namespace {

class Query {
 public:
  Query(sqlite3* db, const char* sql) {
    if (sqlite3_prepare_v2(db, sql, -1, &stmt_, nullptr) != SQLITE_OK) {
      throw HistoryError(std::string("query failed: ") + sqlite3_errmsg(db));
    }
  }
  ~Query() { sqlite3_finalize(stmt_); }
  Query(const Query&) = delete;
  Query& operator=(const Query&) = delete;
  Query& bind(int i, const std::string& v) {
    sqlite3_bind_text(stmt_, i, v.c_str(), -1, SQLITE_TRANSIENT);
    return *this;
  }
  Query& bind(int i, double v) {
    sqlite3_bind_double(stmt_, i, v);
    return *this;
  }
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw HistoryError(std::string("query failed: ") + sqlite3_errstr(rc));
  }
  std::string text(int c) const {
    const auto* t = sqlite3_column_text(stmt_, c);
    return t == nullptr ? std::string() : reinterpret_cast<const char*>(t);
  }
  double real(int c) const { return sqlite3_column_double(stmt_, c); }
  int integer(int c) const { return sqlite3_column_int(stmt_, c); }

 private:
  sqlite3_stmt* stmt_ = nullptr;
};

}  // namespace

HistoryDb::HistoryDb(const std::string& path) : path_(path) {
  const int rc = sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READONLY | SQLITE_OPEN_FULLMUTEX,
                                 nullptr);
  if (rc != SQLITE_OK) {
    const std::string why = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close(db_);
    db_ = nullptr;
    throw HistoryError("cannot open the scheduler's database " + path + " read-only: " + why);
  }
  sqlite3_busy_timeout(db_, 2000);
  try {
    Query q(db_, "SELECT value FROM meta WHERE key='schema_version'");
    if (!q.step()) throw HistoryError("no schema_version");
  } catch (const HistoryError& e) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw HistoryError(path + " is not a scheduler's database (" + e.what() + ")");
  }
}

HistoryDb::~HistoryDb() { sqlite3_close(db_); }

std::map<std::string, std::pair<double, double>> HistoryDb::capacities() const {
  std::map<std::string, std::pair<double, double>> out;
  Query q(db_, "SELECT value FROM meta WHERE key='greenhouse'");
  if (!q.step()) return out;
  try {
    const auto g = nlohmann::json::parse(q.text(0));
    for (const auto& c : g.at("containers")) {
      out[c.at("id").get<std::string>()] = {c.at("taw_mm").get<double>(),
                                            c.at("raw_mm").get<double>()};
    }
  } catch (const std::exception&) {
    out.clear();  // a damaged entry: the live status says the capacities
  }
  return out;
}

std::vector<ContainerRecord> HistoryDb::containers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto cap = capacities();
  Query q(db_, "SELECT id, slot, texture, location, depletion_mm, variance_mm2, belief_time_s, "
               "last_visit_s, last_irrigation_l, visits FROM containers ORDER BY id");
  std::vector<ContainerRecord> out;
  while (q.step()) {
    ContainerRecord r;
    r.id = q.text(0);
    r.slot = q.text(1);
    r.texture = q.text(2);
    r.location = q.text(3);
    r.depletion_mm = q.real(4);
    r.sigma_mm = std::sqrt(std::max(0.0, q.real(5)));
    r.belief_time_s = q.real(6);
    r.last_visit_s = q.real(7);
    r.last_irrigation_l = q.real(8);
    r.visits = q.integer(9);
    if (const auto it = cap.find(r.id); it != cap.end()) {
      r.taw_mm = it->second.first;
      r.raw_mm = it->second.second;
    }
    out.push_back(std::move(r));
  }
  return out;
}

nlohmann::json HistoryDb::water(const std::string& id, double since_s,
                                std::size_t max_points) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto cap = capacities();
  const auto it = cap.find(id);
  const double taw = it == cap.end() ? 0.0 : it->second.first;
  Query q(db_, "SELECT time_s, depletion_mm, sigma_mm FROM water_log WHERE container_id=? AND "
               "time_s>=? ORDER BY time_s");
  q.bind(1, id).bind(2, since_s);
  struct P {
    double t, d, s;
  };
  std::vector<P> all;
  while (q.step()) all.push_back({q.real(0), q.real(1), q.real(2)});
  nlohmann::json out = nlohmann::json::array();
  const std::size_t n = all.size();
  const std::size_t stride = max_points == 0 || n <= max_points ? 1 : (n + max_points - 1) / max_points;
  for (std::size_t i = 0; i < n; i += stride) {
    const auto& p = all[i];
    nlohmann::json j{{"time_s", p.t}, {"depletion_mm", p.d}, {"sigma_mm", p.s}};
    if (taw > 0) {
      j["available_water_pct"] = 100.0 * (1.0 - p.d / taw);
      j["sigma_pct"] = 100.0 * p.s / taw;
    }
    out.push_back(std::move(j));
  }
  return out;
}

nlohmann::json HistoryDb::assessments(const std::string& id, double since_s) const {
  std::lock_guard<std::mutex> lock(mutex_);
  Query q(db_, "SELECT visit_id, time_s, available_water_pct, band, confidence, detail FROM "
               "assessments WHERE container_id=? AND time_s>=? ORDER BY time_s");
  q.bind(1, id).bind(2, since_s);
  nlohmann::json out = nlohmann::json::array();
  while (q.step()) {
    nlohmann::json a{{"visit_id", q.text(0)},
                     {"time_s", q.real(1)},
                     {"available_water_pct", q.real(2)},
                     {"band", q.text(3)},
                     {"confidence", q.real(4)},
                     {"sigma_pct", 0.0},
                     {"modalities", nlohmann::json::array()}};
    try {
      const auto d = nlohmann::json::parse(q.text(5));
      if (d.contains("sigma_pct")) a["sigma_pct"] = d["sigma_pct"];
      if (d.contains("modalities")) a["modalities"] = d["modalities"];
    } catch (const std::exception&) {
      // detail is the scheduler's JSON; a damaged one leaves the modalities out
    }
    out.push_back(std::move(a));
  }
  return out;
}

nlohmann::json HistoryDb::irrigations(const std::string& id, double since_s) const {
  std::lock_guard<std::mutex> lock(mutex_);
  Query q(db_, "SELECT command_id, visit_id, volume_l, status, reason, time_s FROM irrigations "
               "WHERE container_id=? AND time_s>=? ORDER BY time_s");
  q.bind(1, id).bind(2, since_s);
  nlohmann::json out = nlohmann::json::array();
  while (q.step()) {
    out.push_back({{"command_id", q.text(0)},
                   {"visit_id", q.text(1)},
                   {"volume_l", q.real(2)},
                   {"status", q.text(3)},
                   {"reason", q.text(4)},
                   {"time_s", q.real(5)}});
  }
  return out;
}

nlohmann::json HistoryDb::visits(const std::string& id, std::size_t limit) const {
  std::lock_guard<std::mutex> lock(mutex_);
  Query q(db_, "SELECT id, started_s, ended_s, status, reason FROM visits WHERE container_id=? "
               "ORDER BY started_s DESC, rowid DESC LIMIT ?");
  q.bind(1, id).bind(2, static_cast<double>(limit));
  nlohmann::json out = nlohmann::json::array();
  while (q.step()) {
    const std::string vid = q.text(0);
    const double start = q.real(1), end = q.real(2);
    // The steps as the record has them: each measurement, the decision, each irrigation.
    struct Step {
      std::string name, status;
      double t;
    };
    std::vector<Step> steps{{"start (fetch)", "", start}};
    {
      Query m(db_, "SELECT kind, status, time_s FROM measurements WHERE visit_id=? ORDER BY id");
      m.bind(1, vid);
      while (m.step()) steps.push_back({m.text(0), m.text(1), m.real(2)});
    }
    {
      Query d(db_, "SELECT irrigate, volume_l, time_s FROM decisions WHERE visit_id=? ORDER BY id");
      d.bind(1, vid);
      while (d.step()) {
        steps.push_back({"decision", d.integer(0) != 0 ? "irrigate" : "no irrigation", d.real(2)});
      }
    }
    {
      Query i(db_, "SELECT status, volume_l, time_s FROM irrigations WHERE visit_id=? ORDER BY rowid");
      i.bind(1, vid);
      while (i.step()) steps.push_back({"irrigation", i.text(0), i.real(2)});
    }
    if (end >= start) steps.push_back({"end (returned)", q.text(3), end});
    std::stable_sort(steps.begin(), steps.end(),
                     [](const Step& a, const Step& b) { return a.t < b.t; });
    nlohmann::json js = nlohmann::json::array();
    for (std::size_t k = 0; k < steps.size(); ++k) {
      const double dur = k + 1 < steps.size() ? steps[k + 1].t - steps[k].t : 0.0;
      js.push_back({{"step", steps[k].name},
                    {"status", steps[k].status},
                    {"time_s", steps[k].t},
                    {"duration_s", dur}});
    }
    out.push_back({{"visit_id", vid},
                   {"started_s", start},
                   {"ended_s", end},
                   {"duration_s", end >= start ? end - start : 0.0},
                   {"status", q.text(3)},
                   {"reason", q.text(4)},
                   {"steps", js}});
  }
  return out;
}

nlohmann::json HistoryDb::water_used() const {
  std::lock_guard<std::mutex> lock(mutex_);
  Query q(db_, "SELECT container_id, CAST(time_s / 86400 AS INTEGER) AS day, SUM(volume_l), "
               "COUNT(*) FROM irrigations WHERE status='applied' GROUP BY container_id, day "
               "ORDER BY day, container_id");
  std::map<std::string, nlohmann::json> per_container;
  std::map<int, double> per_day;
  double total = 0;
  while (q.step()) {
    const std::string id = q.text(0);
    const int day = q.integer(1);
    const double l = q.real(2);
    auto& c = per_container[id];
    if (c.is_null()) c = {{"container_id", id}, {"total_l", 0.0}, {"irrigations", 0},
                          {"days", nlohmann::json::object()}};
    c["total_l"] = c["total_l"].get<double>() + l;
    c["irrigations"] = c["irrigations"].get<int>() + q.integer(3);
    c["days"][std::to_string(day)] = l;
    per_day[day] += l;
    total += l;
  }
  nlohmann::json pc = nlohmann::json::array();
  for (auto& [id, c] : per_container) pc.push_back(std::move(c));
  nlohmann::json pd = nlohmann::json::array();
  for (const auto& [d, l] : per_day) pd.push_back({{"day", d}, {"litres", l}});
  return {{"season_l", total}, {"per_container", pc}, {"per_day", pd}};
}

nlohmann::json HistoryDb::operator_commands(std::size_t limit) const {
  std::lock_guard<std::mutex> lock(mutex_);
  nlohmann::json out = nlohmann::json::array();
  {
    Query t(db_, "SELECT 1 FROM sqlite_master WHERE type='table' AND name='operator_commands'");
    if (!t.step()) return out;  // a database from before them
  }
  Query q(db_, "SELECT command_id, action, container_id, volume_l, hours, source, status, "
               "reason, time_s, visit_id FROM operator_commands ORDER BY rowid DESC LIMIT ?");
  q.bind(1, static_cast<double>(limit));
  while (q.step()) {
    out.push_back({{"command_id", q.text(0)}, {"action", q.text(1)},
                   {"container_id", q.text(2)}, {"volume_ml", q.real(3) * 1000.0},
                   {"hours", q.real(4)},       {"source", q.text(5)},
                   {"status", q.text(6)},      {"reason", q.text(7)},
                   {"time_s", q.real(8)},      {"visit_id", q.text(9)}});
  }
  return out;
}

}  // namespace iwm::dashboard
