#pragma once
// The sampling sequence of one soil sample, stepped at the control rate (1 kHz):
// approach (above the target at the safe height, tare the force estimate) -> descend (guarded
// search for the first contact, then adaptive force control) -> hold (hold_s at the set force)
// -> retract. Insertion axis: -z of the base frame. All positions in the base frame, metres;
// forces in newtons; the axis force f is the estimated external force along +z (the soil
// pushing back), tared at the safe height.
//
// Control (paper section IV, along the axis, depth p positive downwards):
//   impedance  M (p_c - p_r)'' + B (p_c - p_r)' + K (p_c - p_r) = F_r - f
//   reference  p_r = p_0 + kappa (F_r - f_0)
//   adaptation ComplianceAdaptation (normalised, see impedance.hpp), kappa(contact) = 0
// Before the first contact p_0 = 0, f_0 = 0: p_r = kappa F_r + x_e exactly as in the paper.
// At the first contact (filtered force above the contact threshold) the reference re-anchors
// to the contact point (p_0, f_0) and kappa restarts at 0, so kappa converges to the compliance
// of soil plus robot alone, and the surface offset p_0 - kappa f_0 is kept apart; the paper's
// total kappa, (p_r - x_e)/F_r, is reported as well.
//
// Safety (independent of the adaptation): force limit -> abort + retract; velocity and
// acceleration limits on x_c (braking harder than accelerating); a guard that bounds the
// insertion speed so that meeting a rigid body at any moment stops below guard_force_ratio*F_r:
// v <= (guard_force_ratio F_r - f - guard_lead max(0, f')) / (guard_stiffness * guard_stop_time)
// (negative: it backs off); a noise-aware rigid-obstacle detector (least-squares local
// stiffness, minus rigid_sigmas standard errors, far above the secant stiffness since contact)
// that re-anchors on the obstacle so the arm does not push on; a workspace box; a watchdog on stale
// or invalid measurements; a descent timeout; a maximum depth.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "iwm/arm/backend.hpp"
#include "iwm/arm/impedance.hpp"

