#pragma once
// Human views of the scheduler's database: the status table, a container's history, the plan
// and the Markdown report of a run. Pure: read from the Store.

#include <string>
#include <vector>

#include "iwm/scheduler/scheduler.hpp"
#include "iwm/scheduler/store.hpp"

namespace iwm::scheduler {

/// The simulated world's truth of one container at one time. Simulation only: read from the
/// truth.csv an outside observer (iwm_graph_eval) recorded; the scheduler never sees it while
/// it decides, the report only draws it beside the belief.
struct TruthPoint {
  std::string container_id;
  double time_s = 0.0;
  double available_water_pct = 0.0;
};
/// Reads "container_id,time_s,available_water_pct[,...]" (header skipped). Throws
/// std::runtime_error naming the file and line of a malformed row.
std::vector<TruthPoint> read_truth_csv(const std::string& path);

std::string status_table(const Scheduler& s);
std::string history_table(const Store& store, const std::string& container_id);
std::string plan_table(const Scheduler& s, double now_s, double horizon_s);
/// PNG, one panel per container: the believed depletion D_r (mm) and D_r + sigma over time,
/// RAW and TAW, each assessment (as the depletion it implies) and each irrigation (a vertical
/// bar of the mm it added). Returns false when there is nothing to plot or writing failed.
/// With `truth`, the world's true depletion is drawn too (black).
bool write_water_plot(const Scheduler& s, const Store& store, const std::string& path,
                      const std::vector<TruthPoint>& truth = {});
/// Markdown: the summary line, the containers, every visit with its measurements,
/// assessments and irrigations; `plot_file` (relative to the report) is shown when not empty.
/// With `truth`, each visit's true available water and the assessment's error are shown.
std::string markdown_report(const Scheduler& s, const Store& store, const std::string& title,
                            const std::string& plot_file = "",
                            const std::vector<TruthPoint>& truth = {});

}  // namespace iwm::scheduler
