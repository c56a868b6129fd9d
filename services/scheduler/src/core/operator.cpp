// The scheduler's side of operators' commands (iwm/operator/command): validated, recorded in
// the store before anything is done, and put into effect through the same paths as the
// scheduler's own decisions (due_now, the visit's decision, the plan).

#include <cmath>
#include <cstdio>
#include <sstream>

#include "iwm/scheduler/scheduler.hpp"

namespace iwm::scheduler {

namespace {

bool container_action(const std::string& a) {
  return a == "visit" || a == "irrigate" || a == "pause" || a == "resume" || a == "skip";
}
bool schedule_action(const std::string& a) {
  return a == "pause_schedule" || a == "resume_schedule";
}
std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof(b), f, v);
  return b;
}

}  // namespace

void Scheduler::load_operator_commands() {
  // The commands in the order they were taken, replayed: the last pause or resume of each
  // container and of the schedule holds; visits not yet run wait again.
  for (const auto& r : store_.operator_commands()) {
    if (r.status == "rejected") continue;
    if (r.action == "pause") paused_.insert(r.container_id);
    if (r.action == "resume") {
      paused_.erase(r.container_id);
      skip_until_s_.erase(r.container_id);
    }
    if (r.action == "skip") skip_until_s_[r.container_id] = r.time_s + r.hours * 3600.0;
    if (r.action == "pause_schedule") schedule_paused_ = true;
    if (r.action == "resume_schedule") schedule_paused_ = false;
    if ((r.action == "visit" || r.action == "irrigate") && r.status == "accepted") {
      operator_visits_.push_back(r);
    }
  }
}

Scheduler::OperatorAnswer Scheduler::take_operator_command(OperatorRow cmd, double now_s) {
  if (cmd.command_id.empty()) return {"rejected", "command_id is empty"};
  if (cmd.command_id.size() > 128 || cmd.source.size() > 256 || cmd.action.size() > 64 ||
      cmd.container_id.size() > 128) {
    return {"rejected", "command_id, action, container_id or source too long"};
  }
  if (const auto before = store_.operator_command(cmd.command_id)) {
    return {"duplicate", "command " + cmd.command_id + " was taken before (" + before->status +
                             (before->reason.empty() ? "" : ": " + before->reason) + ")"};
  }
  cmd.time_s = now_s;
  cmd.visit_id.clear();
  std::string problem;
  const common::ContainerSpec* spec = nullptr;
  if (!container_action(cmd.action) && !schedule_action(cmd.action)) {
    problem = "unknown action '" + cmd.action +
              "' (visit, irrigate, pause, resume, skip, pause_schedule, resume_schedule)";
  } else if (container_action(cmd.action)) {
    spec = gh_.find(cmd.container_id);
    if (spec == nullptr) problem = "unknown container '" + cmd.container_id + "'";
  }
  if (problem.empty() && cmd.action == "irrigate") {
    // At most twice the pot's available water: more only floods the tray.
    const double max_l = 2.0 * spec->litres_for_mm(spec->taw_mm());
    if (!std::isfinite(cmd.volume_l) || cmd.volume_l <= 0.0) {
      problem = "volume must be a positive number of ml";
    } else if (cmd.volume_l > max_l) {
      problem = "volume " + fmt("%.0f", cmd.volume_l * 1000.0) + " ml is more than twice " +
                cmd.container_id + "'s available water (at most " + fmt("%.0f", max_l * 1000.0) +
                " ml)";
    }
  }
  if (problem.empty() && cmd.action == "skip" &&
      (!std::isfinite(cmd.hours) || cmd.hours <= 0.0 || cmd.hours > 30 * 24.0)) {
    problem = "skip needs hours in (0, 720]";
  }
  if (!problem.empty()) {
    // SQLite keeps NaN as NULL, which the table refuses: the reason says what was sent.
    if (!std::isfinite(cmd.volume_l)) cmd.volume_l = 0.0;
    if (!std::isfinite(cmd.hours)) cmd.hours = 0.0;
    cmd.status = "rejected";
    cmd.reason = problem;
    store_.add_operator_command(cmd);
    return {cmd.status, cmd.reason};
  }
  const std::string& id = cmd.container_id;
  if (cmd.action == "visit" || cmd.action == "irrigate") {
    cmd.status = "accepted";
    cmd.reason = paused_.count(id) != 0 ? "waits: " + id + " is paused" : "";
    if (cmd.reason.empty() && schedule_paused_) cmd.reason = "waits: the schedule is paused";
    if (cmd.reason.empty()) cmd.reason = "visit of " + id + " comes next";
  } else {
    cmd.status = "executed";
    if (cmd.action == "pause") {
      paused_.insert(id);
      cmd.reason = id + " is not visited until resumed";
    } else if (cmd.action == "resume") {
      paused_.erase(id);
      skip_until_s_.erase(id);
      cmd.reason = id + " is visited as planned again";
    } else if (cmd.action == "skip") {
      skip_until_s_[id] = now_s + cmd.hours * 3600.0;
      cmd.reason = id + " is not visited before day " + fmt("%.2f", skip_until_s_[id] / 86400.0);
    } else if (cmd.action == "pause_schedule") {
      schedule_paused_ = true;
      cmd.reason = "no visit starts until the schedule is resumed (a running one finishes)";
    } else {
      schedule_paused_ = false;
      cmd.reason = "visits start as planned again";
    }
  }
  // On record before it takes effect anywhere else: a crash after this replays it.
  store_.add_operator_command(cmd);
  if (cmd.status == "accepted") operator_visits_.push_back(cmd);
  return {cmd.status, cmd.reason};
}

