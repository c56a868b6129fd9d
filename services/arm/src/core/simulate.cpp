#include "iwm/arm/simulate.hpp"

#include <algorithm>
#include <stdexcept>

namespace iwm::arm {

Scenario scenario_preset(const std::string& name) {
  Scenario s;
  if (name == "moist") {
    s.soil_stiffness_n_per_m = 1000.0;
  } else if (name == "dry") {
    s.soil_stiffness_n_per_m = 20000.0;
  } else if (name == "rock") {
    s.soil_stiffness_n_per_m = 1000.0;
    s.stone_depth_m = 0.005;
  } else {
    throw std::invalid_argument("unknown scenario '" + name + "' (moist, dry, rock)");
  }
  return s;
}

SimOutcome run_scenario(const Scenario& sc, const SamplerConfig& config, const SimArmParams& arm) {
  SoilSpec soil;
  soil.model = sc.model;
  soil.stiffness_n_per_m = sc.soil_stiffness_n_per_m;
  soil.surface_z = sc.surface_z;
  soil.stone_depth_m = sc.stone_depth_m;
  SimArmParams ap = arm;
  ap.seed = sc.seed;
  SimArm sim(ap, soil);

  SampleRequest req;
  req.request_id = "sim";
  req.container_id = "sim";
  req.target = Eigen::Vector3d(sc.target_x, sc.target_y, sc.surface_z + sc.surface_error_m);
  req.force_n = sc.force_n;
  req.max_depth_m = sc.max_depth_m;
  req.hold_s = sc.hold_s;

  const Eigen::Vector3d home = req.target + Eigen::Vector3d(0.0, -0.05, 0.2);
  sim.reset_to(home);
  Sampler sampler(config);
  sampler.set_home(home);
  sampler.hold_at(home);

  SimOutcome out;
  out.true_surface_z = sc.surface_z;
  std::string reason;
  if (!sampler.start(req, sim.measure(), &reason)) {
    out.result.request_id = req.request_id;
    out.result.status = "rejected";
    out.result.reason = reason;
    return out;
  }
  const long max_steps = static_cast<long>(120.0 / config.dt);
  bool captured = false;
  ArmMeasurement m = sim.measure();
  for (; out.steps < max_steps && sampler.phase() != Phase::Done &&
         !(sc.stop_at_retract && sampler.phase() == Phase::Retract);
       ++out.steps) {
    const Phase before = sampler.phase();
    const Eigen::Vector3d x_c = sampler.step(m);
    m = sim.exchange(x_c, config.dt);
    out.true_peak_force_n = std::max(out.true_peak_force_n, sim.true_force_z());
    if (!captured && (before == Phase::Descend || before == Phase::Hold) &&
        sampler.phase() == Phase::Retract) {
      out.true_compliance_m_per_n = sim.true_compliance();
      out.true_final_force_n = sim.true_force_z();
      captured = true;
    }
  }
  out.result = sampler.result();
  if (sampler.phase() != Phase::Done && out.result.status.empty()) {
    out.result.status = "timeout";
    out.result.reason = "simulation did not finish";
  }
  return out;
}

}  // namespace iwm::arm
