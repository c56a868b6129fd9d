// The views of a visit (issue 13): the observation pose first, then reachable views from other
// sides, each with joint angles whose forward kinematics give its camera pose.
#include "iwm/arm/views.hpp"

#include <gtest/gtest.h>

#include <cmath>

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

TEST(PlanViews, AnUnreachableObservationPoseSaysSo) {
  common::Workstation ws = common::load_workstation(IWM_WORKSTATION_SECTION);
  ws.observe_camera_position = Eigen::Vector3d(0.0, 2.5, 0.6);  // 2.5 m away: out of reach
  std::string why;
  EXPECT_TRUE(plan_views(ws, PandaKinematics{}, ViewPlanSettings{}, &why).empty());
  EXPECT_NE(why.find("not reachable"), std::string::npos) << why;
}

}  // namespace
}  // namespace iwm::arm
