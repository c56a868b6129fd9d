#include "iwm/arm/params.hpp"

#include <algorithm>
#include <cmath>

namespace iwm::arm {

namespace {
using iwm::common::ConfigError;
using iwm::common::Params;
using iwm::common::Schema;

std::vector<double> vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d vec3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }
}  // namespace

const Schema& arm_schema() {
  static const Schema schema = [] {
    Schema s("arm");
    const SamplerConfig c;
    const SimArmParams a;
    const ServiceConfig v;
    const ComplianceAdaptation::Gains g;
    s.add_double("control_rate_hz", 1.0 / c.dt, "Hz", 100.0, 4000.0,
                 "Control loop rate (the sampler and the backend exchange)");
    s.add_string("backend", v.backend,
                 "Arm backend: sim, or franka (a Panda through libfranka >= 0.13; only when "
                 "iwm_arm was built with libfranka)",
                 {"sim", "franka"});
    s.add_double("tool_length_m", v.tool_length_m, "m", 0.0, 0.5,
                 "Probe tip offset along the flange z axis");
    s.add_double_list("impedance.mass_kg", vec(c.impedance.mass), "kg", 3, 0.0, 1e3,
                      "Target impedance M per axis (x, y, insertion)");
    s.add_double_list("impedance.damping_n_s_per_m", vec(c.impedance.damping), "N s/m", 3, 1.0, 1e6,
                      "Target impedance B per axis (x, y, insertion)");
    s.add_double_list("impedance.stiffness_n_per_m", vec(c.impedance.stiffness), "N/m", 3, 1.0, 1e7,
                      "Target impedance K per axis (x, y, insertion)");
    s.add_double("adaptation.k", g.k, "", 1e-6, 1e6, "Adaptation law k (normalised law)");
    s.add_double("adaptation.b", g.b, "s", 0.0, 1e6, "Adaptation law b");
    s.add_double("adaptation.m", g.m, "s^2", 0.0, 1e6, "Adaptation law m");
    s.add_double("adaptation.gamma1", g.gamma1, "", 0.0, 1e6, "Adaptation gain gamma1");
    s.add_double("adaptation.gamma1_star", g.gamma1_star, "s", 0.0, 1e6,
                 "Adaptation gain gamma1* on q'");
    s.add_double("adaptation.p1", g.p1, "1/s", 0.0, 1e4, "q = p1 e + p2 e'");
    s.add_double("adaptation.p2", g.p2, "", 0.0, 1e4, "q = p1 e + p2 e'");
    s.add_double("filter.control_hz", c.control_filter_hz, "Hz", 1.0, 500.0,
                 "Force/position low-pass of the adaptation and the metrics");
    s.add_double("filter.guard_hz", c.guard_filter_hz, "Hz", 1.0, 500.0,
                 "Force low-pass of the safety guard and the force limit");
    s.add_double("sequence.safe_height_m", c.safe_height_m, "m", 0.02, 0.5,
                 "Approach point above the target");
    s.add_double("sequence.approach_velocity_m_s", c.approach_velocity_m_s, "m/s", 0.001, 1.0,
                 "Free-space moves");
    s.add_double("sequence.descend_velocity_m_s", c.descend_velocity_m_s, "m/s", 0.001, 0.5,
                 "Descent above the surface-uncertainty zone");
    s.add_double("sequence.surface_uncertainty_m", c.surface_uncertainty_m, "m", 0.0, 0.2,
                 "Guarded speed from this far above the surface estimate");
    s.add_double("sequence.contact_force_n", c.contact_force_n, "N", 0.05, 10.0,
                 "First-contact threshold (at least contact_force_ratio * F_r)");
    s.add_double("sequence.contact_force_ratio", c.contact_force_ratio, "", 0.0, 0.5,
                 "First-contact threshold as a fraction of F_r");
    s.add_double("sequence.settle_band", c.settle_band, "", 0.005, 0.5,
                 "Settling band, fraction of F_r");
    s.add_double("sequence.settle_window_s", c.settle_window_s, "s", 0.0, 5.0,
                 "Time inside the band before the hold starts");
    s.add_double("sequence.descend_timeout_s", c.descend_timeout_s, "s", 1.0, 120.0,
                 "Descent without settling longer than this -> timeout");
    s.add_double("sequence.tare_s", c.tare_s, "s", 0.0, 2.0,
                 "Force-estimate tare at the safe height");
    s.add_double("safety.force_limit_n", c.force_limit_n, "N", 1.0, 100.0,
                 "Abort and retract above this force");
    s.add_double("safety.max_set_force_n", c.max_set_force_n, "N", 1.0, 100.0,
                 "Requests above this set force are refused");
    s.add_double("safety.min_set_force_n", c.min_set_force_n, "N", 0.1, 100.0,
                 "Requests below this set force are refused");
    s.add_double("safety.max_depth_m", c.max_depth_limit_m, "m", 0.001, 0.5,
                 "Largest max_depth_m a request may ask for");
    s.add_double("safety.max_hold_s", c.max_hold_s, "s", 0.0, 600.0, "Longest hold_s");
    s.add_double("safety.max_velocity_m_s", c.max_velocity_m_s, "m/s", 0.001, 2.0,
                 "Velocity limit of x_c");
    s.add_double("safety.max_acceleration_m_s2", c.max_acceleration_m_s2, "m/s^2", 0.01, 20.0,
                 "Acceleration limit of x_c");
    s.add_double("safety.stop_acceleration_m_s2", c.stop_acceleration_m_s2, "m/s^2", 0.01, 100.0,
                 "Braking limit of x_c along the insertion axis");
    s.add_double("safety.retract_velocity_m_s", c.retract_velocity_m_s, "m/s", 0.001, 1.0,
                 "Retraction speed out of the soil");
    s.add_double("safety.guard_force_ratio", c.guard_force_ratio, "", 1.0, 3.0,
                 "Guard: a rigid body met at any moment stops below this * F_r");
    s.add_double("safety.guard_stiffness_n_per_m", c.guard_stiffness_n_per_m, "N/m", 1e2, 1e8,
                 "Guard: stiffest contact expected (the robot's own stiffness)");
    s.add_double("safety.guard_stop_time_s", c.guard_stop_time_s, "s", 1e-4, 0.1,
                 "Guard: detection plus stopping time of the servo");
    s.add_double("safety.guard_lead_s", c.guard_lead_s, "s", 0.0, 0.05,
                 "Guard: the force is predicted this far ahead from its rate of rise");
    s.add_double("safety.impact_sigmas", c.impact_sigmas, "", 0.0, 100.0,
                 "Guard: a raw force this many noise sigmas above the filtered one is an impact");
    s.add_double("safety.rigid_ratio", c.rigid_ratio, "", 1.5, 1e3,
                 "Rigid obstacle: local stiffness above this * secant stiffness since contact");
    s.add_double("safety.rigid_min_stiffness_n_per_m", c.rigid_min_stiffness_n_per_m, "N/m", 1.0,
                 1e8, "Rigid obstacle: local stiffness at least this");
    s.add_double("safety.force_noise_n", c.force_noise_n, "N", 1e-4, 10.0,
                 "Rigid obstacle: noise sigma of one force-estimate sample");
    s.add_double("safety.rigid_window_s", c.rigid_window_s, "s", 0.004, 0.064,
                 "Rigid obstacle: least-squares window of the local stiffness");
    s.add_double("safety.rigid_sigmas", c.rigid_sigmas, "", 0.0, 20.0,
                 "Rigid obstacle: local stiffness above the bound by this many standard errors");
    s.add_double("safety.rigid_min_travel_m", c.rigid_min_travel_m, "m", 0.0, 0.01,
                 "Rigid obstacle: least travel inside the window");
    s.add_double("safety.watchdog_s", c.watchdog_s, "s", 0.002, 1.0,
                 "Stop when no fresh force estimate arrived for this long");
    s.add_double("safety.max_normal_tilt_rad", c.max_normal_tilt_rad, "rad", 0.0, 1.6,
                 "Refuse surface normals tilted more than this from +z");
    s.add_double_list("safety.workspace_min_m", vec(c.workspace_min), "m", 3, -2.0, 2.0,
                      "Workspace box of the probe tip, base frame: min x, y, z");
    s.add_double_list("safety.workspace_max_m", vec(c.workspace_max), "m", 3, -2.0, 2.0,
                      "Workspace box of the probe tip, base frame: max x, y, z");
    s.add_double("sim.servo_bandwidth_hz", a.servo_bandwidth_hz, "Hz", 1.0, 200.0,
                 "Simulated Cartesian position servo natural frequency");
    s.add_double("sim.servo_damping", a.servo_damping, "", 0.1, 3.0, "Servo damping ratio");
    s.add_double("sim.robot_stiffness_n_per_m", a.robot_stiffness_n_per_m, "N/m", 1e3, 1e8,
                 "Robot structural stiffness in series with the soil");
    s.add_double("sim.force_noise_n", a.force_noise_n, "N", 0.0, 10.0,
                 "Std of the force-estimate noise per axis");
    s.add_double("sim.bias_max_n", a.bias_max_n, "N", 0.0, 20.0,
                 "Largest constant bias of the force estimate");
    s.add_double("sim.bias_gradient_n_per_m", a.bias_gradient_n_per_m, "N/m", 0.0, 1e3,
                 "Largest pose dependence of the bias");
    s.add_double("sim.bias_velocity_n_s_per_m", a.bias_velocity_n_s_per_m, "N s/m", 0.0, 1e3,
                 "Velocity dependence of the bias");
    s.add_string("sim.soil_model", to_string(v.soil_model), "Soil contact model",
                 {"linear", "depth", "plastic"});
    s.add_double("sim.default_soil_stiffness_n_per_m", v.default_soil_stiffness_n_per_m, "N/m", 1.0,
                 1e7, "Soil stiffness when no SimTruth of the container is known");
    s.add_int("sim.seed", static_cast<std::int64_t>(a.seed), "", 0, 4294967295.0,
              "Noise and bias seed");
    s.add_double("sim.time_scale", v.time_scale, "sim s / wall s", 1.0, 1e4,
                 "Simulated seconds of arm motion per wall second (control steps per wall "
                 "period; 1 = real time; a simulation faster than real time sets its speed-up)");
    s.add_double("service.state_rate_hz", v.state_rate_hz, "Hz", 100.0, 1000.0,
                 "ArmState publication rate");
    s.add_double("service.feedback_rate_hz", v.feedback_rate_hz, "Hz", 50.0, 1000.0,
                 "SampleFeedback publication rate");
    s.add_double("service.view_speed_m_s", v.view_speed_m_s, "m/s", 0.01, 2.0,
                 "Camera speed between the views of a multi-view capture (ViewRequest)");
    s.add_double("service.trace_rate_hz", v.trace_rate_hz, "Hz", 1.0, 1000.0,
                 "Sample rate of the trace in SampleResult");
    s.add_int("service.realtime_priority", v.realtime_priority, "", 0, 99,
              "SCHED_FIFO priority of the 1 kHz control thread; 0: SCHED_OTHER");
    s.add_bool("service.lock_memory", v.lock_memory,
               "mlockall the process (no page faults on the control loop)");
    const FrankaOptions f;
    s.add_string("franka.address", f.address,
                 "backend franka: the robot's IP or hostname (the FCI interface)");
    s.add_string("franka.realtime", "enforce",
                 "backend franka: enforce (refuse to run without a real-time kernel) or ignore",
                 {"enforce", "ignore"});
    s.add_int("franka.force_sign", 1, "", -1, 1,
              "backend franka: sign making O_F_ext_hat_K's z the force pushing the tip up "
              "(+1 or -1; check once with a known push, docs/arm.md)");
    s.add_double_list("franka.cartesian_stiffness",
                      std::vector<double>(f.cartesian_stiffness.begin(), f.cartesian_stiffness.end()),
                      "N/m, Nm/rad", 6, 0.0, 5000.0,
                      "backend franka: the robot's Cartesian impedance (x y z, roll pitch yaw)");
    s.add_double("franka.collision_force_n", f.collision_force_n, "N", 5.0, 200.0,
                 "backend franka: the robot's collision reflex, above safety.force_limit_n");
    s.add_double("franka.collision_torque_nm", f.collision_torque_nm, "Nm", 5.0, 200.0,
                 "backend franka: the robot's joint-torque collision reflex");
    s.add_double("franka.joint_speed_rad_s", f.joint_speed_rad_s, "rad/s", 0.05, 2.0,
                 "backend franka: peak joint speed of the move home at start");
    s.add_double("franka.rotation_speed_rad_s", f.rotation_speed_rad_s, "rad/s", 0.05, 2.5,
                 "backend franka: how fast the flange turns (to the probing yaw, back home)");
    s.add_double("franka.max_velocity_m_s", f.max_velocity_m_s, "m/s", 0.01, 1.7,
                 "backend franka: franka::limitRate of the Cartesian command, velocity");
    s.add_double("franka.max_acceleration_m_s2", f.max_acceleration_m_s2, "m/s^2", 0.1, 13.0,
                 "backend franka: limitRate, acceleration");
    s.add_double("franka.max_jerk_m_s3", f.max_jerk_m_s3, "m/s^3", 10.0, 6500.0,
                 "backend franka: limitRate, jerk");
    s.add_double("franka.min_success_rate", f.min_success_rate, "", 0.0, 1.0,
                 "backend franka: control_command_success_rate below this is logged");
    iwm::common::add_ledger_keys(s, "arm.db");
    return s;
  }();
  return schema;
}

