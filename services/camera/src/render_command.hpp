#pragma once
// `iwm_camera render`: one simulated frame to a PCD file, with its pose and ground truth.

#include <iosfwd>
#include <string>

#include "iwm/camera/camera_config.hpp"

namespace iwm::camera {

struct RenderArgs {
  std::string out_file;
  std::uint32_t seed = 1;        ///< scene seed (plant, relief)
  std::uint64_t frame_seed = 0;  ///< sensor-noise seed
  std::string camera_pose;       ///< 16 numbers row-major T_0^c; empty: observation pose
  bool no_noise = false;
  bool no_plant = false;
  bool neighbour = false;
  double soil_height = -1.0;  ///< m above the pot bottom; < 0: config
  double wetness = -1.0;      ///< 0..1; < 0: config
  bool base_frame = false;    ///< write the points in the base frame instead
  bool ascii = false;
  bool json = false;
};

/// Prints {out, camera_pose (16 numbers), table_z, pot_height, pot_top_diameter, truth{...}}.
/// Exit 0 on success, 2 on bad arguments or an unwritable file.
int render_command(const RenderArgs& a, const CameraConfig& cfg, const common::Workstation& ws,
                   std::ostream& out, std::ostream& err);

}  // namespace iwm::camera