namespace iwm::arm {

enum class Phase { Idle, Approach, Descend, Hold, Retract, Done };
std::string to_string(Phase p);

/// A sampling request in domain terms (the adapter converts the DDS message).
struct SampleRequest {
  std::string request_id;
  std::string container_id;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  ///< estimated soil surface point, base, m
  Eigen::Vector3d surface_normal = Eigen::Vector3d::UnitZ();
  double force_n = 10.0;      ///< set force F_r, N
  double max_depth_m = 0.08;  ///< below the surface estimate, m
  double hold_s = 2.0;
  /// Flange yaw about the vertical while probing (common::probe_down_rotation), |yaw| <= pi:
  /// the camera's side, as the soil surface's probe path chose it.
  double approach_yaw_rad = 0.0;
};

struct SampleFeedback {
  Phase phase = Phase::Idle;
  double force_n = 0.0;             ///< filtered axis force, N
  double force_ref_n = 0.0;         ///< F_r
  double x_c = 0.0;                 ///< commanded tip z, base, m
  double x_r = 0.0;                 ///< adapted reference z, base, m
  double compliance_m_per_n = 0.0;  ///< kappa
  double depth_m = 0.0;             ///< below the first contact, m
};

struct TracePoint {
  double t = 0.0;        ///< s since the start of the descent
  double force_n = 0.0;  ///< filtered axis force
  double force_ref_n = 0.0;
  double x_c = 0.0;    ///< commanded tip z, base, m
  double x_r = 0.0;    ///< reference z, base, m
  double kappa = 0.0;  ///< m/N
};

struct SampleResult {
  std::string request_id;
  std::string container_id;
  /// "ok", "rigid_obstacle", "force_limit", "cancelled", "rejected", "watchdog", "workspace",
  /// "timeout"
  std::string status;
  std::string reason;
  double force_ref_n = 0.0;
  double final_force_n = 0.0;      ///< mean filtered force over the end of the hold
  double peak_force_n = 0.0;       ///< max filtered force (control filter)
  double peak_force_fast_n = 0.0;  ///< max lightly filtered force (guard filter)
  double insertion_depth_m = 0.0;  ///< below the first contact at the end of the hold
  double settling_time_s = -1.0;   ///< from first contact to the last exit of +-band; <0: never
  double overshoot_pct = 0.0;
  double steady_state_error_n = 0.0;     ///< |mean force over the 2nd half of the hold - F_r|
  double kappa_total_m_per_n = 0.0;      ///< paper's kappa: (x_r - x_e)/F_r, absorbs the offset
  double soil_compliance_m_per_n = 0.0;  ///< kappa after re-anchoring: soil + robot
  double surface_offset_m = 0.0;         ///< true surface z (from the contact) minus estimate z
  bool contact = false;
  bool rigid_obstacle = false;
  double contact_time_s = -1.0;
  double duration_s = 0.0;        ///< descent start to end of the hold
  std::vector<TracePoint> trace;  ///< every control step from the start of the descent
};

struct SamplerConfig {
  double dt = 1e-3;                  ///< control period, s
  ImpedanceFilter::Gains impedance;  ///< axes x, y, and the insertion axis (index 2)
  ComplianceAdaptation::Gains adaptation;
  /// false: the non-adaptive baseline x_r = x_e + F_r / nominal_stiffness (benchmarks).
  bool adaptive = true;
  double nominal_stiffness_n_per_m = 2000.0;
  double control_filter_hz = 50.0;  ///< force/position filter of the adaptation and metrics
  double guard_filter_hz = 300.0;   ///< force filter of the safety guard and limits
  // sequence
  double safe_height_m = 0.10;
  double approach_velocity_m_s = 0.15;  ///< free-space moves (approach, return)
  double descend_velocity_m_s = 0.045;  ///< above the surface-uncertainty zone
  double surface_uncertainty_m = 0.03;  ///< guarded speed from this far above the estimate
  double contact_force_n = 0.4;         ///< first-contact threshold (or ratio * F_r if larger)
  double contact_force_ratio = 0.05;
  double settle_band = 0.05;     ///< +- fraction of F_r
  double settle_window_s = 0.2;  ///< inside the band this long -> hold
  double descend_timeout_s = 30.0;
  double tare_s = 0.2;
  // safety
  double force_limit_n = 25.0;
  double max_set_force_n = 20.0;
  double min_set_force_n = 3.0;  ///< below this the guarded search is too slow to be useful
  double max_depth_limit_m = 0.15;
  double max_hold_s = 60.0;
  double max_velocity_m_s = 0.25;
  double max_acceleration_m_s2 = 2.0;
  /// Braking, and backing off a rising force at the guard (the stop manoeuvre), m/s^2.
  double stop_acceleration_m_s2 = 60.0;
  double retract_velocity_m_s = 0.05;
  double guard_force_ratio = 1.15;
  double guard_stiffness_n_per_m = 1e5;
  double guard_stop_time_s = 0.002;
  /// Guard lead: the force is predicted this far ahead (f + lead * df/dt), which cancels the
  /// filter and servo lag when the force rises fast (a rigid body), s.
  double guard_lead_s = 0.006;
  /// Guard impact trigger: a raw force sample this many force_noise_n above the filtered force
  /// is extrapolated from the raw signal (0: off).
  double impact_sigmas = 4.0;
  double rigid_ratio = 8.0;
  double rigid_min_stiffness_n_per_m = 1e4;
  /// Noise sigma of one force-estimate sample, N (the detector's stiffness uncertainty).
  double force_noise_n = 0.1;
  double rigid_window_s = 0.008;     ///< least-squares window of the local stiffness, s
  double rigid_sigmas = 4.0;         ///< local stiffness must exceed the bound by this many sigma
  double rigid_min_travel_m = 5e-6;  ///< least travel inside the window, m
  double watchdog_s = 0.02;
  double max_normal_tilt_rad = 0.6;
  Eigen::Vector3d workspace_min{-0.45, 0.15, -0.05};
  Eigen::Vector3d workspace_max{0.45, 0.85, 0.80};
};

class Sampler {
 public:
  explicit Sampler(const SamplerConfig& config);

  /// Reason for refusing `request`, or nullopt when it is acceptable.
  std::optional<std::string> validate(const SampleRequest& request) const;
  /// Starts a sampling from the measured state; false (and the reason) when refused.
  bool start(const SampleRequest& request, const ArmMeasurement& m, std::string* reason);
  /// One control step: takes the newest measurement, returns the command x_c (tip, base, m).
  const Eigen::Vector3d& step(const ArmMeasurement& m);
  /// Cancels the running sampling (retracts, status "cancelled").
  void cancel();
  /// Where the retraction ends (the idle tip position); also the idle hold position.
  void set_home(const Eigen::Vector3d& home) { home_ = home; }
  /// Idle: hold this command (the backend's position when the service starts).
  void hold_at(const Eigen::Vector3d& x) {
    x_c_ = x;
    v_c_.setZero();
  }

