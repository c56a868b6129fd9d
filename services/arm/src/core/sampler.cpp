#include "iwm/arm/sampler.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace iwm::arm {

namespace {
bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

bool inside(const Eigen::Vector3d& p, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
}
}  // namespace

std::string to_string(Phase p) {
  switch (p) {
    case Phase::Idle:
      return "idle";
    case Phase::Approach:
      return "approach";
    case Phase::Descend:
      return "descend";
    case Phase::Hold:
      return "hold";
    case Phase::Retract:
      return "retract";
    case Phase::Done:
      return "done";
  }
  return "idle";
}

Sampler::Sampler(const SamplerConfig& config) : cfg_(config) {
  cfg_.adaptation.impedance_stiffness = cfg_.impedance.stiffness(2);
}

std::optional<std::string> Sampler::validate(const SampleRequest& r) const {
  if (r.request_id.empty()) return "empty request_id";
  if (!finite(r.target)) return "target is not finite";
  if (!finite(r.surface_normal)) return "surface_normal is not finite";
  if (!std::isfinite(r.force_n) || !std::isfinite(r.max_depth_m) || !std::isfinite(r.hold_s)) {
    return "force_n, max_depth_m or hold_s is not finite";
  }
  if (!std::isfinite(r.approach_yaw_rad) || std::abs(r.approach_yaw_rad) > M_PI + 1e-9) {
    return "approach_yaw_rad " + fmt(r.approach_yaw_rad) + " outside [-pi, pi]";
  }
  if (r.force_n < cfg_.min_set_force_n || r.force_n > cfg_.max_set_force_n) {
    return "force_n " + fmt(r.force_n) + " N outside [" + fmt(cfg_.min_set_force_n) + ", " +
           fmt(cfg_.max_set_force_n) + "] N (force limit " + fmt(cfg_.force_limit_n) + " N)";
  }
  if (r.max_depth_m <= 0.0 || r.max_depth_m > cfg_.max_depth_limit_m) {
    return "max_depth_m " + fmt(r.max_depth_m) + " outside (0, " + fmt(cfg_.max_depth_limit_m) +
           "] m";
  }
  if (r.hold_s < 0.0 || r.hold_s > cfg_.max_hold_s) {
    return "hold_s " + fmt(r.hold_s) + " outside [0, " + fmt(cfg_.max_hold_s) + "] s";
  }
  const double n = r.surface_normal.norm();
  if (n > 1e-9 &&
      std::acos(std::clamp(r.surface_normal.z() / n, -1.0, 1.0)) > cfg_.max_normal_tilt_rad) {
    return "surface_normal tilted more than " + fmt(cfg_.max_normal_tilt_rad) +
           " rad from +z (insertion is along -z)";
  }
  const Eigen::Vector3d above = r.target + Eigen::Vector3d(0, 0, cfg_.safe_height_m);
  const Eigen::Vector3d deepest = r.target - Eigen::Vector3d(0, 0, r.max_depth_m);
  for (const auto& [name, p] : {std::pair<const char*, Eigen::Vector3d>{"target", r.target},
                                {"safe point above the target", above},
                                {"deepest point", deepest}}) {
    if (!inside(p, cfg_.workspace_min, cfg_.workspace_max)) {
      return std::string(name) + " (" + fmt(p.x()) + ", " + fmt(p.y()) + ", " + fmt(p.z()) +
             ") outside the workspace box";
    }
  }
  return std::nullopt;
}

