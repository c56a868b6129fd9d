// iwm_arm: the arm service (adaptive compliant soil sampling). With no subcommand it runs as a
// DDS service; `simulate` runs one sampling in the simulated backend and prints JSON;
// `calibrate-hand-eye` estimates T_f^c from views of a ChArUco board.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "arm_node.hpp"
#include "iwm/dds/health.hpp"
#include "cli/calibrate_command.hpp"
#include "cli/simulate_command.hpp"
#include "iwm/arm/params.hpp"
#include "iwm/common/cli.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/common/workstation.hpp"

int main(int argc, char** argv) {
  CLI::App app{"iwm_arm: Franka Panda soil sampling with adaptive compliant force control"};
  app.fallthrough();
  iwm::common::ServiceOptions opts;
  iwm::common::add_service_options(app, opts, iwm::arm::arm_schema());
  iwm::arm::cli::SimulateOptions sim;
  auto* simulate = iwm::arm::cli::add_simulate_command(app, sim);
  iwm::arm::cli::CalibrateOptions cal;
  auto* calibrate = iwm::arm::cli::add_calibrate_command(app, cal);
  CLI11_PARSE(app, argc, argv);

  try {
    iwm::common::init_logging("arm", opts.log_level);
    const auto params = iwm::common::load_config_or_report(iwm::arm::arm_schema(), opts);
    if (!params) return 1;
    const iwm::arm::ArmConfig config = iwm::arm::arm_config_from(*params);
    if (simulate->parsed()) return iwm::arm::cli::run_simulate(sim, config);

    const auto ws = opts.config_file.empty()
                        ? iwm::common::workstation_from(iwm::common::workstation_schema().defaults())
                        : iwm::common::load_workstation(opts.config_file);
    if (calibrate->parsed()) return iwm::arm::cli::run_calibrate(cal, ws);
    iwm::common::install_shutdown_handlers();
    iwm::arm::ArmNode node(config, ws, {opts.domain, "iwm_arm", opts.profile_file},
                           iwm::dds::load_ros2_options(opts.config_file));
    node.run();
    return node.restart_requested() ? iwm::dds::kWatchdogExitCode : 0;
  } catch (const iwm::common::ConfigError& e) {
    std::cerr << "configuration rejected: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "iwm_arm: " << e.what() << "\n";
    return 1;
  }
}
