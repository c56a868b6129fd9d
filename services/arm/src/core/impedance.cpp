#include "iwm/arm/impedance.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace iwm::arm {

ImplicitSecondOrder::ImplicitSecondOrder(double m, double b, double k, double dt)
    : m_(m), b_(b), k_(k), dt_(dt), den_(m + dt * b + dt * dt * k) {}

double ImplicitSecondOrder::step(double u) {
  // v+ = (m v + dt (u - k y)) / (m + dt b + dt^2 k);  y+ = y + dt v+
  y_dot_ = (m_ * y_dot_ + dt_ * (u - k_ * y_)) / den_;
  y_ += dt_ * y_dot_;
  return y_;
}

ImpedanceFilter::ImpedanceFilter(const Gains& gains, double dt) : gains_(gains) {
  for (int i = 0; i < 3; ++i) {
    axis_[i] = ImplicitSecondOrder(gains.mass(i), gains.damping(i), gains.stiffness(i), dt);
  }
}

const Eigen::Vector3d& ImpedanceFilter::step(const Eigen::Vector3d& force_error) {
  for (int i = 0; i < 3; ++i) delta_(i) = axis_[i].step(force_error(i));
  return delta_;
}

void ImpedanceFilter::reset(const Eigen::Vector3d& delta, const Eigen::Vector3d& delta_dot) {
  for (int i = 0; i < 3; ++i) axis_[i].reset(delta(i), delta_dot(i));
  delta_ = delta;
}

void ImpedanceFilter::reset_axis(int axis, double delta, double delta_dot) {
  axis_[axis].reset(delta, delta_dot);
  delta_(axis) = delta;
}

ComplianceAdaptation::ComplianceAdaptation(const Gains& gains, double dt)
    : gains_(gains), dt_(dt), rate_(gains.m, gains.b, gains.k, dt) {}

void ComplianceAdaptation::reset(double kappa) {
  kappa_ = std::max(0.0, kappa);
  proposed_ = kappa_;
  rate_.reset();
  has_prev_ = false;
}

double ComplianceAdaptation::propose(double e, double e_dot) {
  const double q = gains_.p1 * e + gains_.p2 * e_dot;
  const double q_dot = has_prev_ ? (q - q_prev_) / dt_ : 0.0;
  q_prev_ = q;
  has_prev_ = true;
  const double u = scale() * (-gains_.gamma1 * q + gains_.gamma1_star * q_dot);
  const double saved_y = rate_.y(), saved_dy = rate_.y_dot();
  const double kappa_rate = rate_.step(u);
  proposed_ = std::max(0.0, kappa_ + dt_ * kappa_rate);
  // The filter state advances only on commit(); keep the pre-step state for hold().
  pending_y_ = rate_.y();
  pending_dy_ = rate_.y_dot();
  rate_.reset(saved_y, saved_dy);
  return proposed_;
}

void ComplianceAdaptation::commit() {
  rate_.reset(pending_y_, pending_dy_);
  if (proposed_ <= 0.0 && pending_y_ < 0.0) rate_.reset();  // kappa pinned at 0: no windup
  kappa_ = proposed_;
}

void ComplianceAdaptation::set(double kappa) {
  // The rate filter has no integrator, so it cannot wind up: keep its state (clearing it at
  // every saturated step would make the adaptation chatter); only kappa is back-calculated.
  rate_.reset(pending_y_, pending_dy_);
  kappa_ = std::max(0.0, kappa);
  proposed_ = kappa_;
}

void ComplianceAdaptation::hold() {
  rate_.reset();
  proposed_ = kappa_;
}

LowPass::LowPass(double cutoff_hz, double dt) : dt_(dt) {
  const double w = 2.0 * std::numbers::pi * cutoff_hz;
  a_ = (w * dt) / (1.0 + w * dt);
}

double LowPass::step(double x) {
  if (!init_) reset(x);
  const double prev = y2_;
  y1_ += a_ * (x - y1_);
  y2_ += a_ * (y1_ - y2_);
  dy_ = (y2_ - prev) / dt_;
  return y2_;
}

void LowPass::reset(double x) {
  y1_ = y2_ = x;
  dy_ = 0.0;
  init_ = true;
}

}  // namespace iwm::arm
