#include "iwm/scheduler/planner.hpp"

#include <algorithm>
#include <cmath>
#include <queue>
#include <sstream>

namespace iwm::scheduler {

double Planner::due_s(const WaterBalance& b, double last_visit_s) const {
  const double now = b.state().time_s;
  const double earliest = last_visit_s < 0 ? now : last_visit_s + params_.min_revisit_s;
  if (b.sigma_mm() > params_.max_sigma_mm) return std::max(now, earliest);
  // The belief's sigma keeps growing until the visit; the due time where sigma crosses the
  // bound is approximated by the variance growth rate of the water balance.
  const double reach = b.time_reaching_raw_s(params_.k_sigma);
  return std::max(std::max(reach - params_.lead_s, earliest), now);
}

std::pair<double, std::string> Planner::due(const WaterBalance& b, double last_visit_s) const {
  std::ostringstream why;
  why.precision(3);
  if (b.sigma_mm() > params_.max_sigma_mm) {
    why << "uncertain: sigma " << b.sigma_mm() << " mm > " << params_.max_sigma_mm << " mm";
  } else {
    why << "forecast reaches RAW (" << b.spec().raw_mm() << " mm) at day "
        << b.time_reaching_raw_s(params_.k_sigma) / 86400.0;
  }
  return {due_s(b, last_visit_s), why.str()};
}

std::vector<PlannedVisit> Planner::plan(const std::vector<const WaterBalance*>& beliefs,
                                        const std::vector<double>& last_visit_s, double now_s,
                                        double horizon_s, const VisitDuration& duration) const {
  struct Item {
    double due;
    std::size_t index;
    std::string reason;
    bool operator>(const Item& o) const { return due > o.due || (due == o.due && index > o.index); }
  };
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (std::size_t i = 0; i < beliefs.size(); ++i) {
    auto [d, why] = due(*beliefs[i], last_visit_s[i]);
    queue.push({d, i, std::move(why)});
  }
  std::vector<PlannedVisit> out;
  double cursor = now_s;
  const double end = now_s + horizon_s;
  while (!queue.empty()) {
    Item it = queue.top();
    queue.pop();
    if (it.due > end) break;
    const double start = std::max(cursor, it.due);
    if (start > end) break;
    const auto& b = *beliefs[it.index];
    const std::string& id = b.spec().id;
    out.push_back({id, it.due, start, static_cast<double>(out.size()), it.reason});
    cursor = start + duration(id);
    // Forecast the next visit after a refill at this one: from field capacity, the depletion
    // reaches RAW after RAW / ETc days.
    WaterState refilled;
    refilled.time_s = start;
    refilled.depletion_mm = 0.0;
    refilled.variance_mm2 = 4.0;
    WaterBalance next(b.spec(), water_, refilled);
    const double reach = next.time_reaching_raw_s(params_.k_sigma);
    const double next_due = std::max(reach - params_.lead_s, start + params_.min_revisit_s);
    if (std::isfinite(next_due)) queue.push({next_due, it.index, "revisit after refill"});
  }
  return out;
}

}  // namespace iwm::scheduler
