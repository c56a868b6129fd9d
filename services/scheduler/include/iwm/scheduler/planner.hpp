#pragma once
// Which containers the UGV brings, and when. Each container is due when its forecast depletion,
// pessimistic by k_sigma standard deviations, reaches its readily available water less a lead
// time; an uncertain belief (sigma above a bound) is due sooner. The plan then lays the due
// visits one after another on the single workstation/UGV, with each visit's duration from the
// UGV's travel and the service time, and assumes a refill at each visit to forecast the next.
// Pure: no DDS.

#include <functional>
#include <string>
#include <vector>

#include "iwm/scheduler/water_balance.hpp"

namespace iwm::scheduler {

struct PlannerParams {
  double k_sigma = 2.0;              ///< pessimism of the forecast (docs/BENCHMARKS.md, issue 6)
  double lead_s = 9 * 3600.0;        ///< visit this long before the forecast reaches RAW
  double max_sigma_mm = 6.0;         ///< a belief more uncertain than this is due now
  double service_s = 900.0;          ///< workstation time of one visit (capture..irrigate)
  double min_revisit_s = 6 * 3600.0; ///< never revisit sooner than this
};

struct PlannedVisit {
  std::string container_id;
  double due_s = 0;       ///< when it should start
  double start_s = 0;     ///< when the plan can start it (capacity)
  double priority = 0;    ///< lower is sooner
  std::string reason;
};

/// Time of one visit for a container (UGV travel both ways plus service), s.
using VisitDuration = std::function<double(const std::string& container_id)>;

class Planner {
 public:
  /// `water`: the balance parameters used to forecast beyond a planned refill.
  Planner(PlannerParams p, WaterBalanceParams water) : params_(p), water_(water) {}
  const PlannerParams& params() const { return params_; }

  /// When this container should next be visited (simulated s) and why.
  std::pair<double, std::string> due(const WaterBalance& b, double last_visit_s) const;
  /// due(...).first, without composing the reason (the scheduler asks it of every container
  /// whenever a UGV is free).
  double due_s(const WaterBalance& b, double last_visit_s) const;

  /// The plan over [now, now + horizon]: visits in start order, sequenced on one
  /// UGV/workstation. `beliefs` and `last_visit_s` are parallel.
  std::vector<PlannedVisit> plan(const std::vector<const WaterBalance*>& beliefs,
                                 const std::vector<double>& last_visit_s, double now_s,
                                 double horizon_s, const VisitDuration& duration) const;

 private:
  PlannerParams params_;
  WaterBalanceParams water_;
};

}  // namespace iwm::scheduler
