#include "iwm/ugv/ugv.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace iwm::ugv {

const char* mission_type_name(MissionType t) {
  switch (t) {
    case MissionType::Fetch:
      return "FETCH";
    case MissionType::Return:
      return "RETURN";
    case MissionType::Irrigate:
      return "IRRIGATE";
  }
  return "?";
}

const char* mission_state_name(MissionState s) {
  switch (s) {
    case MissionState::Accepted:
      return "ACCEPTED";
    case MissionState::Active:
      return "ACTIVE";
    case MissionState::Succeeded:
      return "SUCCEEDED";
    case MissionState::Failed:
      return "FAILED";
    case MissionState::Rejected:
      return "REJECTED";
  }
  return "?";
}

double path_length(const Eigen::Vector2d& a, const Eigen::Vector2d& b, PathMetric metric) {
  const Eigen::Vector2d d = b - a;
  return metric == PathMetric::Manhattan ? d.cwiseAbs().sum() : d.norm();
}

Eigen::Vector2d point_along(const Eigen::Vector2d& a, const Eigen::Vector2d& b, PathMetric metric,
                            double s) {
  const double len = path_length(a, b, metric);
  if (len <= 0.0 || s >= len) return b;
  if (s <= 0.0) return a;
  if (metric == PathMetric::Euclidean) return a + (b - a) * (s / len);
  const double dx = std::abs(b.x() - a.x());
  if (s <= dx) return {a.x() + std::copysign(s, b.x() - a.x()), a.y()};
  return {b.x(), a.y() + std::copysign(s - dx, b.y() - a.y())};
}

// ---------------------------------------------------------------- SimulatedBackend

SimulatedBackend::SimulatedBackend(Eigen::Vector2d start, PathMetric metric, double speed,
                                   FailureParams failures)
    : metric_(metric),
      speed_(speed),
      failures_(std::move(failures)),
      rng_(failures_.seed),
      position_(start) {
  if (!(speed_ > 0.0)) throw std::invalid_argument("SimulatedBackend: speed must be > 0");
}

double SimulatedBackend::draw() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }

void SimulatedBackend::start(const std::string& mission_id, const std::vector<Segment>& segments,
                             const std::string& target_slot) {
  segments_ = segments;
  segment_ = 0;
  segment_t_ = 0.0;
  elapsed_s_ = 0.0;
  total_s_ = 0.0;
  plan_start_ = position_;
  for (const auto& s : segments_) total_s_ += s.duration_s;
  // Two draws per plan, always, so the failure sequence depends only on the seed and the
  // number of missions.
  const double u_block = draw();
  const double u_stall = draw();
  const bool drives = std::any_of(segments_.begin(), segments_.end(),
                                  [](const Segment& s) { return s.kind == Segment::Kind::Drive; });
  blocked_ = drives && ((!target_slot.empty() && failures_.blocked_slots.count(target_slot)) ||
                        u_block < failures_.blocked_probability);
  stalled_ = !blocked_ && u_stall < failures_.stall_probability;
  block_at_s_ = 0.0;
  if (blocked_) {
    // Detected half-way along the first drive.
    double t = 0.0;
    for (const auto& s : segments_) {
      if (s.kind == Segment::Kind::Drive) {
        block_at_s_ = t + 0.5 * s.duration_s;
        break;
      }
      t += s.duration_s;
    }
  }
}

BackendResult SimulatedBackend::step(double dt) {
  if (stalled_) {
    elapsed_s_ += dt;
    return BackendResult::Stalled;
  }
  while (dt > 0.0 && segment_ < segments_.size()) {
    const Segment& seg = segments_[segment_];
    double take = std::min(dt, seg.duration_s - segment_t_);
    if (blocked_) take = std::min(take, std::max(0.0, block_at_s_ - elapsed_s_));
    if (seg.kind == Segment::Kind::Drive && seg.duration_s > 0.0) {
      const double len = path_length(seg.from, seg.to, metric_);
      const Eigen::Vector2d next =
          point_along(seg.from, seg.to, metric_, len * (segment_t_ + take) / seg.duration_s);
      odometry_m_ += path_length(position_, next, metric_);
      position_ = next;
    }
    segment_t_ += take;
    elapsed_s_ += take;
    dt -= take;
    if (blocked_ && elapsed_s_ >= block_at_s_) {
      blocked_ = false;
      return BackendResult::Blocked;
    }
    if (segment_t_ >= seg.duration_s) {
      if (seg.kind == Segment::Kind::Drive) position_ = seg.to;
      ++segment_;
      segment_t_ = 0.0;
    }
  }
  return segment_ >= segments_.size() ? BackendResult::Done : BackendResult::Running;
}

