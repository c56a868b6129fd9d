#pragma once
// `iwm_arm calibrate-hand-eye`: the hand-eye transform T_f^c from N views of a ChArUco board
// (iwm/arm/hand_eye.hpp). With --sim the arm, the camera and the board are simulated and the
// result is scored against the simulated mounting.

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

#include "iwm/common/workstation.hpp"

namespace iwm::arm::cli {

struct CalibrateOptions {
  bool sim = false;
  int views = 15;
  std::uint32_t seed = 1;
  bool json = false;
  std::string write_config;      ///< file whose workstation.hand_eye_T_flange_camera is replaced
  std::string save_images;       ///< directory for the views' images (PNG), empty: none
  double mount_error_deg = 1.5;  ///< the simulated camera's mounting error against the nominal
  double mount_error_mm = 5.0;
  double noise_sigma = 2.0;  ///< --sim: sensor noise, grey levels
  double blur_px = 0.7;      ///< --sim: optical blur, px
  double robot_noise_mm = 0.05;  ///< --sim: error of the reported flange position per axis
  double robot_noise_deg = 0.005;  ///< --sim: ... and of its orientation
};

CLI::App* add_calibrate_command(CLI::App& app, CalibrateOptions& opts);
/// Exit 0 when the estimate is ok, 1 when refused (degenerate poses) or failed, 2 on bad input.
int run_calibrate(const CalibrateOptions& opts, const common::Workstation& ws);

}  // namespace iwm::arm::cli
