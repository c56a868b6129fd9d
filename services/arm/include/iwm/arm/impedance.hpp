#pragma once
// The control maths of section IV of the paper, free of any robot or middleware:
// the position-based impedance filter and the adaptation law of the compliance kappa.

#include <Eigen/Core>

namespace iwm::arm {

/// \brief m y'' + b y' + k y = u integrated by backward (implicit) Euler: unconditionally
/// stable for any m, b, k >= 0 with b + k > 0 and any dt, so stiff gains at 1 kHz are safe.
class ImplicitSecondOrder {
 public:
  ImplicitSecondOrder() = default;
  ImplicitSecondOrder(double m, double b, double k, double dt);
  /// Advances one step with input u; returns y.
  double step(double u);
  void reset(double y = 0.0, double y_dot = 0.0) {
    y_ = y;
    y_dot_ = y_dot;
  }
  double y() const { return y_; }
  double y_dot() const { return y_dot_; }

 private:
  double m_ = 1.0, b_ = 1.0, k_ = 1.0, dt_ = 1e-3, den_ = 1.0;
  double y_ = 0.0, y_dot_ = 0.0;
};

/// \brief Target impedance E = M (x_c'' - x_r'') + B (x_c' - x_r') + K (x_c - x_r), per axis
/// (diagonal M, B, K). Its state is delta = x_c - x_r (m, base frame); step() takes the force
/// error E = F_r - F (N, base frame) and returns delta.
class ImpedanceFilter {
 public:
  struct Gains {
    Eigen::Vector3d mass{5.0, 5.0, 5.0};             ///< kg
    Eigen::Vector3d damping{2500, 2500, 2500};       ///< N s/m
    Eigen::Vector3d stiffness{50000, 50000, 12500};  ///< N/m
  };
  ImpedanceFilter() = default;
  ImpedanceFilter(const Gains& gains, double dt);
  const Eigen::Vector3d& step(const Eigen::Vector3d& force_error);
  /// Sets the state (anti-windup: the filter is re-synchronised with the command actually sent).
  void reset(const Eigen::Vector3d& delta = Eigen::Vector3d::Zero(),
             const Eigen::Vector3d& delta_dot = Eigen::Vector3d::Zero());
  void reset_axis(int axis, double delta, double delta_dot = 0.0);
  const Eigen::Vector3d& delta() const { return delta_; }
  const Gains& gains() const { return gains_; }

 private:
  Gains gains_;
  ImplicitSecondOrder axis_[3];
  Eigen::Vector3d delta_ = Eigen::Vector3d::Zero();
};

/// \brief The paper's adaptation law along the insertion axis,
///   k kappa' + b kappa'' + m kappa''' = s(kappa) (-gamma1 q + gamma1* q'),  q = p1 e + p2 e',
/// with e = (F - F_r) / F_r the force error normalised by the set force and the scale
///   s(kappa) = kappa + 1/K_imp,
/// the compliance of the loop the reference drives (the estimate in series with the impedance
/// spring). Why: with fixed gains the adaptation speed is proportional to the environment
/// stiffness (dF/dkappa = F_r k_e K/(K + k_e)), three decades of speed over 200-200,000 N/m.
/// Scaling by s makes dF/dln(s) ~ F_r for every stiffness, so the gains set one rate (1/s)
/// everywhere: it is adaptation in log-compliance with the floor 1/K_imp, and kappa still starts
/// at 0 (infinitely stiff, the paper's safe start). kappa is kept >= 0.
class ComplianceAdaptation {
 public:
  struct Gains {
    double k = 1.0;            ///< paper's k (dimensionless here: the law is normalised)
    double b = 0.02;           ///< s
    double m = 1e-4;           ///< s^2
    double gamma1 = 1.0;       ///< 1
    double gamma1_star = 0.0;  ///< s
    double p1 = 10.0;          ///< 1/s
    double p2 = 0.2;           ///< s (multiplies e')
    double impedance_stiffness = 12500.0;  ///< K_imp of the insertion axis, N/m (sets the floor)
  };
  ComplianceAdaptation() = default;
  ComplianceAdaptation(const Gains& gains, double dt);
  /// Restarts at kappa (m/N) with no rate.
  void reset(double kappa = 0.0);
  /// One step with the normalised error e and its time derivative e_dot (1/s); returns the
  /// candidate kappa (not yet committed: see commit()/hold()).
  double propose(double e, double e_dot);
  /// Accepts the proposed kappa.
  void commit();
  /// Rejects it (anti-windup: the command saturated): kappa stays, its rate is cleared.
  void hold();
  /// Back-calculation (anti-windup): kappa set to what the saturated command implies (>= 0).
  void set(double kappa);
  double kappa() const { return kappa_; }
  double scale() const { return kappa_ + 1.0 / gains_.impedance_stiffness; }
  const Gains& gains() const { return gains_; }

 private:
  Gains gains_;
  double dt_ = 1e-3;
  ImplicitSecondOrder rate_;  // y = kappa' (m/N/s)
  double kappa_ = 0.0, proposed_ = 0.0, q_prev_ = 0.0;
  double pending_y_ = 0.0, pending_dy_ = 0.0;
  bool has_prev_ = false;
};

/// \brief Critically damped second-order low-pass (two cascaded first-order stages) with a
/// derivative; used for the force (N) and position (m) signals so both carry the same delay.
class LowPass {
 public:
  LowPass() = default;
  LowPass(double cutoff_hz, double dt);
  double step(double x);
  void reset(double x);
  double value() const { return y2_; }
  double derivative() const { return dy_; }

 private:
  double a_ = 1.0, dt_ = 1e-3;
  double y1_ = 0.0, y2_ = 0.0, dy_ = 0.0;
  bool init_ = false;
};

}  // namespace iwm::arm
