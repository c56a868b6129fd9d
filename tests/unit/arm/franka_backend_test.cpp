// The Franka backend (services/arm/src/franka) against a test double of libfranka's
// declarations (tests/unit/arm/franka_double): what it configures, where it puts the tip, a
// whole sampling through it, the limits it keeps, and what a reflex does. No libfranka or
// robot is needed; with libfranka the same source is built into iwm_arm (arm.backend franka).
#include "iwm/arm/franka_backend.hpp"

#include <gtest/gtest.h>

#include <functional>

#include "franka_fake/world.h"
#include "iwm/arm/pose.hpp"
#include "iwm/arm/sampler.hpp"
#include "iwm/common/workstation.hpp"

namespace iwm::arm {
namespace {

using franka_fake::world;

constexpr double kTool = 0.25;

struct Fixture {
  Fixture() {
    world() = franka_fake::World{};
    world().q = PandaKinematics::ready_posture();
    // Desk's nominal end effector: a Franka Hand (10.34 cm, turned -45 deg), which the backend
    // must see through to put EE at the probe's tip.
    world().F_T_NE.translation() = Eigen::Vector3d(0, 0, 0.1034);
    world().F_T_NE.linear() = Eigen::AngleAxisd(-M_PI / 4, Eigen::Vector3d::UnitZ()).matrix();
    options.address = "fake";
    R_home = observation_flange_pose(ws).linear();
    home = tip_of(observation_flange_pose(ws), kTool);
  }
  FrankaOptions options;
  common::Workstation ws;
  Eigen::Matrix3d R_home;
  Eigen::Vector3d home;
};

TEST(FrankaBackend, ConfiguresTheRobotAndPutsTheEndEffectorAtTheTip) {
  Fixture f;
  FrankaBackend b(f.options, kTool, f.R_home, f.home, probe_down_rotation());
  EXPECT_TRUE(world().set_ee && world().set_k && world().set_collision && world().set_impedance);
  const Eigen::Isometry3d F = PandaKinematics{}.forward(world().q);
  EXPECT_LT((b.measure().position - tip_of(F, kTool)).norm(), 1e-9)
      << "EE is not the tip: Desk's hand offset was not undone";
  EXPECT_TRUE(b.measure().valid);
  EXPECT_TRUE(b.fault().empty());
}

TEST(FrankaBackend, ARobotThatCannotBeReachedOrIsNotConfiguredSaysWhy) {
  Fixture f;
  f.options.address = "172.16.0.2";
  try {
    FrankaBackend b(f.options, kTool, f.R_home, f.home, probe_down_rotation());
    FAIL() << "an unreachable robot was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("172.16.0.2 cannot be used"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Connection to FCI failed"), std::string::npos) << e.what();
  }
  f.options.address.clear();
  EXPECT_THROW(FrankaBackend(f.options, kTool, f.R_home, f.home, probe_down_rotation()),
               std::runtime_error);
}

TEST(FrankaBackend, ResetMovesByJointsToHomeWithinTheSpeedLimit) {
  Fixture f;
  FrankaBackend b(f.options, kTool, f.R_home, f.home, probe_down_rotation());
  b.reset_to(f.home);
  ASSERT_TRUE(b.fault().empty()) << b.fault();
  EXPECT_LT((b.measure().position - f.home).norm(), 1e-4);
  EXPECT_TRUE(world().O_T_EE.linear().isApprox(f.R_home, 1e-3));
  EXPECT_GT(world().joint_ticks, 500);
  // Cosine profile: the peak joint step per 1 ms tick is the speed limit's.
  EXPECT_LE(world().max_joint_step_rad, f.options.joint_speed_rad_s * 1e-3 * 1.01);
}

/// A whole sampling through the backend, as iwm_arm's control loop runs it; `each_tick` sees
/// the sampler and the measurement after every exchange (tick index i).
SampleResult sample(FrankaBackend& b, const Eigen::Vector3d& home, const SampleRequest& req,
                    const std::function<void(long, const Sampler&, const ArmMeasurement&)>&
                        each_tick = {}) {
  Sampler sampler(SamplerConfig{});
  sampler.set_home(home);
  sampler.hold_at(home);
  ArmMeasurement m = b.measure();
  std::string why;
  EXPECT_TRUE(sampler.start(req, m, &why)) << why;
  for (long i = 0; i < 120000 && sampler.phase() != Phase::Done; ++i) {
    m = b.exchange(sampler.step(m), 1e-3);
    if (each_tick) each_tick(i, sampler, m);
  }
  EXPECT_EQ(sampler.phase(), Phase::Done);
  return sampler.result();
}