bool Sampler::start(const SampleRequest& request, const ArmMeasurement& m, std::string* reason) {
  if (busy()) {
    if (reason) *reason = "busy with request " + request_.request_id;
    return false;
  }
  if (auto why = validate(request)) {
    if (reason) *reason = *why;
    return false;
  }
  request_ = request;
  {
    // Keep the trace buffer: after the first sampling the loop does not allocate for it.
    std::vector<TracePoint> trace = std::move(result_.trace);
    trace.clear();
    result_ = SampleResult{};
    result_.trace = std::move(trace);
  }
  result_.request_id = request.request_id;
  result_.container_id = request.container_id;
  result_.force_ref_n = request.force_n;
  const auto steps = static_cast<std::size_t>(
      (cfg_.descend_timeout_s + cfg_.max_hold_s + 2.0 * cfg_.settle_window_s + 1.0) / cfg_.dt);
  if (result_.trace.capacity() < steps) result_.trace.reserve(steps);
  trace_phase_.clear();
  if (trace_phase_.capacity() < steps) trace_phase_.reserve(steps);
  above_ = request.target + Eigen::Vector3d(0, 0, cfg_.safe_height_m);
  start_ = x_c_;
  over_ = Eigen::Vector3d(above_.x(), above_.y(), std::max(start_.z(), above_.z()));
  phase_ = Phase::Approach;
  // Sideways above the canopy first, then straight down, when the start is higher.
  sub_ = over_.z() > above_.z() + 1e-3 ? Sub::Over : Sub::None;
  approach_progress_ = 0.0;
  contact_ = rigid_ = false;
  layer_compliance_ = 0.0;
  t_phase_ = t_;
  t_contact_ = -1.0;
  last_stamp_ = m.stamp_s;
  last_force_seq_ = m.force_seq;
  last_force_change_ = t_;
  fast_peak_ = 0.0;
  impedance_ = ImpedanceFilter(cfg_.impedance, cfg_.dt);
  adaptation_ = ComplianceAdaptation(cfg_.adaptation, cfg_.dt);
  f_ctrl_ = LowPass(cfg_.control_filter_hz, cfg_.dt);
  p_ctrl_ = LowPass(cfg_.control_filter_hz, cfg_.dt);
  f_guard_ = LowPass(cfg_.guard_filter_hz, cfg_.dt);
  p_guard_ = LowPass(cfg_.guard_filter_hz, cfg_.dt);
  tare_.setZero();
  hist_n_ = hist_i_ = 0;
  sec_i_ = sec_n_ = sec_tick_ = 0;
  hist_len_ = std::clamp(static_cast<int>(std::lround(cfg_.rigid_window_s / cfg_.dt)), 4, kHist);
  return true;
}

void Sampler::cancel() {
  if (phase_ == Phase::Approach || phase_ == Phase::Descend || phase_ == Phase::Hold) {
    abort("cancelled", "cancel requested");
  }
}

void Sampler::acknowledge() {
  if (phase_ == Phase::Done) phase_ = Phase::Idle;
}

double Sampler::axis_force(const ArmMeasurement& m) const { return m.force.z() - tare_.z(); }

double Sampler::guard_speed(double f, double f_dot, double f_raw) const {
  // Predicted force: only a rising force is extrapolated (a falling one must not speed up).
  double f_pred = f + cfg_.guard_lead_s * std::max(0.0, f_dot);
  // Impact: a raw sample far above the guard-filtered force (a rigid body met since the last
  // ticks) is predicted from the raw signal, a millisecond before the filter's derivative sees
  // the rise. The filter lags a ramp by 2 / (2 pi f_c), so jump / lag estimates its rate.
  const double jump = f_raw - f;
  if (cfg_.impact_sigmas > 0.0 && jump > cfg_.impact_sigmas * cfg_.force_noise_n) {
    const double lag = 2.0 / (2.0 * 3.14159265358979 * cfg_.guard_filter_hz);
    f_pred = std::max(f_pred, f_raw + cfg_.guard_lead_s * jump / lag);
  }
  const double v = (cfg_.guard_force_ratio * request_.force_n - f_pred) /
                   (cfg_.guard_stiffness_n_per_m * cfg_.guard_stop_time_s);
  return std::clamp(v, -cfg_.retract_velocity_m_s, cfg_.descend_velocity_m_s);
}