ArmConfig arm_config_from(const Params& p) {
  ArmConfig c;
  c.state = iwm::common::ledger_options(p);
  auto& s = c.sampler;
  s.dt = 1.0 / p.get_double("control_rate_hz");
  c.service.backend = p.get_string("backend");
  c.service.tool_length_m = p.get_double("tool_length_m");
  s.impedance.mass = vec3(p.get_double_list("impedance.mass_kg"));
  s.impedance.damping = vec3(p.get_double_list("impedance.damping_n_s_per_m"));
  s.impedance.stiffness = vec3(p.get_double_list("impedance.stiffness_n_per_m"));
  auto& g = s.adaptation;
  g.k = p.get_double("adaptation.k");
  g.b = p.get_double("adaptation.b");
  g.m = p.get_double("adaptation.m");
  g.gamma1 = p.get_double("adaptation.gamma1");
  g.gamma1_star = p.get_double("adaptation.gamma1_star");
  g.p1 = p.get_double("adaptation.p1");
  g.p2 = p.get_double("adaptation.p2");
  g.impedance_stiffness = s.impedance.stiffness.z();
  s.control_filter_hz = p.get_double("filter.control_hz");
  s.guard_filter_hz = p.get_double("filter.guard_hz");
  s.safe_height_m = p.get_double("sequence.safe_height_m");
  s.approach_velocity_m_s = p.get_double("sequence.approach_velocity_m_s");
  s.descend_velocity_m_s = p.get_double("sequence.descend_velocity_m_s");
  s.surface_uncertainty_m = p.get_double("sequence.surface_uncertainty_m");
  s.contact_force_n = p.get_double("sequence.contact_force_n");
  s.contact_force_ratio = p.get_double("sequence.contact_force_ratio");
  s.settle_band = p.get_double("sequence.settle_band");
  s.settle_window_s = p.get_double("sequence.settle_window_s");
  s.descend_timeout_s = p.get_double("sequence.descend_timeout_s");
  s.tare_s = p.get_double("sequence.tare_s");
  s.force_limit_n = p.get_double("safety.force_limit_n");
  s.max_set_force_n = p.get_double("safety.max_set_force_n");
  s.min_set_force_n = p.get_double("safety.min_set_force_n");
  s.max_depth_limit_m = p.get_double("safety.max_depth_m");
  s.max_hold_s = p.get_double("safety.max_hold_s");
  s.max_velocity_m_s = p.get_double("safety.max_velocity_m_s");
  s.max_acceleration_m_s2 = p.get_double("safety.max_acceleration_m_s2");
  s.stop_acceleration_m_s2 = p.get_double("safety.stop_acceleration_m_s2");
  s.retract_velocity_m_s = p.get_double("safety.retract_velocity_m_s");
  s.guard_force_ratio = p.get_double("safety.guard_force_ratio");
  s.guard_stiffness_n_per_m = p.get_double("safety.guard_stiffness_n_per_m");
  s.guard_stop_time_s = p.get_double("safety.guard_stop_time_s");
  s.rigid_ratio = p.get_double("safety.rigid_ratio");
  s.impact_sigmas = p.get_double("safety.impact_sigmas");
  s.rigid_min_stiffness_n_per_m = p.get_double("safety.rigid_min_stiffness_n_per_m");
  s.guard_lead_s = p.get_double("safety.guard_lead_s");
  s.force_noise_n = p.get_double("safety.force_noise_n");
  s.rigid_window_s = p.get_double("safety.rigid_window_s");
  s.rigid_sigmas = p.get_double("safety.rigid_sigmas");
  s.rigid_min_travel_m = p.get_double("safety.rigid_min_travel_m");
  s.watchdog_s = p.get_double("safety.watchdog_s");
  s.max_normal_tilt_rad = p.get_double("safety.max_normal_tilt_rad");
  s.workspace_min = vec3(p.get_double_list("safety.workspace_min_m"));
  s.workspace_max = vec3(p.get_double_list("safety.workspace_max_m"));
  if ((s.workspace_min.array() >= s.workspace_max.array()).any()) {
    throw ConfigError("arm.safety.workspace_min_m", "must be below workspace_max_m per axis",
                      p.origin());
  }
  if (s.max_set_force_n >= s.force_limit_n) {
    throw ConfigError("arm.safety.max_set_force_n", "must be below safety.force_limit_n",
                      p.origin());
  }
  if (s.min_set_force_n >= s.max_set_force_n) {
    throw ConfigError("arm.safety.min_set_force_n", "must be below safety.max_set_force_n",
                      p.origin());
  }
  c.sim.servo_bandwidth_hz = p.get_double("sim.servo_bandwidth_hz");
  c.sim.servo_damping = p.get_double("sim.servo_damping");
  c.sim.robot_stiffness_n_per_m = p.get_double("sim.robot_stiffness_n_per_m");
  c.sim.force_noise_n = p.get_double("sim.force_noise_n");
  c.sim.bias_max_n = p.get_double("sim.bias_max_n");
  c.sim.bias_gradient_n_per_m = p.get_double("sim.bias_gradient_n_per_m");
  c.sim.bias_velocity_n_s_per_m = p.get_double("sim.bias_velocity_n_s_per_m");
  c.sim.seed = static_cast<unsigned>(p.get_int("sim.seed"));
  c.service.soil_model = soil_model_from_string(p.get_string("sim.soil_model"));
  c.service.default_soil_stiffness_n_per_m = p.get_double("sim.default_soil_stiffness_n_per_m");
  c.service.time_scale = p.get_double("sim.time_scale");
  c.service.state_rate_hz = p.get_double("service.state_rate_hz");
  c.service.feedback_rate_hz = p.get_double("service.feedback_rate_hz");
  c.service.view_speed_m_s = p.get_double("service.view_speed_m_s");
  c.service.trace_rate_hz = p.get_double("service.trace_rate_hz");
  c.service.realtime_priority = static_cast<int>(p.get_int("service.realtime_priority"));
  c.service.lock_memory = p.get_bool("service.lock_memory");
  auto& f = c.franka;
  f.address = p.get_string("franka.address");
  f.realtime_enforce = p.get_string("franka.realtime") == "enforce";
  const auto sign = p.get_int("franka.force_sign");
  if (sign == 0) throw ConfigError("arm.franka.force_sign", "must be +1 or -1", p.origin());
  f.force_sign = static_cast<double>(sign);
  const auto& k = p.get_double_list("franka.cartesian_stiffness");
  std::copy(k.begin(), k.end(), f.cartesian_stiffness.begin());
  f.collision_force_n = p.get_double("franka.collision_force_n");
  f.collision_torque_nm = p.get_double("franka.collision_torque_nm");
  f.joint_speed_rad_s = p.get_double("franka.joint_speed_rad_s");
  f.rotation_speed_rad_s = p.get_double("franka.rotation_speed_rad_s");
  f.max_velocity_m_s = p.get_double("franka.max_velocity_m_s");
  f.max_acceleration_m_s2 = p.get_double("franka.max_acceleration_m_s2");
  f.max_jerk_m_s3 = p.get_double("franka.max_jerk_m_s3");
  f.min_success_rate = p.get_double("franka.min_success_rate");
  if (c.service.backend == "franka") {
    if (f.address.empty()) {
      throw ConfigError("arm.franka.address",
                        "must name the robot (IP or hostname) when arm.backend is franka",
                        p.origin());
    }
    if (f.collision_force_n <= s.force_limit_n) {
      throw ConfigError("arm.franka.collision_force_n",
                        "must be above arm.safety.force_limit_n (the sampler stops first, the "
                        "robot's reflex is the last line)",
                        p.origin());
    }
  }
  return c;
}

ArmConfig default_arm_config() { return arm_config_from(arm_schema().defaults()); }

}  // namespace iwm::arm
