#pragma once
// `iwm_scheduler simulate-season`: the scheduler core on the simulated world without DDS.
// A visit measures the world's truth through the same forward soil models the simulated
// probe, arm and camera use (iwm/probe/soil_models.hpp) with their noise, then runs the real
// assessment, assimilation and decision. Policies side by side:
//   planner : this scheduler (forecast, uncertainty, assimilation)
//   timer   : a fixed-interval irrigation of every container with a fixed depth, no sensing
//             (how OpenSprinkler-style controllers irrigate)
//   oracle  : knows the true depletion; refills exactly when a container reaches RAW less a
//             margin (the lower bound on water for zero stress)

#include <cstdint>
#include <string>

#include "iwm/scheduler/scheduler.hpp"
#include "iwm/sim/world.hpp"

namespace iwm::scheduler {

struct SeasonOptions {
  int containers = 24;
  double days = 30;
  std::uint32_t seed = 1;
  double eto_mm_per_day = 4.0;
  std::string policy = "planner";
  double step_s = 600;             ///< simulation step
  double oracle_margin_raw_frac = 0.9;  ///< oracle refills at this fraction of RAW
};

struct SeasonResult {
  std::string policy;
  double water_l = 0;
  double stress_days = 0;   ///< container-days with D_r > RAW (time-integrated)
  double drainage_l = 0;
  double ugv_km = 0;
  int visits = 0;
  int irrigations = 0;
  double assessment_rmse_pct = 0;  ///< planner: assessment vs truth over the visits
  double min_available_water_pct = 100;
};

/// Runs one season. `base` gives the scheduler parameters (the planner's settings).
SeasonResult simulate_season(const SeasonOptions& o, const SchedulerParams& base);

}  // namespace iwm::scheduler
