#include "simulate_command.hpp"

#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "iwm/arm/simulate.hpp"

namespace iwm::arm::cli {

CLI::App* add_simulate_command(CLI::App& app, SimulateOptions& o) {
  auto* sub = app.add_subcommand("simulate", "Run one sampling in the simulated arm and soil");
  auto* sc = sub->add_option("--scenario", o.scenario,
                             "moist (1,000 N/m), dry (20,000 N/m), rock (moist over a stone "
                             "5 mm down)")
                 ->check(CLI::IsMember({"moist", "dry", "rock"}));
  auto* st = sub->add_option("--stiffness", o.stiffness, "Soil stiffness K, N/m")
                 ->check(CLI::Range(1.0, 1e7));
  sc->excludes(st);
  st->excludes(sc);
  sub->add_option("--stone-depth", o.stone_depth, "Rigid stone this far below the surface, m")
      ->check(CLI::Range(0.0, 0.5));
  sub->add_option("--force", o.force, "Set force F_r, N");
  sub->add_option("--surface-error", o.surface_error, "Surface estimate minus true surface (z), m");
  sub->add_option("--seed", o.seed, "Noise and bias seed");
  sub->add_flag("--json", o.json, "Print one JSON object (SI units)");
  sub->add_option("--soil-model", o.soil_model, "linear, depth or plastic (default: config)")
      ->check(CLI::IsMember({"linear", "depth", "plastic"}));
  sub->add_option("--hold", o.hold, "Hold time at the set force, s")->check(CLI::Range(0.0, 60.0));
  sub->add_option("--trace-csv", o.trace_csv, "Write the full 1 kHz trace to this CSV file");
  return sub;
}

namespace {
nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
}  // namespace

int run_simulate(const SimulateOptions& o, const ArmConfig& config) {
  if (o.scenario.empty() && o.stiffness <= 0.0) {
    std::cerr << "simulate: give --scenario moist|dry|rock or --stiffness K\n";
    return 2;
  }
  Scenario s = o.scenario.empty() ? Scenario{} : scenario_preset(o.scenario);
  if (o.stiffness > 0.0) s.soil_stiffness_n_per_m = o.stiffness;
  if (o.stone_depth >= 0.0) s.stone_depth_m = o.stone_depth;
  s.force_n = o.force;
  s.surface_error_m = o.surface_error;
  s.seed = o.seed;
  s.hold_s = o.hold;
  s.model = o.soil_model.empty() ? config.service.soil_model : soil_model_from_string(o.soil_model);
  const SimOutcome out = run_scenario(s, config.sampler, config.sim);
  const SampleResult& r = out.result;

  if (!o.trace_csv.empty()) {
    std::ofstream f(o.trace_csv);
    f << "t_s,force_n,force_ref_n,x_c_m,x_r_m,kappa_m_per_n\n";
    for (const auto& p : r.trace) {
      f << p.t << ',' << p.force_n << ',' << p.force_ref_n << ',' << p.x_c << ',' << p.x_r << ','
        << p.kappa << '\n';
    }
  }

  nlohmann::json j;
  j["status"] = r.status;
  j["reason"] = r.reason;
  j["final_force_n"] = r.final_force_n;
  j["peak_force_n"] = r.peak_force_n;
  j["settling_time_s"] =
      r.settling_time_s >= 0.0 ? number_or_null(r.settling_time_s) : nlohmann::json(nullptr);
  j["overshoot_pct"] = r.overshoot_pct;
  j["steady_state_error_n"] = r.steady_state_error_n;
  j["insertion_depth_m"] = r.insertion_depth_m;
  j["compliance_estimate_m_per_n"] = r.soil_compliance_m_per_n;
  j["true_compliance_m_per_n"] = out.true_compliance_m_per_n;
  j["kappa_total_m_per_n"] = r.kappa_total_m_per_n;
  j["surface_offset_m"] = r.surface_offset_m;
  j["true_surface_offset_m"] = -s.surface_error_m;
  j["force_ref_n"] = s.force_n;
  j["true_final_force_n"] = out.true_final_force_n;
  j["true_peak_force_n"] = out.true_peak_force_n;
  j["rigid_obstacle"] = r.rigid_obstacle;
  j["contact_time_s"] = r.contact_time_s;
  j["soil_stiffness_n_per_m"] = s.soil_stiffness_n_per_m;
  j["stone_depth_m"] = s.stone_depth_m;
  j["soil_model"] = to_string(s.model);
  j["seed"] = s.seed;
  if (o.json) {
    std::cout << j.dump() << std::endl;
  } else {
    std::cout << j.dump(2) << std::endl;
  }
  return 0;
}

}  // namespace iwm::arm::cli
