// The Franka Panda behind ArmBackend through libfranka's external-loop API (>= 0.13).
// Compiled only with libfranka (services/arm/CMakeLists.txt), and in the unit tests against a
// test double of the same declarations (tests/unit/arm/franka_double).
#include "iwm/arm/franka_backend.hpp"

#include <franka/active_control.h>
#include <franka/exception.h>
#include <franka/rate_limiting.h>
#include <franka/robot.h>

#include <algorithm>
#include <cmath>

#include "iwm/arm/pose.hpp"
#include "iwm/common/log.hpp"

namespace iwm::arm {

namespace {

using Mode = research_interface::robot::Move::ControllerMode;

/// libfranka's poses are column-major 4x4 arrays.
std::array<double, 16> col_major(const Eigen::Isometry3d& T) {
  std::array<double, 16> a{};
  Eigen::Map<Eigen::Matrix4d>(a.data()) = T.matrix();
  return a;
}
Eigen::Isometry3d from_col_major(const std::array<double, 16>& a) {
  Eigen::Isometry3d T;
  T.matrix() = Eigen::Map<const Eigen::Matrix4d>(a.data());
  return T;
}
JointVector joints(const std::array<double, 7>& a) {
  return Eigen::Map<const JointVector>(a.data());
}

/// At most `max_angle` of the way from a to b (slerp).
Eigen::Matrix3d rotate_towards(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b,
                               double max_angle) {
  const Eigen::Quaterniond qa(a), qb(b);
  const double angle = qa.angularDistance(qb);
  if (angle <= max_angle || angle < 1e-12) return b;
  return qa.slerp(max_angle / angle, qb).toRotationMatrix();
}

}  // namespace

struct FrankaBackend::Impl {
  Impl(const FrankaOptions& o, double tool, const Eigen::Matrix3d& home_R,
       const Eigen::Vector3d& home, const Eigen::Matrix3d& probe_R)
      : opt(o),
        tool_length(tool),
        R_home(home_R),
        R_probe(probe_R),
        home_tip(home),
        robot(o.address, o.realtime_enforce ? franka::RealtimeConfig::kEnforce
                                            : franka::RealtimeConfig::kIgnore) {
    const double tq = o.collision_torque_nm, f = o.collision_force_n;
    robot.setCollisionBehavior({tq, tq, tq, tq, tq, tq, tq}, {tq, tq, tq, tq, tq, tq, tq},
                               {f, f, f, f, f, f}, {f, f, f, f, f, f});
    robot.setCartesianImpedance(o.cartesian_stiffness);
    // EE at the probe tip, whatever Desk's nominal end effector is: NE_T_EE = F_T_NE^-1 F_T_EE.
    const franka::RobotState s = robot.readOnce();
    Eigen::Isometry3d F_T_EE = Eigen::Isometry3d::Identity();
    F_T_EE.translation() = Eigen::Vector3d(0.0, 0.0, tool_length);
    robot.setEE(col_major(from_col_major(s.F_T_NE).inverse() * F_T_EE));
    robot.setK(col_major(Eigen::Isometry3d::Identity()));  // force and stiffness at the tip
    take(robot.readOnce(), 0.0);
    R_cmd = from_col_major(state.O_T_EE).linear();
  }

  /// The measurement of a state `period_s` after the previous one.
  void take(const franka::RobotState& s, double period_s) {
    const Eigen::Vector3d p = from_col_major(s.O_T_EE).translation();
    ArmMeasurement m;
    m.stamp_s = s.time.toSec();
    m.position = p;
    m.velocity = period_s > 0.0 ? Eigen::Vector3d((p - last.position) / period_s)
                                : Eigen::Vector3d::Zero();
    m.force = opt.force_sign *
              Eigen::Vector3d(s.O_F_ext_hat_K[0], s.O_F_ext_hat_K[1], s.O_F_ext_hat_K[2]);
    m.valid = s.robot_mode != franka::RobotMode::kReflex;
    m.force_seq = last.force_seq + 1;
    state = s;
    last = m;
    if (control && s.control_command_success_rate < opt.min_success_rate &&
        ++low_rate_ticks % 1000 == 1) {
      IWM_LOG_WARN("franka_loop_quality", "control_command_success_rate={:.3f} (< {:.2f})",
                   s.control_command_success_rate, opt.min_success_rate);
    }
  }

