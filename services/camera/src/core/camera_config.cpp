#include "iwm/camera/camera_config.hpp"

#include <stdexcept>

namespace iwm::camera {

const common::Schema& camera_schema() {
  static const common::Schema schema = [] {
    common::Schema s("camera");
    s.add_string("backend", "sim",
                 "camera backend: sim (the simulated D435 renders the world's truth), playback "
                 "(recorded .pcd/.ply clouds from file.path; `file` is its former name) or ros2 "
                 "(sensor_msgs/PointCloud2 and CameraInfo from a ROS 2 driver such as "
                 "realsense-ros, on ros2.cloud_topic and ros2.info_topic)",
                 {"sim", "playback", "file", "ros2"})
        .add_string("frame_id", "camera_optical", "frame id of the published clouds")
        .add_string("resolution", "640x480", "depth stream (D435 intrinsics)",
                    {"640x480", "848x480"})
        .add_double("depth_min_m", 0.17, "m", 0.0, 10.0, "closer returns are dropped")
        .add_double("depth_max_m", 3.0, "m", 0.1, 20.0, "farther returns are dropped")
        .add_double("stream_rate_hz", 0.0, "Hz", 0.0, 90.0, "free-running rate; 0: on request")
        .add_double("arm_state_timeout_s", 2.0, "s", 0.0, 60.0,
                    "wait for an arm state before refusing a capture")
        .add_double("view_timeout_s", 15.0, "s", 0.5, 300.0,
                    "multi-view capture: wait this long for the arm at each view")
        .add_string("file.path", "", "playback backend: a .pcd/.ply file or a directory of them")
        .add_bool("file.loop", true, "playback backend: start again after the last file")
        .add_string("ros2.cloud_topic", "rt/camera/camera/depth/color/points",
                    "ros2 backend: DDS topic of the organised sensor_msgs/PointCloud2 in the colour "
                    "optical frame (realsense-ros with pointcloud.enable and align_depth.enable; "
                    "ROS 2 topic /camera/camera/depth/color/points)")
        .add_string("ros2.info_topic", "rt/camera/camera/color/camera_info",
                    "ros2 backend: DDS topic of its sensor_msgs/CameraInfo")
        .add_double("ros2.wait_s", 1.0, "s", 0.05, 30.0,
                    "ros2 backend: a capture takes the first cloud that arrives after it was "
                    "asked, within this long")
        .add_bool("noise.enabled", true, "simulate D435 depth errors")
        .add_double("noise.subpixel", 0.08, "px", 0.0, 1.0,
                    "disparity RMS: sigma_z = z^2 * subpixel / (f * baseline)")
        .add_double("noise.baseline_m", 0.050, "m", 0.001, 1.0, "stereo baseline")
        .add_double("noise.hole_probability", 0.003, "", 0.0, 1.0, "random dropouts per pixel")
        .add_double("noise.flying_pixel_probability", 0.5, "", 0.0, 1.0,
                    "chance that a pixel on a depth edge mixes the two depths")
        .add_double("noise.edge_threshold_m", 0.015, "m", 0.0, 1.0, "depth step of an edge")
        .add_double("noise.grazing_cos_min", 0.10, "", 0.0, 1.0,
                    "no return below this |cos| between ray and surface normal")
        .add_double("noise.rgb_sigma", 3.0, "8-bit levels", 0.0, 50.0, "colour noise")
        .add_int("scene.seed", 1, "", 0, 4294967295.0, "plant shape and soil relief")
        .add_double("scene.pot.height_m", 0.18, "m", 0.02, 1.0, "pot height")
        .add_double("scene.pot.top_diameter_m", 0.20, "m", 0.02, 1.0, "outer top diameter")
        .add_double("scene.pot.bottom_diameter_m", 0.15, "m", 0.02, 1.0, "outer bottom diameter")
        .add_double("scene.pot.wall_thickness_m", 0.003, "m", 0.0005, 0.05, "wall thickness")
        .add_double("scene.pot.rim_width_m", 0.008, "m", 0.0, 0.05, "rim overhang")
        .add_double("scene.pot.rim_height_m", 0.015, "m", 0.0, 0.05, "rim band height")
        .add_double("scene.soil.surface_height_m", 0.14, "m", 0.0, 1.0,
                    "soil surface above the pot bottom")
        .add_double("scene.soil.relief_m", 0.01, "m", 0.0, 0.05, "peak-to-peak relief bound")
        .add_double("scene.soil.wetness", 0.5, "", 0.0, 1.0, "0 dry .. 1 field capacity")
        .add_bool("scene.plant.enabled", true, "render a plant")
        .add_double("scene.plant.stem_height_m", 0.22, "m", 0.0, 1.0, "stem above the soil")
        .add_double("scene.plant.stem_radius_m", 0.005, "m", 0.001, 0.05, "stem radius")
        .add_double("scene.plant.stem_offset_max_m", 0.015, "m", 0.0, 0.1,
                    "max stem offset from the pot axis")
        .add_int("scene.plant.leaves", 8, "", 0, 64, "number of leaves")
        .add_double("scene.plant.leaf_length_m", 0.07, "m", 0.005, 0.3, "leaf length")
        .add_double("scene.plant.leaf_width_m", 0.04, "m", 0.005, 0.2, "leaf width")
        .add_bool("scene.back_wall", true, "render the wall behind the pot")
        .add_double("scene.wall_distance_m", 0.45, "m", 0.1, 5.0, "wall behind the pot axis")
        .add_bool("scene.neighbour", false, "render a neighbouring pot")
        .add_double("scene.neighbour_offset_x_m", 0.24, "m", -2.0, 2.0,
                    "neighbour axis offset along x")
        .add_bool("scene.reference_patch.enabled", true,
                  "white reference label over the rim, facing the robot")
        .add_double("scene.reference_patch.width_m", 0.04, "m", 0.005, 0.2, "label width")
        .add_double("scene.reference_patch.height_m", 0.015, "m", 0.001, 0.1,
                    "label height down the rim band");
    common::add_ledger_keys(s, "camera.db");
    return s;
  }();
  return schema;
}

CameraConfig camera_config_from(const common::Params& p, const common::Workstation& ws) {
  CameraConfig c;
  c.state = common::ledger_options(p);
  c.backend = p.get_string("backend");
  if (c.backend == "file") c.backend = "playback";
  c.frame_id = p.get_string("frame_id");
  const std::string res = p.get_string("resolution");
  c.intrinsics = Intrinsics::d435(res == "848x480" ? 848 : 640, 480);
  c.intrinsics.depth_min_m = p.get_double("depth_min_m");
  c.intrinsics.depth_max_m = p.get_double("depth_max_m");
  if (c.intrinsics.depth_max_m <= c.intrinsics.depth_min_m) {
    throw common::ConfigError("camera.depth_max_m", "must be greater than depth_min_m");
  }
  c.stream_rate_hz = p.get_double("stream_rate_hz");
  c.arm_state_timeout_s = p.get_double("arm_state_timeout_s");
  c.view_timeout_s = p.get_double("view_timeout_s");
  c.file_path = p.get_string("file.path");
  c.file_loop = p.get_bool("file.loop");
  c.ros2_cloud_topic = p.get_string("ros2.cloud_topic");
  c.ros2_info_topic = p.get_string("ros2.info_topic");
  c.ros2_wait_s = p.get_double("ros2.wait_s");
  if (c.backend == "ros2" && (c.ros2_cloud_topic.empty() || c.ros2_info_topic.empty())) {
    throw common::ConfigError("camera.ros2.cloud_topic", "required when backend is 'ros2'");
  }
  if (c.backend == "playback" && c.file_path.empty()) {
    throw common::ConfigError("camera.file.path", "required when backend is 'playback'");
  }
  auto& n = c.noise;
  n.enabled = p.get_bool("noise.enabled");
  n.subpixel = p.get_double("noise.subpixel");
  n.baseline_m = p.get_double("noise.baseline_m");
  n.hole_probability = p.get_double("noise.hole_probability");
  n.flying_pixel_probability = p.get_double("noise.flying_pixel_probability");
  n.edge_threshold_m = p.get_double("noise.edge_threshold_m");
  n.grazing_cos_min = p.get_double("noise.grazing_cos_min");
  n.rgb_sigma = p.get_double("noise.rgb_sigma");
  auto& s = c.scene;
  s.table_z = ws.table_z;
  s.pot_center = ws.pot_center;
  s.seed = static_cast<std::uint32_t>(p.get_int("scene.seed"));
  s.pot.height_m = p.get_double("scene.pot.height_m");
  s.pot.top_diameter_m = p.get_double("scene.pot.top_diameter_m");
  s.pot.bottom_diameter_m = p.get_double("scene.pot.bottom_diameter_m");
  s.pot.wall_thickness_m = p.get_double("scene.pot.wall_thickness_m");
  s.pot.rim_width_m = p.get_double("scene.pot.rim_width_m");
  s.pot.rim_height_m = p.get_double("scene.pot.rim_height_m");
  s.soil_surface_height_m = p.get_double("scene.soil.surface_height_m");
  if (s.soil_surface_height_m >= s.pot.height_m) {
    throw common::ConfigError("camera.scene.soil.surface_height_m",
                              "must be below scene.pot.height_m");
  }
  s.soil_relief_m = p.get_double("scene.soil.relief_m");
  s.wetness = p.get_double("scene.soil.wetness");
  s.plant.enabled = p.get_bool("scene.plant.enabled");
  s.plant.stem_height_m = p.get_double("scene.plant.stem_height_m");
  s.plant.stem_radius_m = p.get_double("scene.plant.stem_radius_m");
  s.plant.stem_offset_max_m = p.get_double("scene.plant.stem_offset_max_m");
  s.plant.leaves = static_cast<int>(p.get_int("scene.plant.leaves"));
  s.plant.leaf_length_m = p.get_double("scene.plant.leaf_length_m");
  s.plant.leaf_width_m = p.get_double("scene.plant.leaf_width_m");
  s.back_wall = p.get_bool("scene.back_wall");
  s.wall_distance_m = p.get_double("scene.wall_distance_m");
  s.neighbour = p.get_bool("scene.neighbour");
  s.neighbour_offset_x_m = p.get_double("scene.neighbour_offset_x_m");
  s.reference_patch = p.get_bool("scene.reference_patch.enabled");
  s.reference_patch_width_m = p.get_double("scene.reference_patch.width_m");
  s.reference_patch_height_m = p.get_double("scene.reference_patch.height_m");
  return c;
}

}  // namespace iwm::camera