bool Sampler::rigid_detected(double* k_loc) const {
  // Least-squares slope of the raw force over the raw position in the window, with its standard
  // error sigma_f / sqrt(S_pp): tiny position steps give a large uncertainty, not a stiffness.
  const int n = hist_len_;
  double pm = 0.0, fm = 0.0, p_lo = hist_p_[0], p_hi = hist_p_[0];
  for (int i = 0; i < n; ++i) {
    pm += hist_p_[i];
    fm += hist_f_[i];
    p_lo = std::min(p_lo, hist_p_[i]);
    p_hi = std::max(p_hi, hist_p_[i]);
  }
  pm /= n;
  fm /= n;
  double spp = 0.0, spf = 0.0;
  for (int i = 0; i < n; ++i) {
    const double dp = hist_p_[i] - pm;
    spp += dp * dp;
    spf += dp * (hist_f_[i] - fm);
  }
  const int newest = (hist_i_ + n - 1) % n;
  const int oldest = hist_i_ % n;
  const double travel = hist_p_[newest] - hist_p_[oldest];
  if (p_hi - p_lo < cfg_.rigid_min_travel_m || travel <= 0.0 || spp <= 0.0) return false;
  const double k = spf / spp;
  const double sigma_k = cfg_.force_noise_n / std::sqrt(spp);
  // The secant since contact must exist: after a back-off (plastic soil reloading, or a
  // contact spike that relaxed) the force can sit below the contact force f0, and a secant of
  // ~0 would let any reloading stiffness pass the ratio test.
  const double sec_dp = p_fast_ - p0_, sec_df = f_fast_ - f0_;
  if (sec_dp <= 1e-6 || sec_df < 0.1 * request_.force_n) return false;
  const double k_sec = sec_df / sec_dp;
  const double bound = std::max(cfg_.rigid_ratio * k_sec, cfg_.rigid_min_stiffness_n_per_m);
  const double df = k * travel;
  *k_loc = k;
  return k - cfg_.rigid_sigmas * sigma_k > bound && df > 0.05 * request_.force_n;
}

bool Sampler::move_towards(const Eigen::Vector3d& goal, double v_max, double a_max) {
  const Eigen::Vector3d d = goal - x_c_;
  const double dist = d.norm();
  const double speed = v_c_.norm();
  if (dist < 1e-7 && speed < 1e-6) {
    x_c_ = goal;
    v_c_.setZero();
    return true;
  }
  const double s_des = std::min(v_max, std::sqrt(2.0 * a_max * dist));
  const Eigen::Vector3d v_des =
      dist > 1e-12 ? Eigen::Vector3d(d / dist * s_des) : Eigen::Vector3d::Zero();
  Eigen::Vector3d dv = v_des - v_c_;
  const double dv_max = a_max * cfg_.dt;
  if (dv.norm() > dv_max) dv *= dv_max / dv.norm();
  v_c_ += dv;
  if (v_c_.norm() * cfg_.dt >= dist) {
    x_c_ = goal;
    v_c_.setZero();
    return true;
  }
  x_c_ += v_c_ * cfg_.dt;
  return false;
}

void Sampler::abort(const std::string& status, const std::string& reason) {
  if (phase_ == Phase::Descend || phase_ == Phase::Hold) compute_metrics();
  result_.status = status;
  result_.reason = reason;
  // Still on the way over, above the canopy: straight home, not down the column first.
  const bool over = phase_ == Phase::Approach && sub_ == Sub::Over;
  phase_ = Phase::Retract;
  sub_ = over ? Sub::ToHome : Sub::ToSafe;
  t_phase_ = t_;
  v_c_.setZero();
  v_p_ = 0.0;
}

void Sampler::record() {
  TracePoint tp;
  tp.t = t_ - t_descend0_;
  tp.force_n = f_now_;
  tp.force_ref_n = request_.force_n;
  tp.x_c = request_.target.z() - p_c_;
  tp.x_r = request_.target.z() - p_r_;
  tp.kappa =
      cfg_.adaptive || !contact_ ? adaptation_.kappa() : 1.0 / cfg_.nominal_stiffness_n_per_m;
  result_.trace.push_back(tp);
  trace_phase_.push_back(static_cast<std::uint8_t>(phase_));
}

