#include "iwm/common/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace iwm::plot {

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo) || target < 1) return {};
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double step = (f <= 1.0 ? 1.0 : f <= 2.0 ? 2.0 : f <= 5.0 ? 5.0 : 10.0) * mag;
  const double first = std::floor(lo / step + 1e-9) * step;
  const double last = std::ceil(hi / step - 1e-9) * step;
  std::vector<double> t;
  for (int k = 0; first + k * step <= last + 0.5 * step && k < 1000; ++k) {
    const double v = first + k * step;
    t.push_back(std::abs(v) < 1e-9 * step ? 0.0 : v);
  }
  return t;
}

std::string tick_text(double value, double step) {
  int decimals = 0;
  if (std::isfinite(step) && step > 0.0) {
    for (double s = step; decimals < 6 && std::abs(s - std::round(s)) > 1e-6 * std::max(1.0, s);
         s *= 10.0) {
      ++decimals;
    }
  }
  char buf[32];
  const double a = std::abs(value);
  if (a != 0.0 && (a >= 1e6 || a < 1e-4)) {
    std::snprintf(buf, sizeof buf, "%.2g", value);
  } else {
    std::snprintf(buf, sizeof buf, "%.*f", decimals, value == 0.0 ? 0.0 : value);
  }
  return buf;
}

namespace {

void draw_panel(cv::Mat& img, const cv::Rect& area, const Panel& p) {
  // Title on the first line, the y axis's label on the second, above the plot (never on a
  // line), the x axis's label under the ticks.
  const int l = 60, r = 15, t = 44, b = 45;
  const cv::Rect plot(area.x + l, area.y + t, area.width - l - r, area.height - t - b);
  double x0 = std::numeric_limits<double>::max(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& s : p.series) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
  }
  if (!(x0 <= x1)) x0 = 0.0, x1 = 1.0;
  if (!(y0 <= y1)) y0 = 0.0, y1 = 1.0;
  if (x0 >= x1) x1 = x0 + 1.0;
  if (y0 >= y1) y1 = y0 + 1.0;
  // The y axis spans round ticks around the data; the x axis the data, ticks inside it.
  const std::vector<double> yt = nice_ticks(y0, y1, 5);
  if (yt.size() >= 2) {
    y0 = yt.front();
    y1 = yt.back();
  }
  const std::vector<double> xall = nice_ticks(x0, x1, 6);
  const double xstep = xall.size() >= 2 ? xall[1] - xall[0] : 1.0;
  std::vector<double> xt;
  for (double v : xall) {
    if (v >= x0 - 1e-9 * (x1 - x0) && v <= x1 + 1e-9 * (x1 - x0)) xt.push_back(v);
  }
  auto px = [&](double x, double y) {
    return cv::Point(plot.x + static_cast<int>(std::lround((x - x0) / (x1 - x0) * plot.width)),
                     plot.y + plot.height -
                         static_cast<int>(std::lround((y - y0) / (y1 - y0) * plot.height)));
  };
  const cv::Scalar grey(215, 215, 215), black(0, 0, 0);
  const auto font = cv::FONT_HERSHEY_SIMPLEX;
  const double ystep = yt.size() >= 2 ? yt[1] - yt[0] : 1.0;
  for (double yv : yt) {
    const cv::Point q = px(x0, yv);
    cv::line(img, {plot.x, q.y}, {plot.x + plot.width, q.y}, grey, 1);
    const std::string txt = tick_text(yv, ystep);
    int base = 0;
    const cv::Size sz = cv::getTextSize(txt, font, 0.4, 1, &base);
    cv::putText(img, txt, {plot.x - 6 - sz.width, q.y + 4}, font, 0.4, black, 1, cv::LINE_AA);
  }
  for (double xv : xt) {
    const cv::Point q = px(xv, y0);
    cv::line(img, {q.x, plot.y}, {q.x, plot.y + plot.height}, grey, 1);
    const std::string txt = tick_text(xv, xstep);
    int base = 0;
    const cv::Size sz = cv::getTextSize(txt, font, 0.4, 1, &base);
    cv::putText(img, txt, {q.x - sz.width / 2, plot.y + plot.height + 16}, font, 0.4, black, 1,
                cv::LINE_AA);
  }
  cv::rectangle(img, plot, black, 1);
  for (const auto& s : p.series) {
    if (s.markers) {
      for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        cv::circle(img, px(s.x[i], s.y[i]), 3, s.color, cv::FILLED, cv::LINE_AA);
      }
      continue;
    }
    for (std::size_t i = 1; i < s.x.size() && i < s.y.size(); ++i) {
      if (s.dashed && (i / 8) % 2 == 1) continue;
      if (!std::isfinite(s.y[i - 1]) || !std::isfinite(s.y[i])) continue;
      cv::line(img, px(s.x[i - 1], s.y[i - 1]), px(s.x[i], s.y[i]), s.color, s.thickness,
               cv::LINE_AA);
    }
  }
  // The legend: one entry per labelled series, top right inside the plot, on white.
  std::vector<const Series*> labelled;
  int legend_w = 0;
  for (const auto& s : p.series) {
    if (s.label.empty()) continue;
    labelled.push_back(&s);
    int base = 0;
    legend_w = std::max(legend_w, cv::getTextSize(s.label, font, 0.36, 1, &base).width);
  }
  if (!labelled.empty()) {
    const int row = 14, pad = 5, swatch = 16;
    const int w = pad + swatch + 6 + legend_w + pad;
    const int h = pad + row * static_cast<int>(labelled.size()) + 2;
    const cv::Rect box(plot.x + plot.width - w - 4, plot.y + 4, w, h);
    cv::rectangle(img, box, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::rectangle(img, box, grey, 1);
    for (std::size_t k = 0; k < labelled.size(); ++k) {
      const Series& s = *labelled[k];
      const int cy = box.y + pad + row * static_cast<int>(k) + row / 2 - 2;
      if (s.markers) {
        cv::circle(img, {box.x + pad + swatch / 2, cy}, 3, s.color, cv::FILLED, cv::LINE_AA);
      } else {
        cv::line(img, {box.x + pad, cy}, {box.x + pad + swatch, cy}, s.color,
                 std::max(1, s.thickness), cv::LINE_AA);
      }
      cv::putText(img, s.label, {box.x + pad + swatch + 6, cy + 4}, font, 0.36, black, 1,
                  cv::LINE_AA);
    }
  }
  cv::putText(img, p.title, {area.x + 8, area.y + 18}, font, 0.5, black, 1, cv::LINE_AA);
  cv::putText(img, p.y_label, {area.x + 8, area.y + 36}, font, 0.42, black, 1, cv::LINE_AA);
  int base = 0;
  const cv::Size xs = cv::getTextSize(p.x_label, font, 0.45, 1, &base);
  cv::putText(img, p.x_label, {plot.x + plot.width / 2 - xs.width / 2, area.y + area.height - 10},
              font, 0.45, black, 1, cv::LINE_AA);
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