void SimulatedBackend::abort_to_start() {
  const Eigen::Vector2d from = position_;
  const Eigen::Vector2d to = plan_start_;
  const double len = path_length(from, to, metric_);
  segments_ = {Segment{Segment::Kind::Drive, from, to, len / speed_}};
  segment_ = 0;
  segment_t_ = 0.0;
  elapsed_s_ = 0.0;
  total_s_ = segments_[0].duration_s;
  blocked_ = false;
  stalled_ = false;
}

double SimulatedBackend::progress() const {
  if (total_s_ <= 0.0) return segment_ >= segments_.size() ? 1.0 : 0.0;
  return std::clamp(elapsed_s_ / total_s_, 0.0, 1.0);
}

// ---------------------------------------------------------------- UgvCore

UgvCore::UgvCore(const common::Greenhouse& gh, UgvParams params,
                 std::unique_ptr<UgvBackend> backend)
    : gh_(gh), params_(std::move(params)), backend_(std::move(backend)), place_("home") {
  if (!backend_) throw std::invalid_argument("UgvCore: no backend");
  if (params_.capacity < 1) throw std::invalid_argument("UgvCore: capacity must be >= 1");
  if (!(params_.speed_m_per_s > 0.0) || !(params_.pump_l_per_min > 0.0)) {
    throw std::invalid_argument("UgvCore: speed and pump rate must be > 0");
  }
  for (const auto& c : gh_.containers) location_[c.id] = c.slot;
}

UgvCore::Where UgvCore::where() const {
  Where w;
  w.place = place_;
  w.carrying = carrying_;
  w.location = location_;
  w.fetched_from = fetched_from_;
  w.odometry_m = backend_->odometry_m();
  return w;
}

std::optional<std::string> UgvCore::restore(const Where& w) {
  if (active_ || !queue_.empty()) return std::string("missions are queued or running");
  const bool place_ok = w.place == "home" || w.place == "workstation" ||
                        gh_.layout.slots.count(w.place) != 0;
  if (!place_ok) return "unknown place '" + w.place + "'";
  if (static_cast<int>(w.carrying.size()) > params_.capacity) {
    return "carries " + std::to_string(w.carrying.size()) + " containers, capacity " +
           std::to_string(params_.capacity);
  }
  for (const auto& id : w.carrying) {
    if (location_.count(id) == 0) return "carries unknown container '" + id + "'";
  }
  for (const auto& [id, where] : w.location) {
    if (location_.count(id) == 0) return "unknown container '" + id + "'";
    if (where != "ugv" && gh_.layout.slots.count(where) == 0) {
      return "container '" + id + "' in unknown slot '" + where + "'";
    }
  }
  place_ = w.place;
  carrying_ = w.carrying;
  for (const auto& [id, where] : w.location) location_[id] = where;
  fetched_from_ = w.fetched_from;
  backend_->restore_position(slot_position(place_), w.odometry_m);
  return std::nullopt;
}

Eigen::Vector2d UgvCore::slot_position(const std::string& slot) const {
  if (slot == "workstation") return gh_.layout.workstation;
  if (slot == "home") return gh_.layout.ugv_home;
  return gh_.layout.slots.at(slot);
}

std::string UgvCore::location_name() const {
  if (active_ && !aborting_ && active_->mission.type != MissionType::Irrigate) return "in_transit";
  if (active_ && aborting_) return "in_transit";
  return place_;
}

std::string UgvCore::container_location(const std::string& id) const {
  auto it = location_.find(id);
  return it == location_.end() ? "" : it->second;
}

std::optional<std::string> UgvCore::check_volume(double v) const {
  if (!std::isfinite(v)) return std::string("volume is not a finite number");
  if (v < 0.0) return std::string("negative volume");
  if (v > params_.max_volume_l) {
    std::ostringstream o;
    o << "volume " << v << " l above max_volume_l " << params_.max_volume_l;
    return o.str();
  }
  return std::nullopt;
}

