#pragma once
// `iwm_soil_surface detect`: the pipeline on one cloud file, or on the views of one visit
// (repeated --cloud / --camera-pose pairs) with the visit's occupancy map, for evaluation.

#include <iosfwd>
#include <string>
#include <vector>

#include "iwm/common/workstation.hpp"
#include "iwm/soil_surface/multiview.hpp"

namespace iwm::soil_surface {

struct DetectArgs {
  /// One or more views; the i-th pose belongs to the i-th cloud. One cloud may come without a
  /// pose (then it is in the base frame).
  std::vector<std::string> cloud_files;
  std::vector<std::string> camera_poses;  ///< 16 numbers each, row-major T_0^c
  std::string octomap;  ///< write the visit's map here (.bt); empty: not written
  double table_z = 0.0;
  double pot_height = 0.0;
  double pot_diameter = 0.0;  ///< 0: rim.expected_diameter_m
  std::string reach;          ///< "XMIN,XMAX,YMAX"; empty: workstation reach
  bool json = false;
};

/// Exit codes: 0 status ok; 3 the pipeline ran but found no (safe, clear) surface; 2 bad input
/// (missing/corrupt file, bad pose or reach, clouds and poses that do not pair, an unwritable
/// map file). A JSON object is printed in every case with --json: the Detection's keys plus
/// `views`, `soil_seen_frac`, `clearance_m`, `canopy` and, with --octomap, `octomap`.
int detect_command(const DetectArgs& args, PipelineSettings settings, MultiViewSettings mv,
                   std::ostream& out, std::ostream& err);

}  // namespace iwm::soil_surface
