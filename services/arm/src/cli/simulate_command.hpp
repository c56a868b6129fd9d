#pragma once
// `iwm_arm simulate`: one sampling in the simulated backend, printed as one JSON object.

#include <CLI/CLI.hpp>
#include <string>

#include "iwm/arm/params.hpp"

namespace iwm::arm::cli {

struct SimulateOptions {
  std::string scenario;
  double stiffness = 0.0;
  double stone_depth = -1.0;  ///< < 0: scenario default
  double force = 10.0;
  double surface_error = 0.0;
  unsigned seed = 1;
  bool json = false;
  std::string soil_model;  ///< empty: config sim.soil_model
  double hold = 2.0;
  std::string trace_csv;
};

/// Adds the subcommand and its options to `app`.
CLI::App* add_simulate_command(CLI::App& app, SimulateOptions& opts);
/// Runs it; returns the process exit code (0 when the sampling ran, whatever its status).
int run_simulate(const SimulateOptions& opts, const ArmConfig& config);

}  // namespace iwm::arm::cli
