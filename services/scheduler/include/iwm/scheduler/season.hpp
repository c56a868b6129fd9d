#pragma once
// `iwm_scheduler simulate-season`: the scheduler core on the simulated world without DDS.
// A visit senses the world through the workstation's own code (SensingChain: the simulated
// camera and the soil-surface pipeline, the simulated arm and the sampler, the simulated probe
// and its reader, all configured from the same config file as the graph), then runs the real
// assessment, assimilation and decision. Policies side by side:
//   planner : this scheduler (forecast, uncertainty, assimilation)
//   timer   : a fixed-interval irrigation of every container with a fixed depth, no sensing
//             (how OpenSprinkler-style controllers irrigate)
//   oracle  : knows the true depletion and each container's true ET rate; refills exactly,
//             as late as the fleet allows: per workstation, earliest deadline (the margin
//             below RAW) first, each started when waiting another step would make it or one
//             queued behind it late (the lower bound on water for zero stress, and a
//             reference for visits)
// A fleet of `ugvs` UGVs and `workstations` workstations (each container served by the
// nearest); when the queue cannot reach a container before it reaches RAW, it is `at_risk`.
// Above kOwnGeometriesUpTo containers the planner's sensing shares kAutoSharedGeometries
// perceived geometries among them (SensingChain; `shared_geometries` sets it): 1,000 pots, 4
// UGVs, 2 workstations, 30 days take about 27 s on one core (docs/BENCHMARKS.md).

#include <cstdint>
#include <string>

#include <optional>
#include <vector>

#include "iwm/scheduler/scheduler.hpp"
#include "iwm/scheduler/sensing_chain.hpp"
#include "iwm/scheduler/truth_score.hpp"
#include "iwm/sim/world.hpp"

namespace iwm::scheduler {

struct SeasonOptions {
  int containers = 24;
  double days = 30;
  std::uint32_t seed = 1;
  /// Set: the world's weather is the configured-ETo model with this mean (its climate off) and
  /// the scheduler plans with it; unset: the config's climate (the default) or weather.
  std::optional<double> eto_mm_per_day;
  std::string policy = "planner";
  /// Set: whether the world's plants grow (sim.plant.enabled); unset: the config's.
  std::optional<bool> plants_grow;
  double step_s = 600;             ///< simulation step
  int ugvs = 1;
  int workstations = 1;
  double oracle_margin_raw_frac = 0.9;  ///< oracle refills at this fraction of RAW
  /// Config of the sensors and of the world's physics (sections workstation, camera,
  /// soil_surface, arm, probe and its calibration file, sim.physics); empty: the shipped
  /// config_dir()/iwm.yaml.
  std::string config_file;
  /// true: the greenhouse of the config file (its ids, textures and depletion fractions);
  /// false: `containers` generated ones (common::make_greenhouse).
  bool greenhouse_from_config = false;
  /// Planner: how many perceived geometries the containers share (SensingChain); 0: each its
  /// own; unset: 0 up to kOwnGeometriesUpTo containers, kAutoSharedGeometries above.
  std::optional<int> shared_geometries;
  static constexpr int kOwnGeometriesUpTo = 100;
  static constexpr int kAutoSharedGeometries = 4;
  std::string pairs_csv;  ///< planner: every visit's assessment beside the truth (empty: none)
  /// planner: the scheduler's database (a new file; empty: in memory) and the world's VWC at
  /// each visit as reference samples (CSV container_id,time_s,vwc): together the input of
  /// `iwm_scheduler calibrate --run DB,CSV` (tests/bench/graph/calibrate.sh).
  std::string database;
  std::string references_csv;
};

/// A container the fleet's queue could not reach before it reached RAW: when that was seen,
/// when it reaches RAW, and the earliest the queue could start its visit (simulated s).
struct AtRisk {
  std::string container_id;
  double flagged_s = 0;
  double reaches_raw_s = 0;
  double earliest_visit_s = 0;
};

struct SeasonResult {
  std::string policy;
  double eto_mm_per_day = 0;  ///< the world's mean daily ETo over the season
  bool climate = false;       ///< the world had its climate and the scheduler its station
  int containers = 0;
  int ugvs = 1;
  int workstations = 1;
  double water_l = 0;
  double stress_days = 0;   ///< container-days with D_r > RAW (time-integrated)
  double drainage_l = 0;
  double ugv_km = 0;
  int visits = 0;
  int irrigations = 0;
  double assessment_rmse_pct = 0;  ///< planner: assessment vs truth over the visits
  double min_available_water_pct = 100;
  std::vector<AtRisk> at_risk;  ///< one per episode, in the order seen
  double process_noise_mm2_per_day = 0;  ///< planner: the water balance's, as learned at the end
  SensingStats sensing;  ///< planner: what the sensing chain did and what it cost
  truth_score::Score truth;  ///< planner: the assessments against the world's truth
};

/// Runs one season. `base` gives the scheduler parameters (the planner's settings).
SeasonResult simulate_season(const SeasonOptions& o, const SchedulerParams& base);

}  // namespace iwm::scheduler