  bool recover() {
    if (fault.empty()) return true;
    try {
      robot.automaticErrorRecovery();
      take(robot.readOnce(), 0.0);
      R_cmd = from_col_major(state.O_T_EE).linear();
      IWM_LOG_INFO("franka_recovered", "after=\"{}\"", fault);
      fault.clear();
      faulted_ticks = 0;
      return true;
    } catch (const franka::Exception& e) {
      IWM_LOG_ERROR("franka_recovery_failed", "reason=\"{}\" fault=\"{}\"", e.what(), fault);
      return false;
    }
  }

  void fail(const std::string& what) {
    fault = what;
    faulted_ticks = 0;
    last.valid = false;
    control.reset();  // libfranka cancels an unfinished motion
    IWM_LOG_ERROR("franka_fault",
                  "reason=\"{}\" (the sampler's watchdog stops; automatic error recovery in 1 s)",
                  what);
  }

  /// One tick of Cartesian pose control towards the tip at x and the flange orientation R.
  /// After a fault: invalid (the sampler's watchdog stops and holds) and, kRecoverAfterTicks
  /// later, automaticErrorRecovery (again every kRetryTicks until it succeeds), so that the
  /// sampler can retract and report.
  bool tick(const Eigen::Vector3d& x, const Eigen::Matrix3d& R) {
    if (!fault.empty()) {
      last.valid = false;
      if (++faulted_ticks < kRecoverAfterTicks ||
          (faulted_ticks - kRecoverAfterTicks) % kRetryTicks != 0 || !recover()) {
        return false;
      }
    }
    try {
      if (!control) {
        control = robot.startCartesianPoseControl(Mode::kCartesianImpedance);
        auto [s, period] = control->readOnce();
        take(s, period.toSec());
        R_cmd = from_col_major(s.O_T_EE).linear();
      }
      R_cmd = rotate_towards(R_cmd, R, opt.rotation_speed_rad_s * 1e-3);
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = R_cmd;
      T.translation() = x;
      const double rot = opt.rotation_speed_rad_s;
      const std::array<double, 16> limited = franka::limitRate(
          opt.max_velocity_m_s, opt.max_acceleration_m_s2, opt.max_jerk_m_s3, 2.0 * rot, 10.0 * rot,
          1000.0 * rot, col_major(T), state.O_T_EE_c, state.O_dP_EE_c, state.O_ddP_EE_c);
      control->writeOnce(franka::CartesianPose(limited));
      auto [s, period] = control->readOnce();
      take(s, period.toSec());
      return true;
    } catch (const franka::Exception& e) {
      fail(e.what());
      return false;
    }
  }

