#pragma once
// One sampling run of the Sampler against the simulated arm and soil, stepped as fast as the
// machine goes (no wall clock). Used by `iwm_arm simulate`, the tests and the benchmarks.

#include <string>

#include "iwm/arm/sampler.hpp"
#include "iwm/arm/sim_backend.hpp"

namespace iwm::arm {

struct Scenario {
  double soil_stiffness_n_per_m = 1000.0;
  SoilModel model = SoilModel::Linear;
  double stone_depth_m = 0.0;  ///< <= 0: none
  double force_n = 10.0;
  double surface_error_m = 0.0;  ///< estimate z minus true surface z
  double surface_z = 0.15;       ///< true surface, base z, m
  double target_x = 0.0, target_y = 0.48;
  double hold_s = 2.0;
  double max_depth_m = 0.10;
  unsigned seed = 1;
  /// End the run when the sampler starts to retract: its result (status, forces, depth,
  /// compliance, settling) is final then and the way home changes none of it (for callers
  /// that need only the result, such as `simulate-season`'s sensing); the trace and
  /// true_peak_force_n then stop there too.
  bool stop_at_retract = false;
};

/// "moist" (1,000 N/m), "dry" (20,000 N/m), "rock" (moist soil over a stone 5 mm down).
/// Throws std::invalid_argument for another name.
Scenario scenario_preset(const std::string& name);

struct SimOutcome {
  SampleResult result;
  double true_compliance_m_per_n = 0.0;  ///< soil + robot at the end of the hold (secant)
  double true_final_force_n = 0.0;       ///< contact force at the end of the hold
  double true_peak_force_n = 0.0;        ///< max contact force over the whole run
  double true_surface_z = 0.0;
  long steps = 0;
};

/// Runs one sampling (approach from 0.2 m above the target, descend, hold, retract).
/// A request refused by validation comes back with status "rejected".
SimOutcome run_scenario(const Scenario& scenario, const SamplerConfig& config,
                        const SimArmParams& arm);

}  // namespace iwm::arm
