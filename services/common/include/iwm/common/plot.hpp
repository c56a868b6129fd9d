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
  std::string label;     ///< its legend entry (none when empty)
};

struct Panel {
  std::string title, x_label, y_label;
  std::vector<Series> series;
};

/// Round axis ticks for [lo, hi]: multiples of a step of 1, 2 or 5 x 10^k, about
/// `target` intervals, the first at or below lo and the last at or above hi (the axis then
/// spans them). A degenerate or non-finite range gives an empty vector.
std::vector<double> nice_ticks(double lo, double hi, int target = 5);

/// The tick's text: as many decimals as the step needs, no more ("0.25", "10", "-7.5").
std::string tick_text(double value, double step);

/// Writes the panels into a PNG, `columns` per row (0: all in one row); returns false when
/// there is nothing to draw or writing failed.
bool write_png(const std::string& path, const std::vector<Panel>& panels, int panel_w = 480,
               int panel_h = 360, int columns = 0);

}  // namespace iwm::plot