  FrankaOptions opt;
  double tool_length;
  Eigen::Matrix3d R_home, R_probe, R_cmd = Eigen::Matrix3d::Identity();
  Eigen::Vector3d home_tip;
  franka::Robot robot;
  std::unique_ptr<franka::ActiveControlBase> control;
  franka::RobotState state;
  ArmMeasurement last;
  std::string fault;
  std::uint64_t low_rate_ticks = 0;
  static constexpr long kRecoverAfterTicks = 1000;  ///< 1 s at 1 kHz
  static constexpr long kRetryTicks = 2000;
  long faulted_ticks = 0;
  bool probing = false;    ///< between reorient() and the tip's return home
  bool left_home = false;  ///< the tip has been more than 2 cm from home since reorient()
  PandaKinematics kin;
};

FrankaBackend::FrankaBackend(const FrankaOptions& options, double tool_length_m,
                             const Eigen::Matrix3d& R_home, const Eigen::Vector3d& home_tip,
                             const Eigen::Matrix3d& R_probe) {
  if (options.address.empty()) {
    throw std::runtime_error("arm.franka.address is empty: the robot's IP or hostname");
  }
  try {
    impl_ = std::make_unique<Impl>(options, tool_length_m, R_home, home_tip, R_probe);
  } catch (const franka::Exception& e) {
    throw std::runtime_error("arm.backend franka: the robot at " + options.address +
                             " cannot be used: " + e.what());
  }
  IWM_LOG_INFO("franka_connected", "address={} realtime={} tool_length_m={}", options.address,
               options.realtime_enforce ? "enforce" : "ignore", tool_length_m);
}

FrankaBackend::~FrankaBackend() = default;

ArmMeasurement FrankaBackend::exchange(const Eigen::Vector3d& x_c, double /*dt: the robot's 1 kHz*/) {
  Impl& d = *impl_;
  // The probing orientation from reorient() until the tip has been away from home and come
  // back within 2 cm of it (the retraction's end); then the home orientation again, where the
  // camera looks at the pot.
  const bool near_home = (x_c - d.home_tip).norm() < 0.02;
  if (d.probing && !near_home) d.left_home = true;
  if (d.probing && d.left_home && near_home) d.probing = d.left_home = false;
  d.tick(x_c, d.probing ? d.R_probe : d.R_home);
  return d.last;
}

ArmMeasurement FrankaBackend::measure() const { return impl_->last; }

void FrankaBackend::reset_to(const Eigen::Vector3d& position) {
  Impl& d = *impl_;
  if (d.control) return;  // under Cartesian control already: the sampler's motion moves it
  const Eigen::Isometry3d T_f = flange_for_tip(position, d.R_home, d.tool_length);
  const JointVector q0 = joints(d.state.q);
  const IkResult ik = d.kin.inverse(T_f, q0);
  if (!ik.converged) {
    d.fail("reset_to: no joint posture reaches the tip at the home orientation");
    return;
  }
  const double span = (ik.q - q0).cwiseAbs().maxCoeff();
  // Cosine profile: peak joint speed = (pi / 2) span / T.
  const double T = std::max(0.5, M_PI / 2.0 * span / d.opt.joint_speed_rad_s);
  double t = 0.0;
  try {
    d.robot.control(
        [&](const franka::RobotState&, franka::Duration step) -> franka::JointPositions {
          t += step.toSec();
          const double f = t >= T ? 1.0 : 0.5 * (1.0 - std::cos(M_PI * t / T));
          const JointVector q = q0 + (ik.q - q0) * f;
          std::array<double, 7> out{};
          Eigen::Map<JointVector>(out.data()) = q;
          franka::JointPositions cmd(out);
          return t >= T ? franka::MotionFinished(cmd) : cmd;
        },
        franka::ControllerMode::kJointImpedance);
    d.take(d.robot.readOnce(), 0.0);
    d.R_cmd = from_col_major(d.state.O_T_EE).linear();
  } catch (const franka::Exception& e) {
    d.fail(std::string("reset_to: ") + e.what());
  }
}

bool FrankaBackend::reorient(const Eigen::Matrix3d& R) {
  Impl& d = *impl_;
  d.R_probe = R;
  d.probing = true;
  d.left_home = false;
  const Eigen::Vector3d x = d.last.position;
  // In place, until the command has turned there (a bound: twice the time it needs).
  const double angle = Eigen::Quaterniond(d.R_cmd).angularDistance(Eigen::Quaterniond(R));
  const int ticks = static_cast<int>(2000.0 * (angle / d.opt.rotation_speed_rad_s + 0.5));
  for (int i = 0; i < ticks; ++i) {
    if (!d.tick(x, R)) return false;
    if (Eigen::Quaterniond(d.R_cmd).angularDistance(Eigen::Quaterniond(R)) < 1e-9) return true;
  }
  return true;
}

const std::string& FrankaBackend::fault() const { return impl_->fault; }

bool FrankaBackend::recover() { return impl_->recover(); }

Eigen::Matrix3d FrankaBackend::commanded_rotation() const { return impl_->R_cmd; }

}  // namespace iwm::arm
