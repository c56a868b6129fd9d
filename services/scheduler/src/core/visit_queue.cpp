#include "iwm/scheduler/visit_queue.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace iwm::scheduler {

double edf_slack(std::vector<QueueDeadline>& d, double now_s, double period_s,
                 std::vector<LateVisit>* late) {
  std::sort(d.begin(), d.end(), [](const QueueDeadline& a, const QueueDeadline& b) {
    if (a.deadline_s != b.deadline_s) return a.deadline_s < b.deadline_s;
    if (a.depleted_frac != b.depleted_frac) return a.depleted_frac > b.depleted_frac;
    return a.index < b.index;
  });
  double slack = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < d.size(); ++j) {
    const double start = now_s + static_cast<double>(j) * period_s;
    slack = std::min(slack, d[j].deadline_s - start);
    if (late != nullptr && start > d[j].deadline_s) {
      late->push_back({d[j].index, d[j].deadline_s, start});
    }
  }
  return slack;
}

void push_rounds(std::vector<QueueDeadline>& d, std::size_t index, double first_s,
                 double interval_s, double now_s, double horizon_s, double min_interval_s,
                 double depleted_frac) {
  d.push_back({first_s, index, depleted_frac});
  if (!(interval_s > min_interval_s) || !std::isfinite(first_s)) return;
  for (double t = first_s + interval_s; t < now_s + horizon_s; t += interval_s) {
    d.push_back({t, index});
  }
}

}  // namespace iwm::scheduler
