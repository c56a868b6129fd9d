// iwm_camera: the camera service (no subcommand) or `render` of one simulated frame to a file.
#include <CLI/CLI.hpp>
#include <iostream>

#include "adapter/camera_node.hpp"
#include "adapter/ros2_backend.hpp"
#include "iwm/dds/health.hpp"
#include "iwm/camera/backend.hpp"
#include "iwm/common/cli.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "render_command.hpp"

int main(int argc, char** argv) {
  using namespace iwm;
  CLI::App app{"iwm_camera: RGB-D camera service (simulated D435, playback of recorded clouds, or a ROS 2 "
      "camera driver's PointCloud2)"};
  common::ServiceOptions opts;
  const common::Schema& schema = camera::camera_schema();
  common::add_service_options(app, opts, schema);

  camera::RenderArgs ra;
  auto* render = app.add_subcommand("render", "render one simulated frame to a PCD file");
  render->fallthrough();
  render->add_option("--out", ra.out_file, "output .pcd")->required();
  render->add_option("--seed", ra.seed, "scene seed (plant shape, soil relief)");
  render->add_option("--frame-seed", ra.frame_seed, "sensor-noise seed");
  render->add_option("--camera-pose", ra.camera_pose,
                     "\"16 numbers\" row-major T_0^c (default: workstation observation pose)");
  render->add_option("--soil-height", ra.soil_height, "soil surface above the pot bottom, m");
  render->add_option("--wetness", ra.wetness, "0 dry .. 1 field capacity");
  render->add_flag("--no-noise", ra.no_noise, "ideal depth");
  render->add_flag("--no-plant", ra.no_plant, "no plant");
  render->add_flag("--neighbour", ra.neighbour, "add a neighbouring pot");
  render->add_flag("--base-frame", ra.base_frame, "write points in the base frame");
  render->add_flag("--ascii", ra.ascii, "ascii PCD");
  render->add_flag("--json", ra.json, "print pose and ground truth as one JSON object");
  app.require_subcommand(0, 1);
  CLI11_PARSE(app, argc, argv);

  try {
    common::init_logging("camera", opts.log_level);
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  auto params = common::load_config_or_report(schema, opts);
  if (!params) return 2;
  camera::CameraConfig cfg;
  common::Workstation ws;
  try {
    ws = common::load_workstation(opts.config_file);
    cfg = camera::camera_config_from(*params, ws);
  } catch (const common::ConfigError& e) {
    std::cerr << "configuration rejected: " << e.what() << "\n";
    return 2;
  }
  if (*render) return camera::render_command(ra, cfg, ws, std::cout, std::cerr);

  try {
    common::install_shutdown_handlers();
    iwm::dds::Participant participant({opts.domain, "iwm_camera", opts.profile_file});
    std::unique_ptr<camera::CameraBackend> backend =
        cfg.backend == "ros2" ? std::make_unique<camera::Ros2CameraBackend>(participant, cfg)
                              : camera::make_camera_backend(cfg);
    IWM_LOG_INFO("camera_backend", "backend={}", backend->name());
    // Only the simulated camera reads the world's truth (the scene of each container).
    auto scenes = cfg.backend == "sim"
                      ? std::make_unique<camera::SimSceneFeed>(participant, cfg.scene)
                      : nullptr;
    camera::CameraNode node(participant, cfg, ws, std::move(backend), std::move(scenes));
    IWM_LOG_INFO("ready", "service={}", "camera");
    common::block_until_shutdown();
    node.stop();
    IWM_LOG_INFO("stopped", "service={} frames={}", "camera", node.frames_published());
    if (node.restart_requested()) return iwm::dds::kWatchdogExitCode;
  } catch (const std::exception& e) {
    IWM_LOG_ERROR("fatal", "service={} error={}", "camera", e.what());
    return 1;
  }
  return 0;
}
