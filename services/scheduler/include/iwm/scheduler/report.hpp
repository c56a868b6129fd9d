#pragma once
// Human views of the scheduler's database: the status table, a container's history, the plan
// and the Markdown report of a run. Pure: read from the Store.

#include <string>

#include "iwm/scheduler/scheduler.hpp"
#include "iwm/scheduler/store.hpp"

namespace iwm::scheduler {

std::string status_table(const Scheduler& s);
std::string history_table(const Store& store, const std::string& container_id);
std::string plan_table(const Scheduler& s, double now_s, double horizon_s);
/// Markdown: the summary line, the containers, every visit with its measurements,
/// assessments and irrigations.
std::string markdown_report(const Scheduler& s, const Store& store, const std::string& title);

}  // namespace iwm::scheduler
