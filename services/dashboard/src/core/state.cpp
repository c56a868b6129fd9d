#include "iwm/dashboard/state.hpp"

#include <algorithm>
#include <cmath>

namespace iwm::dashboard {

namespace {
constexpr std::size_t kKeptChanges = 1000;
constexpr std::size_t kKeptEvents = 500;
constexpr std::size_t kKeptAssessments = 500;
constexpr std::size_t kKeptTruth = 10000;

template <class T>
void push_bounded(std::deque<T>& d, T v, std::size_t n) {
  d.push_back(std::move(v));
  while (d.size() > n) d.pop_front();
}

double finite_or(double v, double fallback) { return std::isfinite(v) ? v : fallback; }
}  // namespace

std::string band_of(double aw) {
  if (aw < 25.0) return "0-25";
  if (aw < 50.0) return "25-50";
  if (aw < 75.0) return "50-75";
  return "75-100";
}

nlohmann::json to_json(const ContainerLive& c) {
  return {{"id", c.id},
          {"slot", c.slot},
          {"texture", c.texture},
          {"location", c.location},
          {"depletion_mm", finite_or(c.depletion_mm, 0)},
          {"sigma_mm", finite_or(c.sigma_mm, 0)},
          {"taw_mm", c.taw_mm},
          {"raw_mm", c.raw_mm},
          {"available_water_pct", finite_or(c.available_water_pct, 0)},
          {"raw_pct", c.taw_mm > 0 ? 100.0 * (1.0 - c.raw_mm / c.taw_mm) : 0.0},
          {"last_visit_s", c.last_visit_s},
          {"next_due_s", c.next_due_s},
          {"last_irrigation_l", c.last_irrigation_l},
          {"visits", c.visits},
          {"operator_hold", c.operator_hold},
          {"stamp_s", c.stamp_s}};
}

nlohmann::json to_json(const AssessmentLive& a) {
  nlohmann::json m = nlohmann::json::array();
  for (const auto& x : a.modalities) {
    m.push_back({{"modality", x.modality},
                 {"valid", x.valid},
                 {"available_water_pct", finite_or(x.available_water_pct, 0)},
                 {"sigma_pct", finite_or(x.sigma_pct, 0)}});
  }
  return {{"container_id", a.container_id},
          {"visit_id", a.visit_id},
          {"time_s", a.time_s},
          {"available_water_pct", finite_or(a.available_water_pct, 0)},
          {"sigma_pct", finite_or(a.sigma_pct, 0)},
          {"band", a.band},
          {"confidence", finite_or(a.confidence, 0)},
          {"modalities", m}};
}

nlohmann::json to_json(const EventLive& e) {
  return {{"kind", e.kind},           {"id", e.id},         {"container_id", e.container_id},
          {"status", e.status},       {"reason", e.reason}, {"action", e.action},
          {"volume_l", e.volume_l},   {"time_s", e.time_s}};
}

nlohmann::json to_json(const HealthLive& h, bool silent,
                       std::chrono::system_clock::time_point now) {
  const double age = std::chrono::duration<double>(now - h.received).count();
  return {{"service", h.service},
          {"host", h.host},
          {"pid", h.pid},
          {"state", silent ? "silent" : h.state},
          {"reported_state", h.state},
          {"detail", h.detail},
          {"uptime_s", h.uptime_s},
          {"loop_time_ms", h.loop_time_ms},
          {"rejects", h.rejects},
          {"resident_memory_mb", static_cast<double>(h.resident_memory_bytes) / (1024.0 * 1024.0)},
          {"unmatched_peers", h.unmatched_peers},
          {"last_heartbeat_age_s", age}};
}

nlohmann::json to_json(const UgvLive& u) {
  return {{"ugv_id", u.ugv_id},     {"mission_id", u.mission_id}, {"mission_state", u.mission_state},
          {"location", u.location}, {"carrying", u.carrying},     {"reason", u.reason},
          {"progress", u.progress}, {"odometry_m", u.odometry_m}};
}

LiveState::LiveState(std::chrono::seconds silent_after) : silent_after_(silent_after) {}

void LiveState::publish(const std::string& type, const nlohmann::json& data) {
  push_bounded(changes_, Change{++seq_, type, data.dump()}, kKeptChanges);
  changed_.notify_all();
}

void LiveState::on_status(const ContainerLive& c) {
  std::lock_guard<std::mutex> lock(mutex_);
  containers_[c.id] = c;
  now_s_ = std::max(now_s_, c.stamp_s);
  publish("status", to_json(c));
}

void LiveState::on_assessment(const AssessmentLive& a) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto& h = assessment_history_[a.container_id];
  // Transient local replays the latest again on a reconnect: keep each visit once.
  if (!h.empty() && h.back().visit_id == a.visit_id) {
    h.back() = a;
  } else {
    push_bounded(h, a, kKeptAssessments);
  }
  assessments_[a.container_id] = a;
  now_s_ = std::max(now_s_, a.time_s);
  publish("assessment", to_json(a));
}

