// iwm_sim: the simulated greenhouse world as a DDS service, or `run-world` without DDS.
#include <iostream>
#include <nlohmann/json.hpp>

#include "iwm/common/cli.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/sim/config.hpp"
#include "iwm/dds/health.hpp"
#include "iwm/sim/sim_node.hpp"

namespace {

int run_world_command(const iwm::common::Params& params, const iwm::common::ServiceOptions& opts,
                      double days, const std::string& policy, int containers, long long seed,
                      double eto, bool json) {
  auto wp = iwm::sim::world_params_from(params);
  auto sp = iwm::sim::service_params_from(params);
  if (seed >= 0) sp.seed = static_cast<std::uint64_t>(seed);
  if (eto >= 0.0) {  // the configured-ETo weather instead of the climate
    wp.eto_mm_per_day = eto;
    wp.climate.enabled = false;
  }
  const auto gh = containers > 0
                      ? iwm::common::make_greenhouse(containers, static_cast<unsigned>(sp.seed))
                      : iwm::sim::greenhouse_or_default(opts.config_file);
  iwm::sim::World world(gh, wp, sp.seed);
  const double t0 = world.now_s();
  const auto r = iwm::sim::run_world(world, days, policy);
  const auto& t = r.totals;
  const double eto_per_day = days > 0.0 ? world.eto_between(t0, world.now_s()) / days : 0.0;
  if (json) {
    nlohmann::json j{{"containers", r.containers},
                     {"days", r.days},
                     {"seed", sp.seed},
                     {"policy", policy},
                     {"climate", wp.climate.enabled},
                     {"eto_mm_per_day", eto_per_day},
                     {"water_l", t.water_applied_l},
                     {"drainage_l", t.drained_l},
                     {"stress_days", t.stress_days},
                     {"stress_day_count", t.stress_day_count},
                     {"et_actual_l", t.et_actual_l},
                     {"et_potential_l", t.et_potential_l},
                     {"irrigations", t.irrigations},
                     {"min_available_water_pct", r.min_available_water_pct}};
    nlohmann::json per = nlohmann::json::array();
    for (const auto& c : world.truths()) {
      per.push_back({{"id", c.container_id},
                     {"texture", c.texture},
                     {"vwc", c.vwc},
                     {"depletion_mm", c.depletion_mm},
                     {"raw_mm", c.raw_mm},
                     {"soil_surface_height_m", c.soil_surface_height_m},
                     {"available_water_pct", c.available_water_pct},
                     {"soil_stiffness_n_per_m", c.soil_stiffness_n_per_m},
                     {"soil_reflectance", c.soil_reflectance},
                     {"probe_resistance_ohm", c.probe_resistance_ohm},
                     {"applied_l", c.applied_l},
                     {"stress_days", c.stress_days}});
    }
    j["containers_end"] = per;
    std::cout << j.dump() << "\n";
  } else {
    std::cout << "containers " << r.containers << ", days " << r.days << ", policy " << policy
              << "\neto_mm_per_day " << eto_per_day
              << (wp.climate.enabled ? " (the greenhouse climate)" : " (configured weather)")
              << "\nwater_l " << t.water_applied_l << "\ndrainage_l " << t.drained_l
              << "\nstress_days " << t.stress_days << " (calendar: " << t.stress_day_count
              << ")\net_actual_l " << t.et_actual_l << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"iwm_sim: the simulated greenhouse world (SimClock, SimTruth)"};
  iwm::common::ServiceOptions opts;
  iwm::common::add_service_options(app, opts, iwm::sim::sim_schema());
  auto* run = app.add_subcommand("run-world", "run the world without DDS and print totals");
  double days = 7.0;
  std::string policy = "none";
  int containers = 0;
  long long seed = -1;
  double eto = -1.0;
  bool json = false;
  run->add_option("--days", days, "simulated days")->check(CLI::Range(0.0, 3650.0));
  run->add_option("--policy", policy, "none: no water; refill: oracle refill near RAW")
      ->check(CLI::IsMember({"none", "refill"}));
  run->add_option("--containers", containers, "generated containers (0: the config's)")
      ->check(CLI::Range(0, 100000));
  run->add_option("--seed", seed, "overrides sim.seed");
  run->add_option("--eto", eto,
                  "overrides sim.weather.eto_mm_per_day (mm/day) and turns the climate off")
      ->check(CLI::Range(0.0, 20.0));
  run->add_flag("--json", json, "one JSON object on stdout");
  CLI11_PARSE(app, argc, argv);

  try {
    iwm::common::init_logging("sim", opts.log_level);
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  const auto params = iwm::common::load_config_or_report(iwm::sim::sim_schema(), opts);
  if (!params) return 2;
  try {
    if (*run) return run_world_command(*params, opts, days, policy, containers, seed, eto, json);

    const auto sp = iwm::sim::service_params_from(*params);
    const auto gh = iwm::sim::greenhouse_or_default(opts.config_file);
    iwm::sim::World world(gh, iwm::sim::world_params_from(*params), sp.seed);
    iwm::common::install_shutdown_handlers();
    iwm::sim::SimNode node(std::move(world), {opts.domain, opts.profile_file, sp});
    node.start();
    iwm::common::block_until_shutdown();
    node.stop();
    IWM_LOG_INFO("stopped", "service={}", "sim");
    if (node.restart_requested()) return iwm::dds::kWatchdogExitCode;
  } catch (const iwm::common::ConfigError& e) {
    std::cerr << "config error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    IWM_LOG_ERROR("fatal", "error={}", e.what());
    return 1;
  }
  return 0;
}
