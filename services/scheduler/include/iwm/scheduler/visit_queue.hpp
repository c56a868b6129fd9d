#pragma once
// The workstations' queue of visits, earliest deadline first: whether every container can be
// reached before its deadline when visits start one `period_s` apart from now. The oracle of
// `simulate-season` dispatches by it (deadline: the truth's margin below RAW); the planner's
// capacity check reports by it which containers the queue cannot reach before their belief
// reaches RAW (`at_risk`: the season's JSON, the scheduler node's log and health).

#include <cstddef>
#include <vector>

namespace iwm::scheduler {

struct QueueDeadline {
  double deadline_s = 0;
  std::size_t index = 0;       ///< the caller's container index
  double depleted_frac = 0.0;  ///< D / RAW now: of equal deadlines (both due now) the driest first
};

/// A deadline the queue cannot meet: its position in the queue starts after it.
struct LateVisit {
  std::size_t index = 0;
  double deadline_s = 0, start_s = 0;
};

/// Sorts `d` earliest deadline first and returns the slack before the first must start so
/// that every one starts by its deadline, visits `period_s` apart from `now_s`; adds to `late`
/// (if not null) the deadlines the queue cannot meet.
double edf_slack(std::vector<QueueDeadline>& d, double now_s, double period_s,
                 std::vector<LateVisit>* late);

/// Adds a container's deadlines over [now, now + horizon): the first, then one per refill
/// interval (refilled at its deadline, it is due again a whole interval later), so that the
/// queue counts the visits the next days bring too. An interval not above `min_interval_s`
/// (or a first deadline not finite) adds the first alone.
void push_rounds(std::vector<QueueDeadline>& d, std::size_t index, double first_s,
                 double interval_s, double now_s, double horizon_s, double min_interval_s,
                 double depleted_frac = 0.0);

}  // namespace iwm::scheduler