void Sampler::compute_metrics() {
  auto& r = result_;
  const double Fr = request_.force_n;
  r.contact = contact_;
  r.rigid_obstacle = rigid_;
  r.contact_time_s = contact_ ? t_contact_ - t_descend0_ : -1.0;
  r.duration_s = t_ - t_descend0_;
  r.peak_force_fast_n = fast_peak_;
  double peak = 0.0;
  for (const auto& tp : r.trace) peak = std::max(peak, tp.force_n);
  r.peak_force_n = peak;
  r.overshoot_pct = std::max(0.0, (peak - Fr) / Fr * 100.0);
  // Hold window: the samples recorded in the hold phase.
  std::size_t h0 = r.trace.size();
  for (std::size_t i = 0; i < trace_phase_.size(); ++i) {
    if (trace_phase_[i] == static_cast<std::uint8_t>(Phase::Hold)) {
      h0 = i;
      break;
    }
  }
  const std::size_t n = r.trace.size();
  if (n == 0) return;
  const std::size_t tail = std::max<std::size_t>(1, static_cast<std::size_t>(0.2 / cfg_.dt));
  const std::size_t f0 = n > tail ? n - tail : 0;
  double sum = 0.0;
  for (std::size_t i = f0; i < n; ++i) sum += r.trace[i].force_n;
  r.final_force_n = sum / static_cast<double>(n - f0);
  if (h0 < n) {
    const std::size_t mid = h0 + (n - h0) / 2;
    double s2 = 0.0;
    for (std::size_t i = mid; i < n; ++i) s2 += r.trace[i].force_n;
    r.steady_state_error_n = std::abs(s2 / static_cast<double>(n - mid) - Fr);
  } else {
    r.steady_state_error_n = std::abs(r.final_force_n - Fr);
  }
  r.settling_time_s = -1.0;
  if (contact_ && h0 < n) {
    const double band = cfg_.settle_band * Fr;
    double last_out = t_contact_ - t_descend0_;
    for (std::size_t i = 0; i < n; ++i) {
      if (r.trace[i].t < t_contact_ - t_descend0_) continue;
      if (std::abs(r.trace[i].force_n - Fr) > band) last_out = r.trace[i].t;
    }
    r.settling_time_s = last_out - (t_contact_ - t_descend0_);
  }
  const double kappa = cfg_.adaptive ? adaptation_.kappa() : 1.0 / cfg_.nominal_stiffness_n_per_m;
  r.soil_compliance_m_per_n = !contact_ ? 0.0 : (rigid_ ? layer_compliance_ : kappa);
  r.kappa_total_m_per_n = p_r_ / Fr;
  r.surface_offset_m = contact_ ? -(first_p0_ - r.soil_compliance_m_per_n * first_f0_) : 0.0;
  r.insertion_depth_m = contact_ ? std::max(0.0, p_meas_ - first_p0_) : 0.0;
}

void Sampler::finish_hold() {
  compute_metrics();
  if (result_.status.empty()) {
    result_.status = rigid_ ? "rigid_obstacle" : "ok";
    result_.reason =
        rigid_ ? "rigid obstacle: insertion ended at the set force" : "held at the set force";
  }
  phase_ = Phase::Retract;
  sub_ = Sub::ToSafe;
  t_phase_ = t_;
  v_c_.setZero();
}

SampleFeedback Sampler::feedback() const {
  SampleFeedback fb;
  fb.phase = phase_;
  fb.force_n = f_now_;
  fb.force_ref_n = request_.force_n;
  fb.x_c = x_c_.z();
  fb.x_r = request_.target.z() - p_r_;
  fb.compliance_m_per_n = adaptation_.kappa();
  fb.depth_m = contact_ ? std::max(0.0, p_meas_ - first_p0_) : 0.0;
  return fb;
}