TEST(FrankaBackend, ASamplingRunsThroughTheRobotWithTheFlangeTurned) {
  Fixture f;
  world().surface_z = 0.14;
  world().stiffness_n_per_m = 3000.0;
  FrankaBackend b(f.options, kTool, f.R_home, f.home, probe_down_rotation());
  b.reset_to(f.home);
  // The soil-surface planner's yaw: the camera on the free side.
  const Eigen::Matrix3d R = probe_down_rotation(M_PI / 4);
  const Eigen::Vector3d before = b.measure().position;
  ASSERT_TRUE(b.reorient(R)) << b.fault();
  EXPECT_TRUE(world().O_T_EE.linear().isApprox(R, 1e-6));
  EXPECT_LT((b.measure().position - before).norm(), 1e-9) << "the tip moved while turning";
  SampleRequest req;
  req.request_id = "franka-1";
  req.target = {0.02, 0.52, 0.14};
  req.force_n = 10.0;
  req.max_depth_m = 0.06;
  req.hold_s = 0.5;
  req.approach_yaw_rad = M_PI / 4;
  // The probe stays vertical (the flange at the yaw) from the turn to the end of the hold.
  double worst_tilt = 0.0;
  const SampleResult r = sample(b, f.home, req, [&](long, const Sampler& s, const ArmMeasurement&) {
    if (s.phase() == Phase::Approach || s.phase() == Phase::Descend || s.phase() == Phase::Hold) {
      worst_tilt = std::max(worst_tilt, Eigen::Quaterniond(world().O_T_EE.linear())
                                            .angularDistance(Eigen::Quaterniond(R)));
    }
  });
  EXPECT_LT(worst_tilt, 1e-9) << "the flange turned away from the probing orientation";
  EXPECT_EQ(r.status, "ok") << r.reason;
  EXPECT_NEAR(r.final_force_n, 10.0, 0.2);
  EXPECT_NEAR(r.insertion_depth_m, 10.0 / 3000.0, 1e-3);
  EXPECT_TRUE(r.contact);
  EXPECT_TRUE(b.fault().empty()) << b.fault();
  // No command jumped (the robot's discontinuity reflex never fired), the rate limit held.
  EXPECT_LE(world().max_cartesian_step_m, f.options.max_velocity_m_s * 1e-3 * 1.001);
  EXPECT_LE(world().max_cartesian_step_rad, 2.0 * f.options.rotation_speed_rad_s * 1e-3 * 1.001);
  // Back home, turned back to the home orientation (the camera looks at the pot again).
  EXPECT_LT((b.measure().position - f.home).norm(), 2e-3);
  for (int i = 0; i < 5000; ++i) b.exchange(f.home, 1e-3);
  EXPECT_TRUE(world().O_T_EE.linear().isApprox(f.R_home, 1e-6));
}

TEST(FrankaBackend, AReflexStopsTheSamplingThenTheRobotRecoversAndRetracts) {
  Fixture f;
  world().surface_z = 0.14;
  FrankaBackend b(f.options, kTool, f.R_home, f.home, probe_down_rotation());
  b.reset_to(f.home);
  ASSERT_TRUE(b.reorient(probe_down_rotation()));
  world().fail_at_tick = world().cartesian_ticks + 800;  // during the approach
  SampleRequest req;
  req.request_id = "franka-reflex";
  req.target = {0.0, 0.52, 0.14};
  req.max_depth_m = 0.06;
  long first_invalid = -1, valid_again = -1;
  const SampleResult r = sample(b, f.home, req, [&](long i, const Sampler&, const ArmMeasurement& m) {
    if (!m.valid) {
      if (first_invalid < 0) {
        first_invalid = i;
        EXPECT_NE(b.fault().find("communication_constraints_violation"), std::string::npos)
            << b.fault();
      }
    } else if (first_invalid >= 0 && valid_again < 0) {
      valid_again = i;
    }
  });
  EXPECT_EQ(r.status, "watchdog") << r.reason;
  // Invalid for the second before the recovery, then control again: the retraction home.
  EXPECT_GE(first_invalid, 0);
  EXPECT_NEAR(static_cast<double>(valid_again - first_invalid), 1000.0, 2.0);
  EXPECT_EQ(world().recoveries, 1);
  EXPECT_TRUE(b.fault().empty());
  EXPECT_EQ(world().controls_started, 2) << "control restarts after the recovery";
  EXPECT_LT((b.measure().position - f.home).norm(), 2e-3);
  // A recovery that is refused keeps the fault.
  EXPECT_TRUE(b.recover());
}

}  // namespace
}  // namespace iwm::arm
