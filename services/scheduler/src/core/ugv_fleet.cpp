#include "iwm/scheduler/ugv_fleet.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace iwm::scheduler {

UgvFleet::UgvFleet(const common::Greenhouse& gh, UgvFleetParams p)
    : gh_(gh), params_(std::move(p)) {
  if (params_.ugvs.empty()) throw std::invalid_argument("the fleet has no UGV");
  for (const auto& id : params_.ugvs) {
    if (id.empty()) throw std::invalid_argument("a fleet member's ugv_id is empty");
    if (!members_.emplace(id, Member{}).second) {
      throw std::invalid_argument("UGV '" + id + "' is named twice in the fleet");
    }
  }
  if (!(params_.ugv_timeout_s > 0.0)) throw std::invalid_argument("ugv_timeout_s must be > 0");
}

bool UgvFleet::observe(const UgvSighting& s, double now_s) {
  auto it = members_.find(s.ugv_id);
  if (it == members_.end()) return false;
  it->second.last = s;
  it->second.last_seen_s = now_s;
  if (it->second.answering) it->second.fresh = true;
  return true;
}

std::vector<UgvFleet::Change> UgvFleet::update(double now_s) {
  std::vector<Change> out;
  for (const auto& id : params_.ugvs) {
    Member& m = members_.at(id);
    const bool heard = m.last_seen_s >= 0.0;
    const double silent = heard ? now_s - m.last_seen_s : 0.0;
    const bool answering = heard && silent <= params_.ugv_timeout_s;
    if (answering == m.answering) continue;
    m.answering = answering;
    // Answering again: what its earlier status said of its load is stale until the next one.
    m.fresh = false;
    out.push_back({id, answering, silent});
  }
  return out;
}

bool UgvFleet::answering(const std::string& id) const {
  auto it = members_.find(id);
  return it != members_.end() && it->second.answering;
}

std::vector<std::string> UgvFleet::answering_ugvs() const {
  std::vector<std::string> out;
  for (const auto& id : params_.ugvs) {
    if (members_.at(id).answering) out.push_back(id);
  }
  return out;
}

bool UgvFleet::fresh(const std::string& id) const {
  auto it = members_.find(id);
  return it != members_.end() && it->second.answering && it->second.fresh;
}

double UgvFleet::drive_m(const Member& m, const std::string& slot) const {
  Eigen::Vector2d from = gh_.layout.ugv_home;
  if (m.last) {
    const std::string& loc = m.last->location;
    if (loc == "workstation" || loc == "in_transit") {
      from = gh_.layout.workstation;
    } else if (auto it = gh_.layout.slots.find(loc); it != gh_.layout.slots.end()) {
      from = it->second;
    }
  }
  Eigen::Vector2d to = gh_.layout.workstation;
  if (auto it = gh_.layout.slots.find(slot); it != gh_.layout.slots.end()) to = it->second;
  return (to - from).cwiseAbs().sum();
}

std::optional<std::string> UgvFleet::choose(const std::string& slot,
                                            const std::set<std::string>& busy) const {
  std::optional<std::string> best;
  double best_m = std::numeric_limits<double>::infinity();
  for (const auto& id : params_.ugvs) {
    const Member& m = members_.at(id);
    if (!m.answering || busy.count(id)) continue;
    if (m.last && (m.last->mission_running || !m.last->carrying.empty())) continue;
    const double d = drive_m(m, slot);
    if (d < best_m) {
      best_m = d;
      best = id;
    }
  }
  return best;
}

std::optional<std::string> UgvFleet::carrier(const std::string& container_id) const {
  for (const auto& id : params_.ugvs) {
    const auto load = carried(id);
    if (std::find(load.begin(), load.end(), container_id) != load.end()) return id;
  }
  return std::nullopt;
}

std::vector<std::string> UgvFleet::carried(const std::string& id) const {
  std::vector<std::string> out;
  auto it = members_.find(id);
  if (it == members_.end() || !it->second.last) return out;
  std::stringstream ss(it->second.last->carrying);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

UgvFleet::Whereabouts UgvFleet::whereabouts(const std::string& container_id) const {
  if (const auto c = carrier(container_id)) return {fresh(*c), fresh(*c) ? *c : ""};
  for (const auto& id : params_.ugvs) {
    if (!fresh(id)) return {};
  }
  return {true, ""};
}

std::vector<UgvFleet::Load> UgvFleet::loads() const {
  std::vector<Load> out;
  for (const auto& id : params_.ugvs) {
    if (!fresh(id)) continue;
    const bool at_ws = members_.at(id).last->location == "workstation";
    for (const auto& c : carried(id)) out.push_back({c, id, at_ws});
  }
  return out;
}

std::optional<UgvSighting> UgvFleet::last(const std::string& id) const {
  auto it = members_.find(id);
  if (it == members_.end()) return std::nullopt;
  return it->second.last;
}

}  // namespace iwm::scheduler
