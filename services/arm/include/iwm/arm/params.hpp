#pragma once
// The `arm` configuration section: schema (type, default, unit, bounds) and the typed view.
// config/sections/arm.yaml carries the same defaults.

#include <string>

#include "iwm/arm/franka_backend.hpp"
#include "iwm/arm/sampler.hpp"
#include "iwm/arm/sim_backend.hpp"
#include "iwm/common/config.hpp"
#include "iwm/common/ledger.hpp"

namespace iwm::arm {

struct ServiceConfig {
  /// "sim", or "franka" (built only when CMake found libfranka >= 0.13)
  std::string backend = "sim";
  double tool_length_m = 0.25;                     ///< probe tip along the flange z axis, m
  double state_rate_hz = 200.0;                    ///< ArmState
  double feedback_rate_hz = 50.0;                  ///< SampleFeedback
  double view_speed_m_s = 0.25;  ///< camera speed between the views of a multi-view capture
  double trace_rate_hz = 100.0;                    ///< SampleResult.trace decimation
  double default_soil_stiffness_n_per_m = 2000.0;  ///< when no SimTruth is known
  SoilModel soil_model = SoilModel::Linear;
  /// Simulated seconds of arm motion per wall second (`sim.time_scale`): the simulated arm
  /// runs round(time_scale) control steps per wall period, so that in a simulation faster than
  /// real time (sim.speedup) the arm's motion takes the simulated time it would take, not the
  /// wall time. 1: real time, as a real arm. At high scales the loop runs as fast as it can.
  double time_scale = 1.0;
  /// SCHED_FIFO priority of the control thread (1-99); 0 keeps SCHED_OTHER. Logged when the
  /// system refuses it (no CAP_SYS_NICE / RLIMIT_RTPRIO).
  int realtime_priority = 40;
  bool lock_memory = false;  ///< mlockall(MCL_CURRENT | MCL_FUTURE) at start
};

struct ArmConfig {
  SamplerConfig sampler;
  SimArmParams sim;
  ServiceConfig service;
  FrankaOptions franka;  ///< arm.franka.* (backend franka)
  iwm::common::LedgerOptions state;  ///< the command ledger (state.*)
};

const iwm::common::Schema& arm_schema();
/// Typed view; throws ConfigError naming the key for inconsistent values.
ArmConfig arm_config_from(const iwm::common::Params& p);
/// Defaults of the schema as a typed config.
ArmConfig default_arm_config();

}  // namespace iwm::arm
