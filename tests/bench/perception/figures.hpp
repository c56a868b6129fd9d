#pragma once
// Figures of the perception evaluation (issue 3, evaluation 6), drawn with OpenCV:
//  - bins: the paper's Fig. 2, a side view of the filtered points with the bins of every
//    iteration of Eq. 2-3 and the chosen bin, beside the histograms;
//  - estimates: the paper's Fig. 4, one scene from above (soil, true disk, both estimates,
//    probe target) and the centre errors of both estimators over a sweep.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "iwm/soil_surface/types.hpp"

namespace iwm::perception_eval {

struct BinsFigure {
  std::vector<Eigen::Vector3f> points;  ///< filtered points below the pot top, base frame
  std::vector<soil_surface::BinIteration> bins;
  double true_soil_z = 0.0;
  double rim_z = 0.0;
  double table_z = 0.0;
};

struct TopViewFigure {
  std::vector<Eigen::Vector3f> soil;   ///< plane inliers (base frame)
  std::vector<Eigen::Vector3f> other;  ///< everything else cropped (plant, rim)
  Eigen::Vector2d true_center, paper_center, rim_center, target;
  double true_radius = 0.0, rim_radius = 0.0;
  double true_gmin_y = 0.0, paper_gmin_y = 0.0, rim_gmin_y = 0.0;
};

struct ErrorScatter {
  std::vector<Eigen::Vector2d> paper_mm, rim_mm;  ///< centre error (x, y), mm
};

bool write_bins_png(const std::string& path, const BinsFigure& f);
bool write_estimates_png(const std::string& path, const TopViewFigure& top,
                         const ErrorScatter& errors);

}  // namespace iwm::perception_eval
