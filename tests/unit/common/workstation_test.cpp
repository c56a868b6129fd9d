#include "iwm/common/workstation.hpp"

#include <gtest/gtest.h>

namespace iwm::common {
namespace {

TEST(Workstation, DefaultsAreRigidAndLoad) {
  const Workstation w = workstation_from(workstation_schema().defaults());
  EXPECT_TRUE(w.T_flange_camera.linear().isUnitary(1e-9));
  EXPECT_DOUBLE_EQ(w.pot_center.y(), 0.55);
}

TEST(Workstation, RejectsNonRigidHandEye) {
  try {
    workstation_from(workstation_schema().load_string(
        "workstation:\n  hand_eye_T_flange_camera: [2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n", "w.yaml"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "workstation.hand_eye_T_flange_camera");
  }
}

TEST(Workstation, RejectsInvertedReach) {
  EXPECT_THROW(workstation_from(workstation_schema().load_string(
                   "workstation: {reach_m: [0.3, -0.3, 0.8]}", "w.yaml")),
               ConfigError);
}

TEST(Workstation, LookAtAimsTheOpticalAxis) {
  const Eigen::Vector3d eye(0, 0.2, 0.6), target(0, 0.55, 0.1);
  const Eigen::Isometry3d T = look_at(eye, target);
  EXPECT_TRUE(T.linear().isUnitary(1e-9));
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-9);
  const Eigen::Vector3d in_cam = T.inverse() * target;
  EXPECT_NEAR(in_cam.x(), 0.0, 1e-9);
  EXPECT_NEAR(in_cam.y(), 0.0, 1e-9);
  EXPECT_NEAR(in_cam.z(), (target - eye).norm(), 1e-9);
  // Image "down" (camera +y) points down in the world.
  EXPECT_LT((T.linear() * Eigen::Vector3d::UnitY()).z(), 0.0);
  // Straight down is handled too.
  EXPECT_TRUE(look_at(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 0)).linear().isUnitary(1e-9));
}

}  // namespace
}  // namespace iwm::common
