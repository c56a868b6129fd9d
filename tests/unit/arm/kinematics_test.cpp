#include "iwm/arm/kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "iwm/arm/pose.hpp"
#include "iwm/common/workstation.hpp"

namespace iwm::arm {
namespace {

TEST(PandaKinematics, ZeroPostureFlangeAboveBasePointingDown) {
  // q = 0: all links stacked: z = 0.333 + 0.316 + 0.384 - 0.107 (flange back down along joint
  // 7's axis, which points down), x = a4 - a5 + a7 = 0.0825 - 0.0825 + 0.088.
  PandaKinematics k;
  const Eigen::Isometry3d T = k.forward(JointVector::Zero());
  EXPECT_NEAR(T.translation().x(), 0.088, 1e-9);
  EXPECT_NEAR(T.translation().y(), 0.0, 1e-9);
  EXPECT_NEAR(T.translation().z(), 0.926, 1e-9);
  EXPECT_TRUE(T.linear().isApprox(probe_down_rotation(), 1e-9));
}

TEST(PandaKinematics, ReadyPostureMatchesLibfranka) {
  // libfranka reports O_T_EE = (0.3069, 0, 0.4869) at the ready posture with the Franka hand,
  // whose EE frame is 0.1034 m beyond the flange along the (downward) flange z axis.
  PandaKinematics k;
  const Eigen::Isometry3d T = k.forward(PandaKinematics::ready_posture());
  EXPECT_NEAR(T.translation().x(), 0.3069, 2e-4);
  EXPECT_NEAR(T.translation().y(), 0.0, 1e-9);
  EXPECT_NEAR(T.translation().z(), 0.4869 + 0.1034, 2e-4);
  EXPECT_NEAR(T.linear().col(2).z(), -1.0, 1e-9);
}

TEST(PandaKinematics, Joint1RotatesTheWholeArmAboutZ) {
  PandaKinematics k;
  JointVector q = JointVector::Zero();
  q(0) = std::numbers::pi / 2;
  const Eigen::Isometry3d T = k.forward(q);
  EXPECT_NEAR(T.translation().x(), 0.0, 1e-9);
  EXPECT_NEAR(T.translation().y(), 0.088, 1e-9);
  EXPECT_NEAR(T.translation().z(), 0.926, 1e-9);
}

TEST(PandaKinematics, JacobianMatchesFiniteDifferences) {
  PandaKinematics k;
  JointVector q;
  q << 0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.6;
  const Jacobian J = k.jacobian(q);
  const double h = 1e-7;
  for (int i = 0; i < 7; ++i) {
    JointVector qp = q, qm = q;
    qp(i) += h;
    qm(i) -= h;
    const Eigen::Vector3d dp =
        (k.forward(qp).translation() - k.forward(qm).translation()) / (2 * h);
    EXPECT_LT((dp - J.block<3, 1>(0, i)).norm(), 1e-6) << "joint " << i;
    const Eigen::AngleAxisd dR(k.forward(qp).linear() * k.forward(qm).linear().transpose());
    EXPECT_LT((dR.axis() * dR.angle() / (2 * h) - J.block<3, 1>(3, i)).norm(), 1e-6)
        << "joint " << i;
  }
}

TEST(PandaKinematics, InverseRoundTripFromRandomPostures) {
  PandaKinematics k;
  std::mt19937 rng(7);
  const JointVector lo = PandaKinematics::lower_limits(), hi = PandaKinematics::upper_limits();
  int converged = 0;
  for (int n = 0; n < 20; ++n) {
    JointVector q;
    for (int i = 0; i < 7; ++i) {
      std::uniform_real_distribution<double> u(lo(i) + 0.3, hi(i) - 0.3);
      q(i) = u(rng);
    }
    const Eigen::Isometry3d T = k.forward(q);
    JointVector seed = q;
    for (int i = 0; i < 7; ++i) seed(i) += 0.15 * ((i % 2) ? 1 : -1);
    const IkResult r = k.inverse(T, seed);
    if (r.converged) ++converged;
    EXPECT_LT((k.forward(r.q).translation() - T.translation()).norm(), 1e-4);
    EXPECT_TRUE(((r.q.array() >= lo.array()) && (r.q.array() <= hi.array())).all());
  }
  EXPECT_GE(converged, 19);
}

TEST(PandaKinematics, ReachesTheSamplingAndObservationPoses) {
  PandaKinematics k;
  const iwm::common::Workstation ws;
  const Eigen::Isometry3d obs = observation_flange_pose(ws);
  const IkResult ro = k.inverse(obs, seed_towards(obs.translation()));
  EXPECT_TRUE(ro.converged) << ro.position_error << " " << ro.orientation_error;
  for (double z : {0.05, 0.15, 0.30}) {
    const Eigen::Vector3d tip(0.0, 0.48, z);
    const Eigen::Isometry3d T = flange_for_tip(tip, probe_down_rotation(), 0.12);
    const IkResult r = k.inverse(T, seed_towards(tip));
    EXPECT_TRUE(r.converged) << "z " << z << " err " << r.position_error;
    EXPECT_NEAR((tip_of(k.forward(r.q), 0.12) - tip).norm(), 0.0, 1e-4);
  }
}

// The soil-surface planner turns the flange about the vertical to put the camera on the free
// side (soil_surface.occupancy.approach_yaws_deg): every shipped yaw must be reachable over
// the whole soil disk with the shipped 25 cm tool, from the safe height down to full depth.
TEST(PandaKinematics, EveryApproachYawIsReachableOverTheSoilDisk) {
  PandaKinematics k;
  const iwm::common::Workstation ws;
  int tried = 0;
  // (-90 and -135 deg need joint 7 beyond its limit at some of these tips: not shipped.)
  for (const double deg : {0.0, 45.0, -45.0, 90.0, 135.0, 180.0}) {
    const Eigen::Matrix3d R = probe_down_rotation(deg * M_PI / 180.0);
    EXPECT_NEAR((R * Eigen::Vector3d::UnitZ() - Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-12);
    for (const double a : {0.0, 90.0, 180.0, 270.0}) {
      for (const double rad : {0.0, 0.085}) {
        for (const double z : {0.06, 0.14, 0.26}) {
          const Eigen::Vector3d tip(ws.pot_center.x() + rad * std::cos(a * M_PI / 180.0),
                                    ws.pot_center.y() + rad * std::sin(a * M_PI / 180.0), z);
          const Eigen::Isometry3d T = flange_for_tip(tip, R, 0.25);
          const IkResult r = k.inverse(T, seed_towards(tip));
          ++tried;
          EXPECT_TRUE(r.converged && r.position_error < 1e-4)
              << "yaw " << deg << " tip " << tip.transpose() << " err " << r.position_error;
        }
      }
    }
  }
  EXPECT_EQ(tried, 6 * 4 * 2 * 3);
}

TEST(PandaKinematics, UnreachableTargetDoesNotConverge) {
  PandaKinematics k;
  const Eigen::Isometry3d T = flange_for_tip({0.0, 1.5, 0.2}, probe_down_rotation(), 0.12);
  EXPECT_FALSE(k.inverse(T, seed_towards(T.translation())).converged);
}

}  // namespace
}  // namespace iwm::arm