const Eigen::Vector3d& Sampler::step(const ArmMeasurement& m) {
  t_ += cfg_.dt;
  if (phase_ == Phase::Idle || phase_ == Phase::Done) return x_c_;

  // Watchdog: invalid measurement, or no fresh force estimate within watchdog_s.
  if (m.force_seq != last_force_seq_) {
    last_force_seq_ = m.force_seq;
    last_force_change_ = t_;
  }
  const bool stale = !m.valid || (t_ - last_force_change_) > cfg_.watchdog_s;
  if (stale && phase_ != Phase::Retract) {
    abort("watchdog", !m.valid
                          ? "backend reported an invalid state"
                          : "force estimate stale for more than " + fmt(cfg_.watchdog_s) + " s");
  }
  if (stale && phase_ == Phase::Retract) {
    // Without trustworthy measurements hold still rather than move blind.
    v_c_.setZero();
    return x_c_;
  }

  const double f_raw = axis_force(m);
  f_raw_ = f_raw;
  p_raw_ = request_.target.z() - m.position.z();
  f_now_ = f_ctrl_.step(f_raw);
  f_fast_ = f_guard_.step(f_raw);
  p_meas_ = p_ctrl_.step(request_.target.z() - m.position.z());
  p_fast_ = p_guard_.step(request_.target.z() - m.position.z());
  if (phase_ == Phase::Descend || phase_ == Phase::Hold) fast_peak_ = std::max(fast_peak_, f_fast_);

  if ((phase_ == Phase::Descend || phase_ == Phase::Hold) && f_fast_ > cfg_.force_limit_n) {
    abort("force_limit",
          "force " + fmt(f_fast_) + " N above the limit " + fmt(cfg_.force_limit_n) + " N");
  }

  switch (phase_) {
    case Phase::Approach: {
      const double total = std::max(1e-9, (over_ - start_).norm() + (above_ - over_).norm());
      if (sub_ == Sub::Over) {
        if (move_towards(over_, cfg_.approach_velocity_m_s, cfg_.max_acceleration_m_s2)) {
          sub_ = Sub::None;
        }
        approach_progress_ =
            std::clamp(1.0 - ((over_ - x_c_).norm() + (above_ - over_).norm()) / total, 0.0, 1.0);
      } else if (sub_ == Sub::None) {
        const bool there =
            move_towards(above_, cfg_.approach_velocity_m_s, cfg_.max_acceleration_m_s2);
        approach_progress_ = std::clamp(1.0 - (above_ - x_c_).norm() / total, 0.0, 1.0);
        if (there && (m.position - above_).norm() < 2e-4 && m.velocity.norm() < 2e-3) {
          sub_ = Sub::Tare;
          t_phase_ = t_;
          tare_sum_.setZero();
          tare_n_ = 0;
        }
      } else {  // Tare: the estimate's bias at this pose, no contact possible here.
        tare_sum_ += m.force;
        ++tare_n_;
        if (t_ - t_phase_ >= cfg_.tare_s) {
          tare_ = tare_sum_ / std::max(1, tare_n_);
          f_ctrl_.reset(0.0);
          f_guard_.reset(0.0);
          f_now_ = f_fast_ = 0.0;
          phase_ = Phase::Descend;
          sub_ = Sub::Search;
          t_descend0_ = t_phase_ = t_;
          p_c_ = -cfg_.safe_height_m;
          p_r_ = 0.0;  // kappa = 0: x_r = x_e
          v_p_ = 0.0;
          p_ctrl_.reset(request_.target.z() - m.position.z());
          p_guard_.reset(request_.target.z() - m.position.z());
        }
      }
      break;
    }
    case Phase::Descend:
    case Phase::Hold:
      step_descend(m);
      break;
    case Phase::Retract: {
      const double up_v =
          sub_ == Sub::ToSafe ? cfg_.retract_velocity_m_s : cfg_.approach_velocity_m_s;
      const Eigen::Vector3d goal = sub_ == Sub::ToSafe ? above_ : sub_ == Sub::ToOver ? over_ : home_;
      if (move_towards(goal, up_v, cfg_.max_acceleration_m_s2)) {
        if (sub_ == Sub::ToSafe) {
          // Straight up the column it came down, then sideways home above the canopy.
          sub_ = over_.z() > above_.z() + 1e-3 ? Sub::ToOver : Sub::ToHome;
        } else if (sub_ == Sub::ToOver) {
          sub_ = Sub::ToHome;
        } else {
          phase_ = Phase::Done;
          sub_ = Sub::None;
        }
      }
      break;
    }
    default:
      break;
  }

  // Workspace box on the command, whatever the phase.
  if (!inside(x_c_, cfg_.workspace_min, cfg_.workspace_max)) {
    x_c_ = x_c_.cwiseMax(cfg_.workspace_min).cwiseMin(cfg_.workspace_max);
    if (phase_ == Phase::Approach || phase_ == Phase::Descend || phase_ == Phase::Hold) {
      abort("workspace", "command left the workspace box");
    }
  }
  return x_c_;
}

