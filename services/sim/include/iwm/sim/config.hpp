#pragma once
// The `sim` configuration section: world parameters (weather, crop, soil) and the service's
// own timing (speed-up, publishing rates). Pure: no DDS.

#include <cstdint>
#include <string>

#include "iwm/common/config.hpp"
#include "iwm/common/greenhouse.hpp"
#include "iwm/sim/drain_gauge.hpp"
#include "iwm/sim/world.hpp"

namespace iwm::sim {

/// Schema of section `sim` (defaults equal config/sections/sim.yaml).
const common::Schema& sim_schema();

/// World parameters from a validated `sim` section. Throws common::ConfigError naming the key
/// (e.g. "sim.stones.c9") for values the schema alone cannot check.
WorldParams world_params_from(const common::Params& p);

/// Service timing from the `sim` section.
struct SimServiceParams {
  std::uint64_t seed = 1;
  double speedup = 600.0;       ///< simulated seconds per wall second
  double wall_period_s = 0.05;  ///< the world thread advances every this many wall seconds
  double clock_rate_hz = 10.0;  ///< SimClock publishing rate (wall)
  double truth_rate_hz = 1.0;   ///< SimTruth republishing rate (wall), besides on change
  double station_period_s = 600.0;  ///< climate station sample period (simulated)
  double forecast_period_h = 3.0;   ///< a climate forecast every this many simulated hours
  int forecast_hours = 48;          ///< hourly values in a forecast
  DrainGaugeParams drain_gauge;     ///< the workstation's drain gauge (drain_gauge.*)
};
SimServiceParams service_params_from(const common::Params& p);

/// The greenhouse of section `greenhouse` of `config_file`; the greenhouse schema's defaults
/// (the four demo containers) when the file is empty or has no such section.
common::Greenhouse greenhouse_or_default(const std::string& config_file);

/// End-of-run figures of run_world.
struct RunSummary {
  WorldTotals totals;
  int containers = 0;
  double days = 0.0;
  double min_available_water_pct = 100.0;  ///< lowest of any container at any hour
};

/// Runs the world for `days` without DDS. policy "none": no irrigation; "refill": every
/// `check_interval_s`, containers with D_r > `refill_trigger` x RAW are refilled to field
/// capacity (an oracle with perfect knowledge). Throws std::invalid_argument for another policy.
RunSummary run_world(World& world, double days, const std::string& policy,
                     double refill_trigger = 0.9, double check_interval_s = 3600.0);

}  // namespace iwm::sim
