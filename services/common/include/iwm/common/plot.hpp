#pragma once
// A small line-plot writer on OpenCV (no python needed): panels side by side, each with axes,
// ticks, a title and several series.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace iwm::arm::plot {

struct Series {
  std::vector<double> x, y;
  cv::Scalar color{200, 60, 20};
  int thickness = 2;
  bool dashed = false;
};

struct Panel {
  std::string title, x_label, y_label;
  std::vector<Series> series;
};

/// Writes the panels side by side into a PNG; returns false when writing failed.
bool write_png(const std::string& path, const std::vector<Panel>& panels, int panel_w = 480,
               int panel_h = 360);

}  // namespace iwm::arm::plot
