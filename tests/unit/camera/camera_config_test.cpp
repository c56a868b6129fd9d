#include "iwm/camera/camera_config.hpp"

#include <gtest/gtest.h>

#include <fstream>

namespace iwm::camera {
namespace {

TEST(CameraConfig, DefaultsMatchTheShippedSection) {
  const auto p =
      camera_schema().load_file(std::string(IWM_SOURCE_DIR) + "/config/sections/camera.yaml");
  const auto d = camera_schema().defaults();
  for (const auto& spec : camera_schema().specs()) {
    EXPECT_TRUE(p.is_set(spec.key)) << "config/sections/camera.yaml lacks " << spec.key;
  }
  const auto a = camera_config_from(p, common::Workstation{});
  const auto b = camera_config_from(d, common::Workstation{});
  EXPECT_EQ(a.intrinsics.width, b.intrinsics.width);
  EXPECT_EQ(a.noise.subpixel, b.noise.subpixel);
  EXPECT_EQ(a.scene.pot.top_diameter_m, b.scene.pot.top_diameter_m);
  EXPECT_EQ(a.scene.soil_surface_height_m, b.scene.soil_surface_height_m);
}

TEST(CameraConfig, RejectsBadValuesNamingTheKey) {
  try {
    camera_schema().load_string("camera:\n  resolution: 1280x720\n");
    FAIL() << "must throw";
  } catch (const common::ConfigError& e) {
    EXPECT_NE(e.key().find("resolution"), std::string::npos);
  }
  const auto p = camera_schema().load_string("camera:\n  backend: file\n");
  EXPECT_THROW(camera_config_from(p, common::Workstation{}), common::ConfigError);
  const auto q = camera_schema().load_string("camera:\n  resolution: 848x480\n");
  EXPECT_EQ(camera_config_from(q, common::Workstation{}).intrinsics.width, 848u);
}

}  // namespace
}  // namespace iwm::camera
