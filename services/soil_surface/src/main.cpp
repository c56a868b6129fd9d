// iwm_soil_surface: the soil-surface service (no subcommand) or `detect` on one cloud file.
#include <CLI/CLI.hpp>
#include <iostream>

#include "adapter/soil_surface_node.hpp"
#include "detect_command.hpp"
#include "iwm/dds/health.hpp"
#include "iwm/common/ledger.hpp"
#include "iwm/common/cli.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/soil_surface/soil_surface_config.hpp"

int main(int argc, char** argv) {
  using namespace iwm;
  CLI::App app{"iwm_soil_surface: soil plane, centre and probe target from RGB-D clouds"};
  common::ServiceOptions opts;
  const common::Schema& schema = soil_surface::soil_surface_schema();
  common::add_service_options(app, opts, schema);

  soil_surface::DetectArgs da;
  auto* detect = app.add_subcommand(
      "detect", "run the pipeline on one PCD/PLY cloud, or on the views of one visit");
  detect->fallthrough();  // --config etc. may follow the subcommand
  detect->add_option("--cloud", da.cloud_files,
                     "PCD or PLY file; repeat with --camera-pose for each view of one visit")
      ->required();
  detect->add_option("--camera-pose", da.camera_poses,
                     "\"16 numbers\": row-major 4x4 T_0^c of the cloud at the same position; "
                     "none with one cloud: it is in the base frame");
  detect->add_option("--octomap", da.octomap, "write the visit's occupancy map (.bt, octovis)");
  detect->add_option("--table-z", da.table_z, "table top z_TT, m, base frame")->required();
  detect->add_option("--pot-height", da.pot_height, "pot height z_pot, m")->required();
  detect->add_option("--pot-diameter", da.pot_diameter,
                     "pot top diameter, m (default: rim.expected_diameter_m)");
  detect->add_option("--reach", da.reach, "XMIN,XMAX,YMAX, m (default: workstation reach)");
  detect->add_flag("--json", da.json, "print one JSON object");
  app.require_subcommand(0, 1);
  CLI11_PARSE(app, argc, argv);

  try {
    common::init_logging("soil_surface", *detect
                                             ? (opts.log_level == "info" ? "warn" : opts.log_level)
                                             : opts.log_level);
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  auto params = common::load_config_or_report(schema, opts);
  if (!params) return 2;
  soil_surface::NodeOptions no;
  try {
    no.workstation = common::load_workstation(opts.config_file);
    no.settings = soil_surface::settings_from(*params, no.workstation);
    no.multiview = soil_surface::multiview_settings_from(*params, no.workstation);
    const std::string maps = params->get_string("occupancy.maps_dir");
    no.maps_dir = maps.empty() ? "" : common::resolve_state_path(maps, "octomaps");
    no.max_pending_requests =
        static_cast<std::size_t>(params->get_int("service.max_pending_requests"));
    no.state = common::ledger_options(*params);
    no.ledger_scope = "soil_surface/domain-" + std::to_string(opts.domain);
    no.ros2 = iwm::dds::load_ros2_options(opts.config_file);
  } catch (const common::ConfigError& e) {
    std::cerr << "configuration rejected: " << e.what() << "\n";
    return 2;
  }
  if (*detect) return soil_surface::detect_command(da, no.settings, no.multiview, std::cout, std::cerr);

  try {
    common::install_shutdown_handlers();
    iwm::dds::Participant participant({opts.domain, "iwm_soil_surface", opts.profile_file});
    soil_surface::SoilSurfaceNode node(participant, no);
    IWM_LOG_INFO("ready", "service={}", "soil_surface");
    common::block_until_shutdown();
    node.stop();
    IWM_LOG_INFO("stopped", "service={} published={}", "soil_surface", node.published());
    if (node.restart_requested()) return iwm::dds::kWatchdogExitCode;
  } catch (const std::exception& e) {
    IWM_LOG_ERROR("fatal", "service={} error={}", "soil_surface", e.what());
    return 1;
  }
  return 0;
}
