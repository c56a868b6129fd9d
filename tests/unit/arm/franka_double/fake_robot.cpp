// The Franka test double's robot: libfranka's declarations (include/franka) over a simulated
// Panda that tracks its command exactly (joint positions through PandaKinematics, Cartesian
// poses as commanded) and refuses what a real one would: an unreachable address, a command
// that jumps, a motion after a reflex until automaticErrorRecovery.
#include <franka/active_control.h>
#include <franka/exception.h>
#include <franka/rate_limiting.h>
#include <franka/robot.h>

#include <cmath>

#include "franka_fake/world.h"
#include "iwm/arm/kinematics.hpp"

namespace franka_fake {
World& world() {
  static World w;
  return w;
}
}  // namespace franka_fake

namespace franka {
namespace {

using franka_fake::world;

std::array<double, 16> col(const Eigen::Isometry3d& T) {
  std::array<double, 16> a{};
  Eigen::Map<Eigen::Matrix4d>(a.data()) = T.matrix();
  return a;
}
Eigen::Isometry3d from_col(const std::array<double, 16>& a) {
  Eigen::Isometry3d T;
  T.matrix() = Eigen::Map<const Eigen::Matrix4d>(a.data());
  return T;
}

Eigen::Isometry3d ee_of_flange(const Eigen::Isometry3d& O_T_F) {
  return O_T_F * world().F_T_NE * from_col(world().NE_T_EE);
}

RobotState state_now(Duration time) {
  auto& w = world();
  RobotState s;
  s.F_T_NE = col(w.F_T_NE);
  s.O_T_EE = col(w.O_T_EE);
  s.O_T_EE_c = s.O_T_EE;
  for (int i = 0; i < 7; ++i) s.q[static_cast<std::size_t>(i)] = w.q(i);
  const double z = w.O_T_EE.translation().z();
  const double f = z < w.surface_z ? w.stiffness_n_per_m * (w.surface_z - z) : 0.0;
  s.O_F_ext_hat_K[2] = w.force_sign * f;
  s.control_command_success_rate = 1.0;
  s.robot_mode = w.faulted ? RobotMode::kReflex : RobotMode::kIdle;
  s.time = time;
  return s;
}

Duration& clock() {
  static Duration t;
  return t;
}

class FakeCartesianControl final : public ActiveControlBase {
 public:
  FakeCartesianControl() { ++world().controls_started; }
  std::pair<RobotState, Duration> readOnce() override {
    auto& w = world();
    if (w.faulted) throw ControlException("readOnce: the motion was aborted (" + w.fail_reason + ")");
    const Duration period = first_ ? Duration(0) : Duration(1);
    first_ = false;
    clock() += period;
    RobotState s = state_now(clock());
    s.O_dP_EE_c = last_twist_;
    s.robot_mode = RobotMode::kMove;
    return {s, period};
  }
  void writeOnce(const CartesianPose& cmd) override {
    auto& w = world();
    if (w.faulted) throw ControlException("writeOnce after a reflex");
    ++w.cartesian_ticks;
    if (w.fail_at_tick > 0 && w.cartesian_ticks == w.fail_at_tick) {
      w.faulted = true;
      throw ControlException(w.fail_reason);
    }
    const Eigen::Isometry3d T = from_col(cmd.O_T_EE);
    const double step = (T.translation() - w.O_T_EE.translation()).norm();
    const double rot =
        Eigen::Quaterniond(T.linear()).angularDistance(Eigen::Quaterniond(w.O_T_EE.linear()));
    w.max_cartesian_step_m = std::max(w.max_cartesian_step_m, step);
    w.max_cartesian_step_rad = std::max(w.max_cartesian_step_rad, rot);
    if (step > w.max_step_m || rot > w.max_step_rad) {
      w.faulted = true;
      throw ControlException("cartesian_motion_generator_velocity_discontinuity");
    }
    const Eigen::Vector3d v = (T.translation() - w.O_T_EE.translation()) / 1e-3;
    last_twist_ = {v.x(), v.y(), v.z(), 0.0, 0.0, 0.0};
    w.O_T_EE = T;
  }