std::optional<std::string> UgvCore::validate_static(const Mission& m) const {
  if (m.id.empty()) return std::string("empty mission id");
  if (m.container_id.empty()) return std::string("no container id");
  if (gh_.find(m.container_id) == nullptr) return "unknown container '" + m.container_id + "'";
  if (!m.slot.empty() && gh_.layout.slots.count(m.slot) == 0) {
    return "unknown slot '" + m.slot + "'";
  }
  if (m.type == MissionType::Irrigate) {
    if (auto v = check_volume(m.volume_l)) return v;
  }
  if (static_cast<int>(queue_.size()) >= params_.queue_limit) return std::string("queue full");
  return std::nullopt;
}

std::optional<std::string> UgvCore::validate_start(const Mission& m) const {
  const bool carried =
      std::find(carrying_.begin(), carrying_.end(), m.container_id) != carrying_.end();
  switch (m.type) {
    case MissionType::Fetch: {
      if (carried) return "already carrying '" + m.container_id + "'";
      if (static_cast<int>(carrying_.size()) >= params_.capacity) {
        return "at capacity (" + std::to_string(params_.capacity) + "), carrying '" +
               carrying_.front() + "'";
      }
      const std::string where = container_location(m.container_id);
      if (!m.slot.empty() && m.slot != where) {
        return "container '" + m.container_id + "' is in slot '" + where + "', not '" + m.slot +
               "'";
      }
      if (gh_.layout.slots.count(where) == 0) {
        return "container '" + m.container_id + "' has no known slot ('" + where + "')";
      }
      return std::nullopt;
    }
    case MissionType::Return: {
      if (!carried) return "not carrying '" + m.container_id + "'";
      std::string slot = m.slot;
      if (slot.empty()) {
        auto it = fetched_from_.find(m.container_id);
        slot = it == fetched_from_.end() ? gh_.find(m.container_id)->slot : it->second;
      }
      if (gh_.layout.slots.count(slot) == 0) return "unknown slot '" + slot + "'";
      for (const auto& [id, loc] : location_) {
        if (id != m.container_id && loc == slot) {
          return "slot '" + slot + "' is occupied by '" + id + "'";
        }
      }
      return std::nullopt;
    }
    case MissionType::Irrigate: {
      if (params_.irrigation_mode == IrrigationMode::Any) return std::nullopt;
      if (!carried) return "not carrying '" + m.container_id + "' (irrigation on the UGV)";
      if (params_.irrigation_mode == IrrigationMode::Workstation && place_ != "workstation") {
        return std::string("irrigation only at the workstation; UGV is at '") + place_ + "'";
      }
      return std::nullopt;
    }
  }
  return std::string("unknown mission type");
}

std::vector<Segment> UgvCore::plan(const Mission& m, std::string* target_slot) const {
  std::vector<Segment> segs;
  Eigen::Vector2d pos = backend_->position();
  auto drive = [&](const Eigen::Vector2d& to) {
    const double len = path_length(pos, to, params_.path);
    if (len > 0.0) {
      segs.push_back({Segment::Kind::Drive, pos, to, len / params_.speed_m_per_s});
    }
    pos = to;
  };
  auto handle = [&] { segs.push_back({Segment::Kind::Handle, pos, pos, params_.handling_s}); };
  switch (m.type) {
    case MissionType::Fetch: {
      const std::string slot = m.slot.empty() ? container_location(m.container_id) : m.slot;
      if (target_slot) *target_slot = slot;
      if (gh_.layout.slots.count(slot) == 0) break;
      drive(gh_.layout.slots.at(slot));
      handle();
      drive(gh_.layout.workstation);
      break;
    }
    case MissionType::Return: {
      std::string slot = m.slot;
      if (slot.empty()) {
        auto it = fetched_from_.find(m.container_id);
        const auto* spec = gh_.find(m.container_id);
        slot = it != fetched_from_.end() ? it->second : (spec ? spec->slot : "");
      }
      if (target_slot) *target_slot = slot;
      if (gh_.layout.slots.count(slot) == 0) break;
      drive(gh_.layout.slots.at(slot));
      handle();
      break;
    }
    case MissionType::Irrigate:
      if (target_slot) target_slot->clear();
      segs.push_back({Segment::Kind::Pump, pos, pos,
                      60.0 * std::max(0.0, m.volume_l) / params_.pump_l_per_min});
      break;
  }
  return segs;
}

