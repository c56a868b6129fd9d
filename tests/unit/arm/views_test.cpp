// The views of a visit (issue 13): the observation pose first, then reachable views from other
// sides, each with joint angles whose forward kinematics give its camera pose.
#include "iwm/arm/views.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "iwm/arm/pose.hpp"

namespace iwm::arm {
namespace {

TEST(PlanViews, ObservationFirstThenReachableViewsFromOtherSides) {
  const common::Workstation ws = common::load_workstation(IWM_WORKSTATION_SECTION);
  const PandaKinematics kin;
  ViewPlanSettings s;
  s.views = 3;
  std::string why;
  const auto views = plan_views(ws, kin, s, &why);
  ASSERT_EQ(views.size(), 3u) << why;
  EXPECT_TRUE(views[0].T_base_camera.translation().isApprox(ws.observe_camera_position, 1e-9));
  const Eigen::Vector3d look = ws.observe_look_at;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const auto& v = views[i];
    SCOPED_TRACE("view " + std::to_string(i));
    // The joint angles reach the camera pose (within the IK's tolerance) and their limits.
    const Eigen::Isometry3d T_c = kin.forward(v.q) * ws.T_flange_camera;
    EXPECT_LT((T_c.translation() - v.T_base_camera.translation()).norm(), 2e-4);
    EXPECT_TRUE((v.q.array() >= PandaKinematics::lower_limits().array() - 1e-9).all());
    EXPECT_TRUE((v.q.array() <= PandaKinematics::upper_limits().array() + 1e-9).all());
    // Looking at the pot, from above the table's clearance.
    const Eigen::Vector3d axis = v.T_base_camera.linear().col(2);
    const Eigen::Vector3d to_look = (look - v.T_base_camera.translation()).normalized();
    EXPECT_GT(axis.dot(to_look), std::cos(1e-3));
    for (const auto& f : kin.frames(v.q)) {
      if (f.translation().head<2>().norm() > 0.15) {
        EXPECT_GT(f.translation().z(), s.link_clearance_m - 1e-9);
      }
    }
  }
  // The other views come from other sides: at least 40 deg between any two viewing directions
  // (the observation pose and views 90 deg round the pot at 55 deg elevation: 47 deg).
  for (std::size_t i = 0; i < views.size(); ++i) {
    for (std::size_t j = i + 1; j < views.size(); ++j) {
      const Eigen::Vector3d a = (views[i].T_base_camera.translation() - look).normalized();
      const Eigen::Vector3d b = (views[j].T_base_camera.translation() - look).normalized();
      EXPECT_GT(std::acos(a.dot(b)) * 180.0 / M_PI, 40.0) << i << " " << j;
    }
  }
  s.views = 1;
  EXPECT_EQ(plan_views(ws, kin, s).size(), 1u);
}

// The arm moves 0 -> 1 -> 2 and back to 0 by joint-linear moves: every configuration on them
// (checked here 10 x finer than the planner does) keeps the links above the table and out of
// the pot's column. A move that swings the flange through the pot's column is refused even
// though both its ends are clear.
TEST(PlanViews, TheMovesBetweenViewsStayClearOfTheWorkstation) {
  const common::Workstation ws = common::load_workstation(IWM_WORKSTATION_SECTION);
  const PandaKinematics kin;
  ViewPlanSettings s;
  s.views = 3;
  const auto views = plan_views(ws, kin, s);
  ASSERT_EQ(views.size(), 3u);
  ViewPlanSettings fine = s;
  fine.move_check_step_rad = s.move_check_step_rad / 10.0;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const auto& next = views[(i + 1) % views.size()];
    EXPECT_TRUE(move_clear(ws, kin, fine, views[i].q, next.q)) << i;
  }
  // Both ends clear, the middle through the column: the probing posture with the flange 30 cm
  // over the table above the pot's axis, and joint 1 swung by +-1.2 rad from it.
  const Eigen::Vector3d tip(ws.pot_center.x(), ws.pot_center.y(), 0.05);
  const IkResult ik = kin.inverse(flange_for_tip(tip, probe_down_rotation(), 0.25), seed_towards(tip));
  ASSERT_TRUE(ik.converged);
  const JointVector mid = ik.q;
  bool low_in_column = false;
  for (const auto& f : kin.frames(mid)) {
    const double r = (f.translation().head<2>() - ws.pot_center).norm();
    low_in_column = low_in_column || (r < s.pot_radius_m + s.pot_clearance_m &&
                                      f.translation().z() < ws.table_z + s.pot_height_m + 0.25);
  }
  ASSERT_TRUE(low_in_column) << "the test's middle configuration is not in the pot's column";
  EXPECT_FALSE(configuration_clear(ws, kin, s, mid));
  JointVector a = mid, b = mid;
  a(0) -= 1.2;
  b(0) += 1.2;
  ASSERT_TRUE(configuration_clear(ws, kin, s, a));
  ASSERT_TRUE(configuration_clear(ws, kin, s, b));
  EXPECT_FALSE(move_clear(ws, kin, s, a, b));
}

TEST(PlanViews, AnUnreachableObservationPoseSaysSo) {
  common::Workstation ws = common::load_workstation(IWM_WORKSTATION_SECTION);
  ws.observe_camera_position = Eigen::Vector3d(0.0, 2.5, 0.6);  // 2.5 m away: out of reach
  std::string why;
  EXPECT_TRUE(plan_views(ws, PandaKinematics{}, ViewPlanSettings{}, &why).empty());
  EXPECT_NE(why.find("not reachable"), std::string::npos) << why;
}

}  // namespace
}  // namespace iwm::arm
