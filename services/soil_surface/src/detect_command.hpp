#pragma once
// `iwm_soil_surface detect`: the pipeline on one cloud file, for evaluation.

#include <iosfwd>
#include <string>

#include "iwm/common/workstation.hpp"
#include "iwm/soil_surface/pipeline.hpp"

namespace iwm::soil_surface {

struct DetectArgs {
  std::string cloud_file;
  std::string camera_pose;  ///< 16 numbers, row-major T_0^c; empty: cloud is in the base frame
  double table_z = 0.0;
  double pot_height = 0.0;
  double pot_diameter = 0.0;  ///< 0: rim.expected_diameter_m
  std::string reach;          ///< "XMIN,XMAX,YMAX"; empty: workstation reach
  bool json = false;
};

/// Exit codes: 0 status ok; 3 the pipeline ran but found no (safe) surface; 2 bad input
/// (missing/corrupt file, bad pose or reach). A JSON object is printed in every case with
/// --json.
int detect_command(const DetectArgs& args, PipelineSettings settings, std::ostream& out,
                   std::ostream& err);

}  // namespace iwm::soil_surface
