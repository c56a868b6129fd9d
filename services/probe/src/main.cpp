// iwm_probe: the probe service (no subcommand), or `assess` / `calibrate` / `read` on the
// command line.
#include <CLI/CLI.hpp>
#include <iostream>

#include "iwm/dds/health.hpp"
#include "iwm/common/cli.hpp"
#include "iwm/common/greenhouse.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/probe/commands.hpp"
#include "iwm/probe/probe_node.hpp"

int main(int argc, char** argv) {
  using namespace iwm;
  CLI::App app{
      "iwm_probe: resistive soil-moisture probe service and feel-and-appearance assessment"};
  common::ServiceOptions opts;
  const common::Schema& schema = probe::probe_schema();
  common::add_service_options(app, opts, schema);

  probe::AssessArgs aa;
  auto* assess = app.add_subcommand("assess", "assess available water from visit features");
  assess->add_option("--vwc", aa.vwc, "probe VWC, m3/m3")->required();
  assess->add_option("--texture", aa.texture, "coarse, moderately_coarse, medium, fine")
      ->required();
  assess->add_option("--compliance", aa.compliance, "arm compliance estimate, m/N");
  assess->add_option("--lightness", aa.lightness, "soil CIELAB L*, 0-100");
  assess->add_option("--reference-lightness", aa.reference_lightness,
                     "L* of the white reference patch");
  assess->add_option("--field-capacity", aa.field_capacity, "theta_FC, m3/m3 (default: typical)");
  assess->add_option("--wilting-point", aa.wilting_point, "theta_WP, m3/m3 (default: typical)");
  assess->add_option("--prior", aa.prior_pct, "water-balance prior, % available water");
  assess->add_option("--prior-sigma", aa.prior_sigma_pct, "its 1-sigma, % (default 20)");
  assess->add_option("--probe-quality", aa.probe_quality, "probe reading quality flag");
  assess->add_option("--feel-status", aa.feel_status, "arm sample status");
  assess->add_flag("--json", aa.json, "print one JSON object");

  probe::CalibrateArgs ca;
  auto* calibrate = app.add_subcommand("calibrate", "fit a texture's calibration curve raw->VWC");
  calibrate->add_option("--texture", ca.texture, "coarse, moderately_coarse, medium, fine")
      ->required();
  calibrate->add_option("--samples", ca.samples_file, "file of 'raw,vwc' lines");
  calibrate->add_option("--synthesize", ca.synthesize,
                        "instead: N simulated lab samples of known VWC (sim backend)");
  calibrate->add_option("--seed", ca.seed, "seed of the synthesized samples");
  probe::ReadArgs ra;
  auto* read = app.add_subcommand(
      "read", "read the configured device backend (probe.backend iio or serial) without DDS");
  read->add_option("--texture", ra.texture, "calibration: coarse, moderately_coarse, medium, fine")
      ->capture_default_str();
  read->add_option("--depth", ra.depth_m, "insertion depth the reading assumes, m")
      ->capture_default_str();
  read->add_option("--window", ra.window_s, "averaging window, s")->capture_default_str();
  read->add_option("--count", ra.count, "readings to take")->capture_default_str();
  read->add_flag("--json", ra.json, "one JSON object per reading");
  app.require_subcommand(0, 1);
  CLI11_PARSE(app, argc, argv);

  try {
    common::init_logging("probe", opts.log_level);
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  auto params = common::load_config_or_report(schema, opts);
  if (!params) return 2;
  std::optional<probe::ProbeConfig> config;
  probe::AssessmentParams ap;
  try {
    config = probe::probe_config_from(*params);
    probe::fit_calibrations(*config);
    ap = probe::assessment_params_from(*params);
  } catch (const common::ConfigError& e) {
    std::cerr << "configuration rejected: " << e.what() << "\n";
    return 2;
  }

  if (*assess) return probe::assess_command(aa, ap, std::cout, std::cerr);
  if (*calibrate) return probe::calibrate_command(ca, *config, std::cout, std::cerr);
  if (*read) return probe::read_command(ra, *config, std::cout, std::cerr);

  try {
    common::install_shutdown_handlers();
    iwm::dds::Participant participant({opts.domain, "iwm_probe", opts.profile_file});
    std::map<std::string, probe::Texture> registry;
    if (!opts.config_file.empty()) {
      try {
        for (const auto& c : common::load_greenhouse(opts.config_file).containers) {
          registry[c.id] = c.texture;
        }
      } catch (const std::exception& e) {
        IWM_LOG_DEBUG("no_registry", "reason={}", e.what());
      }
    }
    config->state_scope = "domain-" + std::to_string(opts.domain);
    probe::ProbeNode node(participant, *config, registry);
    IWM_LOG_INFO("ready", "service={}", "probe");
    common::block_until_shutdown();
    node.stop();
    IWM_LOG_INFO("stopped", "service={} readings={}", "probe", node.readings_published());
    if (node.restart_requested()) return iwm::dds::kWatchdogExitCode;
  } catch (const std::exception& e) {
    IWM_LOG_ERROR("fatal", "service={} error={}", "probe", e.what());
    return 1;
  }
  return 0;
}
