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
/// PNG, one panel per container: the believed depletion D_r (mm) and D_r + sigma over time,
/// RAW and TAW, each assessment (as the depletion it implies) and each irrigation (a vertical
/// bar of the mm it added). Returns false when there is nothing to plot or writing failed.
bool write_water_plot(const Scheduler& s, const Store& store, const std::string& path);
/// Markdown: the summary line, the containers, every visit with its measurements,
/// assessments and irrigations; `plot_file` (relative to the report) is shown when not empty.
std::string markdown_report(const Scheduler& s, const Store& store, const std::string& title,
                            const std::string& plot_file = "");

}  // namespace iwm::scheduler
