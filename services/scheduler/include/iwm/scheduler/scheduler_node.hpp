#pragma once
// The scheduler on DDS: runs visits (the Visit state machine) against the graph, publishes
// assessments, container status and the plan. Samples from DDS are converted to visit events
// in the listener threads and queued; one thread owns the Scheduler, the Visit and the store.

#include <memory>
#include <string>

#include "iwm/common/cli.hpp"
#include "iwm/scheduler/scheduler.hpp"

namespace iwm::scheduler {

struct RunOptions {
  int max_visits = 0;            ///< stop after this many finished visits (0: run until SIGTERM)
  double max_sim_days = 0;       ///< stop when the simulated clock passes this day (0: never)
  double wait_for_graph_s = 60;  ///< how long to wait for the executors to match
  std::string report_path;       ///< Markdown summary written at the end ("" for none)
  bool progress = true;          ///< human progress lines on stdout
};

/// Summary of a run (also what the report shows).
struct RunSummary {
  int visits = 0;
  int completed = 0;
  int failed = 0;
  double water_l = 0;
  std::string first_failure;
};

class SchedulerNode {
 public:
  SchedulerNode(const common::ServiceOptions& opts, const common::Params& params,
                common::Greenhouse gh);
  ~SchedulerNode();
  /// Runs until a stop condition or shutdown; returns the summary.
  RunSummary run(const RunOptions& run);
  /// True when the health watchdog stopped the run for a restart (main exits with
  /// dds::kWatchdogExitCode).
  bool restart_requested() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace iwm::scheduler