void LiveState::on_truth(const TruthLive& t) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto& h = truth_[t.container_id];
  if (!h.empty() && t.time_s - h.back().time_s < 1800.0) {
    return;  // the sim publishes often; a chart needs one per half hour
  }
  push_bounded(h, t, kKeptTruth);
  publish("truth", {{"container_id", t.container_id},
                    {"time_s", t.time_s},
                    {"available_water_pct", t.available_water_pct}});
}

void LiveState::on_plan(const std::vector<PlannedLive>& visits, bool paused, double stamp_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  plan_ = visits;
  paused_ = paused;
  now_s_ = std::max(now_s_, stamp_s);
  nlohmann::json v = nlohmann::json::array();
  for (const auto& p : visits) {
    v.push_back({{"container_id", p.container_id}, {"due_s", p.due_s}, {"reason", p.reason}});
  }
  publish("plan", {{"paused", paused}, {"visits", v}, {"now_s", now_s_}});
}

void LiveState::on_health(HealthLive h) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = health_.find(h.service);
  // Heartbeats come once a second: a page hears of a change of state, not of each beat.
  const bool changed = it == health_.end() || it->second.state != h.state ||
                       it->second.detail != h.detail ||
                       it->second.unmatched_peers != h.unmatched_peers;
  const std::string name = h.service;
  health_[name] = std::move(h);
  if (changed) {
    publish("health", to_json(health_[name], false, health_[name].received));
  }
}

void LiveState::on_ugv(const UgvLive& u) {
  std::lock_guard<std::mutex> lock(mutex_);
  ugvs_[u.ugv_id] = u;
  publish("ugv", to_json(u));
}

void LiveState::on_event(const EventLive& e) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& old : events_) {
    if (old.kind == e.kind && old.id == e.id && old.status == e.status) return;  // a replay
  }
  push_bounded(events_, e, kKeptEvents);
  publish("event", to_json(e));
}

std::map<std::string, ContainerLive> LiveState::containers() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return containers_;
}

std::map<std::string, AssessmentLive> LiveState::assessments() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return assessments_;
}

std::vector<AssessmentLive> LiveState::assessments_of(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = assessment_history_.find(id);
  if (it == assessment_history_.end()) return {};
  return {it->second.begin(), it->second.end()};
}

std::vector<TruthLive> LiveState::truth_of(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = truth_.find(id);
  if (it == truth_.end()) return {};
  return {it->second.begin(), it->second.end()};
}

std::optional<TruthLive> LiveState::truth(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = truth_.find(id);
  if (it == truth_.end() || it->second.empty()) return std::nullopt;
  return it->second.back();
}

std::vector<PlannedLive> LiveState::plan() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return plan_;
}

bool LiveState::schedule_paused() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return paused_;
}

std::map<std::string, HealthLive> LiveState::health() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return health_;
}

std::map<std::string, UgvLive> LiveState::ugvs() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return ugvs_;
}

std::vector<EventLive> LiveState::events(const std::string& container_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<EventLive> out;
  for (const auto& e : events_) {
    if (container_id.empty() || e.container_id == container_id) out.push_back(e);
  }
  return out;
}

double LiveState::now_s() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return now_s_;
}

bool LiveState::silent(const HealthLive& h, std::chrono::system_clock::time_point now) const {
  return now - h.received > silent_after_;
}

std::vector<Change> LiveState::changes_after(std::uint64_t after_seq,
                                             std::chrono::milliseconds wait) const {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait_for(lock, wait, [&] { return stopped_ || seq_ > after_seq; });
  std::vector<Change> out;
  if (stopped_ || seq_ <= after_seq) return out;
  if (!changes_.empty() && changes_.front().seq > after_seq + 1) {
    out.push_back(Change{changes_.front().seq - 1, "resync", "{}"});
  }
  for (const auto& c : changes_) {
    if (c.seq > after_seq) out.push_back(c);
  }
  return out;
}

std::uint64_t LiveState::last_seq() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return seq_;
}

void LiveState::stop() {
  std::lock_guard<std::mutex> lock(mutex_);
  stopped_ = true;
  changed_.notify_all();
}

bool LiveState::stopped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stopped_;
}

}  // namespace iwm::dashboard