std::vector<OperatorRow> Scheduler::take_operator_updates() {
  return std::exchange(operator_updates_, {});
}

const OperatorRow* Scheduler::operator_visit_for(const std::string& container_id) const {
  const OperatorRow* found = nullptr;
  for (const auto& r : operator_visits_) {
    if (r.container_id != container_id) continue;
    if (r.action == "irrigate") return &r;
    if (found == nullptr) found = &r;
  }
  return found;
}

bool Scheduler::operator_blocked(const std::string& container_id, double now_s) const {
  if (paused_.count(container_id) != 0) return true;
  const auto s = skip_until_s_.find(container_id);
  return s != skip_until_s_.end() && now_s < s->second;
}

std::string Scheduler::operator_hold(const std::string& container_id, double now_s) const {
  if (paused_.count(container_id) != 0) return "paused";
  const auto s = skip_until_s_.find(container_id);
  if (s != skip_until_s_.end() && now_s < s->second) {
    return "skipped until day " + fmt("%.2f", s->second / 86400.0);
  }
  if (const auto* r = operator_visit_for(container_id)) {
    return r->action == "irrigate" ? "irrigation of " + fmt("%.0f", r->volume_l * 1000.0) +
                                         " ml requested"
                                   : "visit requested";
  }
  return "";
}

void Scheduler::operator_visit_started(const std::string& visit_id,
                                       const std::string& container_id) {
  for (auto it = operator_visits_.begin(); it != operator_visits_.end();) {
    if (it->container_id != container_id) {
      ++it;
      continue;
    }
    if (it->action == "visit") {
      // A plain visit request is done once its visit starts.
      it->status = "executed";
      it->visit_id = visit_id;
      it->reason = "visit " + visit_id + " started";
      store_.update_operator_command(it->command_id, it->status, it->reason, visit_id);
      operator_updates_.push_back(*it);
      it = operator_visits_.erase(it);
    } else {
      it->visit_id = visit_id;  // the irrigation is executed at the visit's decision
      ++it;
    }
  }
}

void Scheduler::apply_operator_irrigation(const std::string& visit_id,
                                          const std::string& container_id, Decision& d) {
  for (auto it = operator_visits_.begin(); it != operator_visits_.end(); ++it) {
    if (it->container_id != container_id || it->action != "irrigate") continue;
    std::ostringstream why;
    why.precision(3);
    why << "operator command " << it->command_id << " (" << it->source << "): irrigate "
        << it->volume_l * 1000.0 << " ml; the scheduler's own decision was " << d.volume_l
        << " l (" << d.reason << ")";
    d.volume_l = it->volume_l;
    d.reason = why.str();
    it->status = "executed";
    it->visit_id = visit_id;
    it->reason = "visit " + visit_id + " decided to irrigate " + fmt("%.0f", it->volume_l * 1000.0) +
                 " ml";
    store_.update_operator_command(it->command_id, it->status, it->reason, visit_id);
    operator_updates_.push_back(*it);
    operator_visits_.erase(it);
    return;
  }
}

void Scheduler::operator_visit_ended(const std::string& visit_id, const std::string& outcome,
                                     const std::string& reason) {
  // An irrigation whose visit ended before its decision (abandoned: the arm failed, the UGV
  // did not come) is not retried behind the operator's back: it is rejected with the reason.
  for (auto it = operator_visits_.begin(); it != operator_visits_.end();) {
    if (it->visit_id != visit_id) {
      ++it;
      continue;
    }
    it->status = "rejected";
    it->reason = "visit " + visit_id + " " + outcome + " before its decision" +
                 (reason.empty() ? "" : ": " + reason);
    store_.update_operator_command(it->command_id, it->status, it->reason, visit_id);
    operator_updates_.push_back(*it);
    it = operator_visits_.erase(it);
  }
}

}  // namespace iwm::scheduler