  Phase phase() const { return phase_; }
  bool busy() const { return phase_ != Phase::Idle && phase_ != Phase::Done; }
  /// Fraction 0..1 of the approach move (orientation blending of the adapter).
  double approach_progress() const { return approach_progress_; }
  SampleFeedback feedback() const;
  const SampleRequest& request() const { return request_; }
  /// Valid when phase() == Done.
  const SampleResult& result() const { return result_; }
  /// Hands the result over without copying (the real-time loop): swaps it with `other`, whose
  /// buffers (trace capacity) the next sampling reuses.
  void swap_result(SampleResult& other) { std::swap(result_, other); }
  /// Done -> Idle (after the result was taken).
  void acknowledge();
  const Eigen::Vector3d& command() const { return x_c_; }
  const SamplerConfig& config() const { return cfg_; }

 private:
  /// Approach: Over (above the target at the start's height, when that is higher than the safe
  /// height: the probe goes sideways above the canopy, then straight down the column the
  /// soil-surface service found clear), None (down to the safe height), Tare. Retract: ToSafe,
  /// ToOver, ToHome.
  enum class Sub { None, Over, Tare, Search, Contact, ToSafe, ToOver, ToHome };
  void abort(const std::string& status, const std::string& reason);
  void finish_hold();
  void compute_metrics();
  bool move_towards(const Eigen::Vector3d& goal, double v_max, double a_max);
  void step_descend(const ArmMeasurement& m);
  double axis_force(const ArmMeasurement& m) const;
  double guard_speed(double f, double f_dot, double f_raw) const;
  bool rigid_detected(double* k_loc) const;
  void record();

  SamplerConfig cfg_;
  SampleRequest request_;
  SampleResult result_;
  Phase phase_ = Phase::Idle;
  Sub sub_ = Sub::None;
  Eigen::Vector3d home_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d x_c_ = Eigen::Vector3d::Zero(), v_c_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d above_ = Eigen::Vector3d::Zero(), start_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d over_ = Eigen::Vector3d::Zero();  ///< above the target at the start's height
  Eigen::Vector3d tare_ = Eigen::Vector3d::Zero(), tare_sum_ = Eigen::Vector3d::Zero();
  int tare_n_ = 0;
  double approach_progress_ = 0.0;
  ImpedanceFilter impedance_;
  ComplianceAdaptation adaptation_;
  LowPass f_ctrl_, p_ctrl_, f_guard_, p_guard_;
  double f_now_ = 0.0, f_fast_ = 0.0, p_meas_ = 0.0, p_fast_ = 0.0;
  // axis state (depth below the surface estimate, positive down)
  double p_c_ = 0.0, v_p_ = 0.0, p_r_ = 0.0, p0_ = 0.0, f0_ = 0.0;
  double first_p0_ = 0.0, first_f0_ = 0.0;  // the first contact (p0_/f0_ move to a stone)
  bool contact_ = false, rigid_ = false;
  double t_ = 0.0, t_phase_ = 0.0, t_descend0_ = 0.0, t_contact_ = -1.0;
  double t_in_band_ = 0.0, t_hold0_ = 0.0, t_at_max_depth_ = 0.0;
  double last_stamp_ = 0.0, last_force_change_ = 0.0;
  std::uint64_t last_force_seq_ = 0;
  // rigid-obstacle detector: ring buffer of raw (p, f) over the window
  static constexpr int kHist = 64;
  double hist_p_[kHist] = {}, hist_f_[kHist] = {};
  int hist_i_ = 0, hist_n_ = 0, hist_len_ = 16;
  double p_raw_ = 0.0, f_raw_ = 0.0;
  // per-step phase log aligned with result_.trace (for metrics)
  std::vector<std::uint8_t> trace_phase_;
  double fast_peak_ = 0.0;
  double layer_compliance_ = 0.0;  // secant compliance of the soil above a rigid obstacle
  // secant compliance since contact every 4 ms over the last 32 ms (the soil before a stone)
  static constexpr int kSecHist = 8;
  double sec_hist_c_[kSecHist] = {}, sec_hist_f_[kSecHist] = {};
  int sec_i_ = 0, sec_n_ = 0, sec_tick_ = 0;
};

}  // namespace iwm::arm