 private:
  bool first_ = true;
  std::array<double, 6> last_twist_{};
};

}  // namespace

Robot::Robot(const std::string& franka_address, RealtimeConfig, size_t) {
  if (franka_address != world().reachable_address) {
    throw NetworkException("libfranka: Connection to FCI failed (" + franka_address + ")");
  }
  world().O_T_EE = ee_of_flange(iwm::arm::PandaKinematics{}.forward(world().q));
}
Robot::~Robot() noexcept = default;

void Robot::control(std::function<JointPositions(const RobotState&, franka::Duration)> callback,
                    ControllerMode, bool, double) {
  auto& w = world();
  if (w.faulted) throw ControlException("control: the robot is in reflex mode");
  const iwm::arm::PandaKinematics kin;
  Duration step(0);
  for (int i = 0; i < 600000; ++i) {
    clock() += step;
    const JointPositions cmd = callback(state_now(clock()), step);
    Eigen::Matrix<double, 7, 1> q;
    for (int j = 0; j < 7; ++j) q(j) = cmd.q[static_cast<std::size_t>(j)];
    w.max_joint_step_rad = std::max(w.max_joint_step_rad, (q - w.q).cwiseAbs().maxCoeff());
    w.q = q;
    w.O_T_EE = ee_of_flange(kin.forward(q));
    ++w.joint_ticks;
    if (cmd.motion_finished) return;
    step = Duration(1);
  }
  throw ControlException("control: the motion did not finish");
}

RobotState Robot::readOnce() { return state_now(clock()); }

void Robot::setCollisionBehavior(const std::array<double, 7>&, const std::array<double, 7>&,
                                 const std::array<double, 6>&, const std::array<double, 6>&) {
  world().set_collision = true;
}
void Robot::setCartesianImpedance(const std::array<double, 6>&) { world().set_impedance = true; }
void Robot::setK(const std::array<double, 16>&) { world().set_k = true; }
void Robot::setEE(const std::array<double, 16>& NE_T_EE) {
  auto& w = world();
  w.set_ee = true;
  const Eigen::Isometry3d F = w.O_T_EE * from_col(w.NE_T_EE).inverse() * w.F_T_NE.inverse();
  w.NE_T_EE = NE_T_EE;
  w.O_T_EE = ee_of_flange(F);
}
void Robot::automaticErrorRecovery() {
  ++world().recoveries;
  world().faulted = false;
}
std::unique_ptr<ActiveControlBase> Robot::startCartesianPoseControl(
    const research_interface::robot::Move::ControllerMode&) {
  if (world().faulted) throw ControlException("startCartesianPoseControl: reflex mode");
  return std::make_unique<FakeCartesianControl>();
}

std::array<double, 16> limitRate(double max_v, double max_a, double, double max_w, double, double,
                                 const std::array<double, 16>& O_T_EE_c,
                                 const std::array<double, 16>& last_O_T_EE_c,
                                 const std::array<double, 6>& last_O_dP_EE_c,
                                 const std::array<double, 6>&) {
  // Velocity and acceleration of the translation, velocity of the rotation, per 1 ms.
  const double dt = 1e-3;
  const Eigen::Isometry3d T = from_col(O_T_EE_c), L = from_col(last_O_T_EE_c);
  const Eigen::Vector3d v_last(last_O_dP_EE_c[0], last_O_dP_EE_c[1], last_O_dP_EE_c[2]);
  Eigen::Vector3d v = (T.translation() - L.translation()) / dt;
  if (v.norm() > max_v) v *= max_v / v.norm();
  Eigen::Vector3d a = (v - v_last) / dt;
  if (a.norm() > max_a) v = v_last + a * (max_a / a.norm()) * dt;
  if (v.norm() > max_v) v *= max_v / v.norm();
  Eigen::Isometry3d out = T;
  out.translation() = L.translation() + v * dt;
  const Eigen::Quaterniond qa(L.linear()), qb(T.linear());
  const double ang = qa.angularDistance(qb);
  if (ang > max_w * dt) out.linear() = qa.slerp(max_w * dt / ang, qb).toRotationMatrix();
  return col(out);
}

}  // namespace franka
