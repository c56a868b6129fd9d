#include "iwm/arm/kinematics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace iwm::arm {

namespace {
constexpr double kPi = std::numbers::pi;

Eigen::Isometry3d dh_transform(const DhRow& r, double theta) {
  const double ca = std::cos(r.alpha), sa = std::sin(r.alpha);
  const double ct = std::cos(theta), st = std::sin(theta);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  // RotX(alpha) TransX(a) RotZ(theta) TransZ(d)
  T.matrix() << ct, -st, 0, r.a,         //
      st * ca, ct * ca, -sa, -sa * r.d,  //
      st * sa, ct * sa, ca, ca * r.d,    //
      0, 0, 0, 1;
  return T;
}

Eigen::Vector3d orientation_error(const Eigen::Matrix3d& target, const Eigen::Matrix3d& current) {
  const Eigen::AngleAxisd aa(target * current.transpose());
  return aa.axis() * aa.angle();
}
}  // namespace

const std::array<DhRow, 7>& PandaKinematics::dh() {
  static const std::array<DhRow, 7> rows{{
      {0.0, 0.333, 0.0},
      {0.0, 0.0, -kPi / 2},
      {0.0, 0.316, kPi / 2},
      {0.0825, 0.0, kPi / 2},
      {-0.0825, 0.384, -kPi / 2},
      {0.0, 0.0, kPi / 2},
      {0.088, 0.0, kPi / 2},
  }};
  return rows;
}

JointVector PandaKinematics::lower_limits() {
  JointVector l;
  l << -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973;
  return l;
}

JointVector PandaKinematics::upper_limits() {
  JointVector u;
  u << 2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973;
  return u;
}

JointVector PandaKinematics::ready_posture() {
  JointVector q;
  q << 0.0, -kPi / 4, 0.0, -3 * kPi / 4, 0.0, kPi / 2, kPi / 4;
  return q;
}

std::array<Eigen::Isometry3d, 8> PandaKinematics::frames(const JointVector& q) const {
  std::array<Eigen::Isometry3d, 8> out;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 7; ++i) {
    T = T * dh_transform(dh()[static_cast<std::size_t>(i)], q(i));
    out[static_cast<std::size_t>(i)] = T;
  }
  out[7] = T * Eigen::Translation3d(0.0, 0.0, kFlangeOffset);
  return out;
}

Eigen::Isometry3d PandaKinematics::forward(const JointVector& q) const { return frames(q)[7]; }

Jacobian PandaKinematics::jacobian(const JointVector& q) const {
  const auto f = frames(q);
  const Eigen::Vector3d p_f = f[7].translation();
  Jacobian J;
  for (int i = 0; i < 7; ++i) {
    const auto& Ti = f[static_cast<std::size_t>(i)];
    const Eigen::Vector3d z = Ti.linear().col(2);
    J.block<3, 1>(0, i) = z.cross(p_f - Ti.translation());
    J.block<3, 1>(3, i) = z;
  }
  return J;
}

IkResult PandaKinematics::inverse(const Eigen::Isometry3d& T_0_f, const JointVector& seed,
                                  const IkOptions& options) const {
  return inverse(T_0_f, seed, options, ready_posture());
}

IkResult PandaKinematics::inverse(const Eigen::Isometry3d& T_0_f, const JointVector& seed,
                                  const IkOptions& o, const JointVector& rest) const {
  const JointVector lo = lower_limits(), hi = upper_limits();
  IkResult r;
  r.q = seed.cwiseMax(lo).cwiseMin(hi);
  const double lambda2 = o.damping * o.damping;
  for (r.iterations = 0; r.iterations < o.max_iterations; ++r.iterations) {
    const Eigen::Isometry3d T = forward(r.q);
    Eigen::Matrix<double, 6, 1> err;
    err.head<3>() = T_0_f.translation() - T.translation();
    err.tail<3>() = orientation_error(T_0_f.linear(), T.linear());
    r.position_error = err.head<3>().norm();
    r.orientation_error = err.tail<3>().norm();
    if (r.position_error < o.position_tolerance && r.orientation_error < o.orientation_tolerance) {
      r.converged = true;
      return r;
    }
    const Jacobian J = jacobian(r.q);
    const Eigen::Matrix<double, 6, 6> A =
        J * J.transpose() + lambda2 * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, 7, 6> J_pinv =
        J.transpose() * A.ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
    JointVector dq = J_pinv * err;
    const Eigen::Matrix<double, 7, 7> N = Eigen::Matrix<double, 7, 7>::Identity() - J_pinv * J;
    // The damped pseudo-inverse leaks the null-space pull into the task; fade it out near the
    // solution so the task converges to tolerance.
    const double fade = std::min(1.0, (r.position_error + 0.1 * r.orientation_error) / 0.01);
    dq += N * (o.nullspace_gain * fade * (rest - r.q));
    const double m = dq.cwiseAbs().maxCoeff();
    if (m > o.max_step) dq *= o.max_step / m;
    r.q = (r.q + dq).cwiseMax(lo).cwiseMin(hi);
  }
  const Eigen::Isometry3d T = forward(r.q);
  r.position_error = (T_0_f.translation() - T.translation()).norm();
  r.orientation_error = orientation_error(T_0_f.linear(), T.linear()).norm();
  r.converged =
      r.position_error < o.position_tolerance && r.orientation_error < o.orientation_tolerance;
  return r;
}

}  // namespace iwm::arm