double UgvCore::estimate_duration_s(const Mission& m) const {
  double t = 0.0;
  for (const auto& s : plan(m, nullptr)) t += s.duration_s;
  return t;
}

Status UgvCore::status_of(const std::string& key) const {
  Status s;
  s.ugv_id = params_.ugv_id;
  s.location = location_name();
  for (std::size_t i = 0; i < carrying_.size(); ++i) {
    s.carrying += (i ? "," : "") + carrying_[i];
  }
  s.odometry_m = backend_->odometry_m();
  auto it = records_.find(key);
  if (it != records_.end()) {
    s.mission_id = it->second.id;
    s.mission_type = it->second.type;
    s.mission_state = it->second.state;
    s.reason = it->second.reason;
    s.progress = it->second.progress;
  }
  return s;
}

Status UgvCore::status() const {
  if (active_) {
    Status s = status_of(active_->key());
    if (!aborting_) s.progress = backend_->progress();
    return s;
  }
  return status_of(last_key_);
}

std::optional<Status> UgvCore::mission_status(const std::string& id) const {
  if (records_.count(id) == 0) return std::nullopt;
  return status_of(id);
}

void UgvCore::record(const std::string& key, MissionState state, const std::string& reason,
                     double progress) {
  Record& r = records_[key];
  r.state = state;
  r.reason = reason;
  r.progress = progress;
  last_key_ = key;
  changes_.push_back(status_of(key));
  if (state == MissionState::Succeeded || state == MissionState::Failed ||
      state == MissionState::Rejected) {
    // Bounded: the adapter's command ledger is what remembers executed ids for good; the
    // core keeps the last kKeptRecords ends for status and in-process repeats.
    finished_order_.push_back(key);
    while (finished_order_.size() > kKeptRecords) {
      const std::string& old = finished_order_.front();
      if (old != last_key_) records_.erase(old);
      if (old.rfind("cmd:", 0) == 0) command_events_.erase(old.substr(4));
      finished_order_.pop_front();
    }
  }
}

UgvCore::Submitted UgvCore::submit(const Mission& m) {
  if (!m.id.empty()) {
    if (records_.count(m.id) != 0) return {status_of(m.id), true};
  }
  Record rec;
  rec.id = m.id;
  rec.type = m.type;
  rec.container_id = m.container_id;
  rec.volume_l = m.volume_l;
  if (auto why = validate_static(m)) {
    if (m.id.empty()) {
      Status s = status_of("");
      s.mission_type = m.type;
      s.mission_state = MissionState::Rejected;
      s.reason = *why;
      changes_.push_back(s);
      return {s, false};
    }
    records_[m.id] = rec;
    record(m.id, MissionState::Rejected, *why, 0.0);
    if (m.type == MissionType::Irrigate) {
      events_.push_back({m.id, m.container_id, "rejected", *why, m.volume_l});
    }
    return {status_of(m.id), false};
  }
  records_[m.id] = rec;
  record(m.id, MissionState::Accepted, "", 0.0);
  queue_.push_back({m, false});
  return {status_of(m.id), false};
}

UgvCore::IrrigationSubmitted UgvCore::submit_irrigation(const std::string& command_id,
                                                        const std::string& container_id,
                                                        double volume_l) {
  if (auto it = command_events_.find(command_id); it != command_events_.end()) {
    return {it->second, true};
  }
  const std::string key = "cmd:" + command_id;
  if (!command_id.empty() && records_.count(key) != 0) return {std::nullopt, true};
  const Mission m{command_id, MissionType::Irrigate, container_id, "", volume_l};
  auto why = validate_static(m);
  if (command_id.empty()) why = "empty command id";
  if (why) {
    IrrigationEvent e{command_id, container_id, "rejected", *why, volume_l};
    if (!command_id.empty()) command_events_[command_id] = e;
    events_.push_back(e);
    return {e, false};
  }
  Record rec;
  rec.id = command_id;
  rec.type = MissionType::Irrigate;
  rec.from_command = true;
  rec.container_id = container_id;
  rec.volume_l = volume_l;
  records_[key] = rec;
  record(key, MissionState::Accepted, "", 0.0);
  queue_.push_back({m, true});
  return {std::nullopt, false};
}

