#include "iwm/camera/camera_config.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "iwm/camera/backend.hpp"
#include "iwm/camera/cloud_io.hpp"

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
  const auto pb = camera_schema().load_string("camera:\n  backend: playback\n");
  try {
    camera_config_from(pb, common::Workstation{});
    FAIL() << "playback without file.path must throw";
  } catch (const common::ConfigError& e) {
    EXPECT_EQ(e.key(), "camera.file.path");
  }
  const auto q = camera_schema().load_string("camera:\n  resolution: 848x480\n");
  EXPECT_EQ(camera_config_from(q, common::Workstation{}).intrinsics.width, 848u);
}

// The backend comes from the config: playback (its former name `file` too) plays recorded
// clouds, and one that cannot start says why; the simulation is the default.
TEST(CameraBackendFactory, ChosenByConfigAndRefusedWithTheReason) {
  const common::Workstation ws;
  EXPECT_EQ(make_camera_backend(camera_config_from(camera_schema().defaults(), ws))->name(),
            "sim");
  const auto dir = std::filesystem::temp_directory_path() /
                   ("iwm-camera-playback-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string yaml = "camera:\n  backend: file\n  file:\n    path: " + dir.string() + "\n";
  const CameraConfig c = camera_config_from(camera_schema().load_string(yaml), ws);
  EXPECT_EQ(c.backend, "playback");
  try {
    make_camera_backend(c);
    FAIL() << "an empty recording must not start";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no .pcd/.ply at '" + dir.string()), std::string::npos)
        << e.what();
  }
  OrganizedCloud cloud;
  cloud.width = 2;
  cloud.height = 1;
  cloud.xyz = {Eigen::Vector3f(0.0f, 0.0f, 0.4f), Eigen::Vector3f(0.01f, 0.0f, 0.5f)};
  save_pcd((dir / "frame-000.pcd").string(), cloud);
  const auto b = make_camera_backend(c);
  EXPECT_EQ(b->name(), "playback");
  const Frame f = b->capture(Eigen::Isometry3d::Identity(), CaptureContext{});
  EXPECT_EQ(f.cloud.size(), 2u);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace iwm::camera