void Sampler::step_descend(const ArmMeasurement& m) {
  const double Fr = request_.force_n;
  const double dt = cfg_.dt;
  const double v_max = cfg_.max_velocity_m_s;
  double p_des = p_c_;
  double v_fwd = std::min(v_max, guard_speed(f_fast_, f_guard_.derivative(), f_raw_));

  if (sub_ == Sub::Search) {
    const double zone = -cfg_.surface_uncertainty_m;
    double v_allowed = v_fwd;
    if (p_c_ < zone) {
      v_allowed = std::min(cfg_.descend_velocity_m_s,
                           std::sqrt(std::max(0.0, v_fwd) * std::max(0.0, v_fwd) +
                                     2.0 * cfg_.max_acceleration_m_s2 * (zone - p_c_)));
    }
    p_des = p_c_ + v_allowed * dt;
    const double threshold = std::max(cfg_.contact_force_n, cfg_.contact_force_ratio * Fr);
    if (f_now_ > threshold) {
      contact_ = true;
      sub_ = Sub::Contact;
      t_contact_ = t_;
      // Anchor on the lightly filtered pair: the contact kink is already out of its memory,
      // while the control filter still smears it (which would bias the secant).
      p0_ = first_p0_ = p_fast_;
      f0_ = first_f0_ = f_fast_;
      // kappa restarts from the command actually sent (the servo lag beyond the contact):
      // practically 0, the paper's infinitely stiff start.
      adaptation_.reset(std::max(0.0, (p_c_ - p0_) / (Fr - f0_)));
      impedance_.reset(Eigen::Vector3d::Zero());
      if (p_c_ < p0_) impedance_.reset_axis(2, p_c_ - p0_, 0.0);
      p_r_ = p0_ + adaptation_.kappa() * (Fr - f0_);
      t_in_band_ = 0.0;
    }
    if (p_c_ > request_.max_depth_m) {
      abort("workspace", "no contact down to max_depth_m " + fmt(request_.max_depth_m) + " m");
      return;
    }
  }

  if (sub_ == Sub::Contact) {
    const double e = (f_now_ - Fr) / Fr;
    const double e_dot = f_ctrl_.derivative() / Fr;
    const double kappa =
        cfg_.adaptive ? adaptation_.propose(e, e_dot) : 1.0 / cfg_.nominal_stiffness_n_per_m;
    Eigen::Vector3d E(-(m.force.x() - tare_.x()), -(m.force.y() - tare_.y()), Fr - f_now_);
    const Eigen::Vector3d delta = impedance_.step(E);
    // Non-adaptive baseline: the reference stays anchored at the estimate x_e (p = 0).
    const double p_r = cfg_.adaptive ? p0_ + kappa * (Fr - f0_) : kappa * Fr;
    p_des = p_r + delta.z();

    // Rigid-obstacle detector: local stiffness (least squares over the window of raw samples,
    // noise-aware) far above the secant stiffness since contact.
    hist_p_[hist_i_] = p_raw_;
    hist_f_[hist_i_] = f_raw_;
    hist_i_ = (hist_i_ + 1) % hist_len_;
    hist_n_ = std::min(hist_n_ + 1, hist_len_);
    if (++sec_tick_ >= 4) {
      sec_tick_ = 0;
      const double df0 = f_fast_ - first_f0_;
      sec_hist_c_[sec_i_] = df0 > 1e-9 ? (p_fast_ - first_p0_) / df0 : 0.0;
      sec_hist_f_[sec_i_] = df0;
      sec_i_ = (sec_i_ + 1) % kSecHist;
      sec_n_ = std::min(sec_n_ + 1, kSecHist);
    }
    double k_loc = 0.0;
    if (cfg_.adaptive && !rigid_ && hist_n_ == hist_len_ && p_fast_ - p0_ > 5e-5) {
      if (rigid_detected(&k_loc)) {
        // A rigid layer: remember the soil above it, and re-anchor on the obstacle so the
        // normalisation scale (kappa + 1/K) is that of the obstacle, not of the soft soil.
        rigid_ = true;
        // The soil above: the oldest secant of the last 32 ms with a usable force (the current
        // one already includes the first micrometres on the stone).
        layer_compliance_ = (p_fast_ - first_p0_) / std::max(1e-9, f_fast_ - first_f0_);
        for (int j = 0; j < sec_n_; ++j) {
          const int idx = (sec_i_ - sec_n_ + j + kSecHist) % kSecHist;
          if (sec_hist_f_[idx] > 0.1 * Fr) {
            layer_compliance_ = sec_hist_c_[idx];
            break;
          }
        }
        const double f_anchor = std::min(f_fast_, 0.9 * Fr);
        p0_ = p_fast_ - (f_fast_ - f_anchor) / k_loc;
        f0_ = f_anchor;
        const double k_new = std::max(0.0, (p_c_ - delta.z() - p0_) / (Fr - f0_));
        adaptation_.reset(k_new);
        p_des = std::min(p_des, p_c_);  // stop now: no further push into the obstacle
        v_fwd = std::min(v_fwd, 0.0);
      }
    }

    // Velocity/acceleration limits (brake harder than accelerate) and the max depth.
    const double v_des = (p_des - p_c_) / dt;
    double v = std::clamp(v_des, -cfg_.retract_velocity_m_s, v_fwd);
    const double a_up = cfg_.max_acceleration_m_s2 * dt;
    const double a_brake = cfg_.stop_acceleration_m_s2 * dt;
    // Braking, and backing off when the guard demands it (v_fwd < 0: the force is rising
    // towards the guard force), use the hard stop acceleration: both are the stop manoeuvre,
    // and the sooner the command pulls back, the less the servo runs on into a rigid body.
    const bool braking =
        std::abs(v) < std::abs(v_p_) || v * v_p_ < 0.0 || (v_fwd < 0.0 && v < v_p_);
    const double dv_max = braking ? a_brake : a_up;
    v = std::clamp(v, v_p_ - dv_max, v_p_ + dv_max);
    double p_new = p_c_ + v * dt;
    if (p_new > request_.max_depth_m) p_new = request_.max_depth_m;
    if (!cfg_.adaptive) {
      if (std::abs(p_new - p_des) > 1e-12) impedance_.reset_axis(2, p_new - p_r, v);
    } else if (std::abs(p_new - p_des) > 1e-12) {
      // Anti-windup by back-calculation: the reference follows what was actually commanded,
      // the impedance state stays driven by the force error alone.
      const double k_back = (p_new - delta.z() - p0_) / (Fr - f0_);
      if (k_back >= 0.0) {
        adaptation_.set(k_back);
      } else {
        adaptation_.set(0.0);
        impedance_.reset_axis(2, p_new - p0_, v);
      }
    } else {
      adaptation_.commit();
    }
    v_p_ = (p_new - p_c_) / dt;
    p_c_ = p_new;
    p_r_ = cfg_.adaptive ? p0_ + adaptation_.kappa() * (Fr - f0_) : p_r;
    const Eigen::Vector2d lateral = delta.head<2>().cwiseMax(-0.005).cwiseMin(0.005);
    x_c_ = Eigen::Vector3d(request_.target.x() + lateral.x(), request_.target.y() + lateral.y(),
                           request_.target.z() - p_c_);

    if (p_c_ >= request_.max_depth_m - 1e-9 && f_now_ < (1.0 - cfg_.settle_band) * Fr) {
      if (t_at_max_depth_ <= 0.0) t_at_max_depth_ = t_;
      if (t_ - t_at_max_depth_ > 0.5) {
        record();
        abort("workspace",
              "reached max_depth_m " + fmt(request_.max_depth_m) + " m at " + fmt(f_now_) + " N");
        return;
      }
    } else {
      t_at_max_depth_ = 0.0;
    }
  } else {
    // Search: straight down, pure position command (kappa = 0, x_r = x_e).
    const double v = std::clamp((p_des - p_c_) / dt, v_p_ - cfg_.stop_acceleration_m_s2 * dt,
                                v_p_ + cfg_.max_acceleration_m_s2 * dt);
    p_c_ += v * dt;
    v_p_ = v;
    x_c_ = Eigen::Vector3d(request_.target.x(), request_.target.y(), request_.target.z() - p_c_);
  }
  record();

  if (phase_ == Phase::Descend) {
    if (contact_ && std::abs(f_now_ - Fr) <= cfg_.settle_band * Fr) {
      t_in_band_ += dt;
      if (t_in_band_ >= cfg_.settle_window_s) {
        phase_ = Phase::Hold;
        t_hold0_ = t_;
      }
    } else {
      t_in_band_ = 0.0;
    }
    if (phase_ == Phase::Descend && t_ - t_descend0_ > cfg_.descend_timeout_s) {
      abort("timeout", "set force not reached within " + fmt(cfg_.descend_timeout_s) + " s (at " +
                           fmt(f_now_) + " N)");
    }
  } else if (phase_ == Phase::Hold && t_ - t_hold0_ >= request_.hold_s) {
    finish_hold();
  }
}

}  // namespace iwm::arm
