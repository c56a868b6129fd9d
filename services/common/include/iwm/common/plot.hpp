#pragma once
// A small line-plot writer on OpenCV (no python needed): panels in a grid, each with axes,
// ticks, a title and several series. Used by reports and benchmark figures.

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace iwm::plot {

struct Series {
  std::vector<double> x, y;
  cv::Scalar color{200, 60, 20};
  int thickness = 2;
  bool dashed = false;
  bool markers = false;  ///< draw each point as a dot instead of joining them with lines
};

struct Panel {
  std::string title, x_label, y_label;
  std::vector<Series> series;
};

/// Writes the panels into a PNG, `columns` per row (0: all in one row); returns false when
/// there is nothing to draw or writing failed.
bool write_png(const std::string& path, const std::vector<Panel>& panels, int panel_w = 480,
               int panel_h = 360, int columns = 0);

}  // namespace iwm::plot