void UgvCore::start_next() {
  while (!active_ && !queue_.empty()) {
    Job job = queue_.front();
    queue_.pop_front();
    if (auto why = validate_start(job.mission)) {
      active_ = job;
      finish(MissionState::Rejected, *why);
      continue;
    }
    active_ = job;
    aborting_ = false;
    abort_reason_.clear();
    active_elapsed_s_ = 0.0;
    active_target_slot_.clear();
    const auto segs = plan(job.mission, &active_target_slot_);
    backend_->start(job.mission.id, segs, active_target_slot_);
    record(job.key(), MissionState::Active, "", 0.0);
  }
}

void UgvCore::finish(MissionState state, const std::string& reason) {
  const Job job = *active_;
  const Mission& m = job.mission;
  if (state == MissionState::Succeeded) {
    switch (m.type) {
      case MissionType::Fetch:
        fetched_from_[m.container_id] = location_[m.container_id];
        location_[m.container_id] = "ugv";
        carrying_.push_back(m.container_id);
        place_ = "workstation";
        break;
      case MissionType::Return:
        carrying_.erase(std::remove(carrying_.begin(), carrying_.end(), m.container_id),
                        carrying_.end());
        location_[m.container_id] = active_target_slot_;
        fetched_from_.erase(m.container_id);
        place_ = active_target_slot_;
        break;
      case MissionType::Irrigate:
        break;
    }
  }
  active_.reset();
  aborting_ = false;
  record(job.key(), state, reason, state == MissionState::Succeeded ? 1.0 : 0.0);
  if (m.type == MissionType::Irrigate) {
    const char* st = state == MissionState::Succeeded  ? "applied"
                     : state == MissionState::Rejected ? "rejected"
                                                       : "failed";
    IrrigationEvent e{m.id, m.container_id, st, reason,
                      state == MissionState::Succeeded ? m.volume_l : 0.0};
    if (state != MissionState::Succeeded && state != MissionState::Rejected) e.volume_l = 0.0;
    if (state == MissionState::Rejected) e.volume_l = m.volume_l;
    if (job.from_command) command_events_[m.id] = e;
    events_.push_back(e);
  }
}

void UgvCore::step(double dt_s) {
  if (!std::isfinite(dt_s) || dt_s < 0.0) {
    throw std::invalid_argument("UgvCore::step: dt must be finite and >= 0");
  }
  start_next();
  if (!active_) return;
  active_elapsed_s_ += dt_s;
  const BackendResult r = backend_->step(dt_s);
  if (aborting_) {
    if (r == BackendResult::Done) {
      const std::string why = abort_reason_;
      finish(MissionState::Failed, why);
    }
  } else if (r == BackendResult::Done) {
    finish(MissionState::Succeeded, "");
  } else if (r == BackendResult::Blocked) {
    aborting_ = true;
    abort_reason_ = "path to '" + active_target_slot_ + "' blocked";
    backend_->abort_to_start();
  } else if (active_elapsed_s_ > params_.mission_timeout_s) {
    aborting_ = true;
    std::ostringstream o;
    o << "timeout after " << params_.mission_timeout_s << " s"
      << (r == BackendResult::Stalled ? " (stalled)" : "");
    abort_reason_ = o.str();
    backend_->abort_to_start();
  }
  if (!active_) start_next();
}

std::vector<Status> UgvCore::take_status_changes() {
  std::vector<Status> out;
  out.swap(changes_);
  return out;
}

std::vector<IrrigationEvent> UgvCore::take_irrigation_events() {
  std::vector<IrrigationEvent> out;
  out.swap(events_);
  return out;
}

}  // namespace iwm::ugv

namespace iwm::ugv {

std::unique_ptr<UgvBackend> make_ugv_backend(const common::Greenhouse& gh,
                                             const UgvParams& params) {
  if (params.backend == "sim") {
    return std::make_unique<SimulatedBackend>(gh.layout.ugv_home, params.path,
                                              params.speed_m_per_s, params.failures);
  }
  throw std::runtime_error("ugv.backend '" + params.backend + "' is not built (sim)");
}

}  // namespace iwm::ugv
