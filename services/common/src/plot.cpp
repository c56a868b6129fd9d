#include "iwm/common/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace iwm::plot {

namespace {
std::string tick_label(double v) {
  char buf[32];
  const double a = std::abs(v);
  if (a != 0.0 && (a < 1e-2 || a >= 1e4)) {
    std::snprintf(buf, sizeof buf, "%.1e", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.3g", v);
  }
  return buf;
}

void draw_panel(cv::Mat& img, const cv::Rect& area, const Panel& p) {
  const int l = 70, r = 15, t = 30, b = 45;
  const cv::Rect plot(area.x + l, area.y + t, area.width - l - r, area.height - t - b);
  double x0 = std::numeric_limits<double>::max(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& s : p.series) {
    for (std::size_t i = 0; i < s.x.size(); ++i) {
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
  }
  if (x0 >= x1) x1 = x0 + 1.0;
  if (y0 >= y1) y1 = y0 + 1.0;
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad;
  y1 += pad;
  auto px = [&](double x, double y) {
    return cv::Point(plot.x + static_cast<int>((x - x0) / (x1 - x0) * plot.width),
                     plot.y + plot.height - static_cast<int>((y - y0) / (y1 - y0) * plot.height));
  };
  cv::rectangle(img, plot, cv::Scalar(0, 0, 0), 1);
  const cv::Scalar grey(200, 200, 200), black(0, 0, 0);
  for (int i = 0; i <= 4; ++i) {
    const double xv = x0 + (x1 - x0) * i / 4.0, yv = y0 + (y1 - y0) * i / 4.0;
    const cv::Point pxv = px(xv, y0), pyv = px(x0, yv);
    cv::line(img, {pxv.x, plot.y}, {pxv.x, plot.y + plot.height}, grey, 1);
    cv::line(img, {plot.x, pyv.y}, {plot.x + plot.width, pyv.y}, grey, 1);
    cv::putText(img, tick_label(xv), {pxv.x - 15, plot.y + plot.height + 18},
                cv::FONT_HERSHEY_SIMPLEX, 0.4, black, 1, cv::LINE_AA);
    cv::putText(img, tick_label(yv), {area.x + 5, pyv.y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, black,
                1, cv::LINE_AA);
  }
  for (const auto& s : p.series) {
    if (s.markers) {
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        cv::circle(img, px(s.x[i], s.y[i]), 3, s.color, cv::FILLED, cv::LINE_AA);
      }
      continue;
    }
    for (std::size_t i = 1; i < s.x.size(); ++i) {
      if (s.dashed && (i / 8) % 2 == 1) continue;
      cv::line(img, px(s.x[i - 1], s.y[i - 1]), px(s.x[i], s.y[i]), s.color, s.thickness,
               cv::LINE_AA);
    }
  }
  cv::putText(img, p.title, {plot.x, area.y + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1,
              cv::LINE_AA);
  cv::putText(img, p.x_label, {plot.x + plot.width / 2 - 20, area.y + area.height - 8},
              cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
  cv::putText(img, p.y_label, {plot.x + 5, plot.y + 15}, cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1,
              cv::LINE_AA);
}
}  // namespace

bool write_png(const std::string& path, const std::vector<Panel>& panels, int panel_w,
               int panel_h, int columns) {
  if (panels.empty()) return false;
  const int n = static_cast<int>(panels.size());
  const int cols = columns > 0 ? std::min(columns, n) : n;
  const int rows = (n + cols - 1) / cols;
  cv::Mat img(panel_h * rows, panel_w * cols, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int i = 0; i < n; ++i) {
    draw_panel(img, cv::Rect((i % cols) * panel_w, (i / cols) * panel_h, panel_w, panel_h),
               panels[static_cast<std::size_t>(i)]);
  }
  return cv::imwrite(path, img);
}

}  // namespace iwm::plot
