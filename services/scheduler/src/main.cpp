// iwm_scheduler: the greenhouse brain. Without a subcommand it runs as a DDS service; the
// subcommands read its database for people (status, plan, history).
#include <CLI/CLI.hpp>

#include <fstream>
#include <iostream>

#include "iwm/common/cli.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/scheduler/report.hpp"
#include "iwm/scheduler/scheduler_node.hpp"

using namespace iwm;

int main(int argc, char** argv) {
  CLI::App app{"iwm_scheduler: decides which containers the UGV brings and when, runs each "
               "visit over DDS, and how much to irrigate"};
  common::ServiceOptions opts;
  const auto schema = scheduler::scheduler_schema();
  common::add_service_options(app, opts, schema);
  scheduler::RunOptions run;
  std::string database;
  app.add_option("--visits", run.max_visits, "Stop after this many visits (0: run until stopped)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--days", run.max_sim_days, "Stop at this simulated day (0: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--report", run.report_path, "Write a Markdown report of the run here");
  app.add_option("--database", database, "SQLite database (overrides scheduler.database)");
  app.add_option("--wait-for-graph", run.wait_for_graph_s, "Seconds to wait for the other services")
      ->check(CLI::PositiveNumber);
  auto* status_cmd = app.add_subcommand("status", "Table of every container from the database");
  auto* plan_cmd = app.add_subcommand("plan", "The visit plan from the database's beliefs");
  double horizon_days = 2.0;
  plan_cmd->add_option("--horizon", horizon_days, "Days to plan")->check(CLI::PositiveNumber);
  auto* history_cmd = app.add_subcommand("history", "Visits, assessments and irrigations of one container");
  std::string container;
  history_cmd->add_option("--container", container, "Container id")->required();
  CLI11_PARSE(app, argc, argv);

  try {
    common::init_logging("scheduler", opts.log_level);
    auto params = common::load_config_or_report(schema, opts);
    if (!params) return 2;
    const auto gh = common::load_greenhouse(opts.config_file);
    const std::string db = database.empty() ? params->get_string("database") : database;

    if (*status_cmd || *plan_cmd || *history_cmd) {
      scheduler::Store store(db);
      scheduler::Scheduler s(gh, scheduler::scheduler_params_from(*params), store);
      double now = 0;
      for (const auto& r : store.containers()) now = std::max(now, r.water.time_s);
      s.advance(now);
      if (*status_cmd) std::cout << scheduler::status_table(s);
      if (*plan_cmd) std::cout << scheduler::plan_table(s, now, horizon_days * 86400.0);
      if (*history_cmd) {
        if (gh.find(container) == nullptr) {
          std::cerr << "unknown container '" << container << "'\n";
          return 2;
        }
        std::cout << scheduler::history_table(store, container);
      }
      return 0;
    }

    common::install_shutdown_handlers();
    common::Params p = *params;
    p.set_string("database", db);
    scheduler::SchedulerNode node(opts, p, gh);
    const auto summary = node.run(run);
    if (!run.report_path.empty()) {
      scheduler::Store store(db);
      scheduler::Scheduler s(gh, scheduler::scheduler_params_from(p), store);
      std::ofstream(run.report_path) << scheduler::markdown_report(s, store, "iwm run report");
    }
    std::printf("summary: %d visit(s), %d completed, %d failed, %.3f l irrigated%s%s\n",
                summary.visits, summary.completed, summary.failed, summary.water_l,
                summary.first_failure.empty() ? "" : "; first failure: ",
                summary.first_failure.c_str());
    if (run.max_visits > 0 && summary.completed < run.max_visits) return 1;
    return 0;
  } catch (const common::ConfigError& e) {
    std::cerr << "configuration rejected: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "iwm_scheduler: " << e.what() << "\n";
    return 1;
  }
}
