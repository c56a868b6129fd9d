#pragma once
// The `camera` config section: schema and typed view.

#include <string>

#include "iwm/camera/scene.hpp"
#include "iwm/camera/types.hpp"
#include "iwm/common/config.hpp"
#include "iwm/common/ledger.hpp"
#include "iwm/common/workstation.hpp"

namespace iwm::camera {

struct CameraConfig {
  std::string backend = "sim";  ///< "sim", "playback" ("file" reads as playback) or "ros2"
  std::string frame_id = "camera_optical";
  Intrinsics intrinsics;
  NoiseParams noise;
  /// Scene used when no SimTruth of the container is known; table_z and pot_center come from
  /// the workstation section.
  SceneParams scene;
  std::string file_path;  ///< file backend: a .pcd/.ply or a directory of them
  bool file_loop = true;
  std::string ros2_cloud_topic;  ///< ros2 backend: PointCloud2 topic (DDS name, rt/...)
  std::string ros2_info_topic;   ///< ros2 backend: CameraInfo topic
  double ros2_wait_s = 1.0;      ///< ros2 backend: wait this long for a fresh cloud
  double stream_rate_hz = 0.0;       ///< 0: capture only on CaptureRequest
  double arm_state_timeout_s = 2.0;  ///< wait this long for an ArmState before refusing
  /// A multi-view capture waits this long for the arm at each view (ViewResult and its state).
  double view_timeout_s = 15.0;
  /// The command ledger (state.*; the config's default is "auto", a config built in code
  /// keeps it in memory).
  common::LedgerOptions state{":memory:"};
};

const common::Schema& camera_schema();
/// Throws common::ConfigError (e.g. an unsupported resolution).
CameraConfig camera_config_from(const common::Params& p, const common::Workstation& ws);

}  // namespace iwm::camera
