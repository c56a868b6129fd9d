#include "figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace iwm::perception_eval {

namespace {

// BGR
const cv::Scalar kBlack(0, 0, 0), kGrey(150, 150, 150), kLight(225, 225, 225), kSoil(40, 80, 140),
    kGreen(40, 150, 40), kRed(40, 40, 210), kBlue(200, 90, 20), kMagenta(180, 40, 180);

/// A rectangle of the canvas with a linear data -> pixel map, axes and ticks.
struct Axes {
  cv::Rect r;
  double x0, x1, y0, y1;
  cv::Point px(double x, double y) const {
    return {r.x + static_cast<int>(std::lround((x - x0) / (x1 - x0) * r.width)),
            r.y + r.height - static_cast<int>(std::lround((y - y0) / (y1 - y0) * r.height))};
  }
  bool inside(double x, double y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
};

void text(cv::Mat& img, const std::string& s, cv::Point p, double scale = 0.5,
          const cv::Scalar& c = kBlack, int thick = 1) {
  cv::putText(img, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, c, thick, cv::LINE_AA);
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

void draw_axes(cv::Mat& img, const Axes& a, const std::string& title, const std::string& xl,
               const std::string& yl, double xstep, double ystep, double xscale = 1.0,
               double yscale = 1.0) {
  cv::rectangle(img, a.r, kBlack, 1);
  for (double x = std::ceil(a.x0 / xstep) * xstep; x <= a.x1 + 1e-9; x += xstep) {
    const auto p = a.px(x, a.y0);
    cv::line(img, {p.x, a.r.y}, {p.x, a.r.y + a.r.height}, kLight, 1);
    cv::line(img, p, {p.x, p.y + 5}, kBlack, 1);
    text(img, fmt("%.0f", x * xscale), {p.x - 12, p.y + 20}, 0.42);
  }
  for (double y = std::ceil(a.y0 / ystep) * ystep; y <= a.y1 + 1e-9; y += ystep) {
    const auto p = a.px(a.x0, y);
    cv::line(img, {a.r.x, p.y}, {a.r.x + a.r.width, p.y}, kLight, 1);
    cv::line(img, p, {p.x - 5, p.y}, kBlack, 1);
    text(img, fmt("%.0f", y * yscale), {p.x - 42, p.y + 5}, 0.42);
  }
  cv::rectangle(img, a.r, kBlack, 1);
  text(img, title, {a.r.x, a.r.y - 12}, 0.6, kBlack, 1);
  text(img, xl, {a.r.x + a.r.width / 2 - 60, a.r.y + a.r.height + 42}, 0.5);
  cv::Mat rot;
  int base = 0;
  const cv::Size ts = cv::getTextSize(yl, cv::FONT_HERSHEY_SIMPLEX, 0.5, 1, &base);
  cv::Mat label(ts.height + base + 4, ts.width + 4, CV_8UC3, cv::Scalar(255, 255, 255));
  text(label, yl, {2, ts.height + 1}, 0.5);
  cv::rotate(label, rot, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int x = std::max(0, a.r.x - 75), y = a.r.y + a.r.height / 2 - rot.rows / 2;
  if (y >= 0 && y + rot.rows <= img.rows && x + rot.cols <= img.cols) {
    rot.copyTo(img(cv::Rect(x, y, rot.cols, rot.rows)));
  }
}

void dashed_hline(cv::Mat& img, const Axes& a, double y, const cv::Scalar& c) {
  const auto p0 = a.px(a.x0, y), p1 = a.px(a.x1, y);
  for (int x = p0.x; x < p1.x; x += 12)
    cv::line(img, {x, p0.y}, {std::min(x + 6, p1.x), p0.y}, c, 2);
}

void legend(cv::Mat& img, cv::Point at, const std::vector<std::pair<std::string, cv::Scalar>>& e) {
  for (std::size_t i = 0; i < e.size(); ++i) {
    const cv::Point p(at.x, at.y + static_cast<int>(i) * 20);
    cv::rectangle(img, {p.x, p.y - 10}, {p.x + 14, p.y + 2}, e[i].second, cv::FILLED);
    text(img, e[i].first, {p.x + 20, p.y}, 0.45);
  }
}

cv::Scalar iteration_colour(std::size_t k, std::size_t n) {
  // from light orange (first, widest bins) to dark red (last)
  const double t = n > 1 ? static_cast<double>(k) / static_cast<double>(n - 1) : 1.0;
  return {40.0 * (1 - t) + 30.0 * t, 170.0 * (1 - t) + 30.0 * t, 250.0 * (1 - t) + 170.0 * t};
}

}  // namespace

bool write_bins_png(const std::string& path, const BinsFigure& f) {
  if (f.points.empty() || f.bins.empty()) return false;
  cv::Mat img(620, 1300, CV_8UC3, cv::Scalar(255, 255, 255));
  double ymin = INFINITY, ymax = -INFINITY;
  for (const auto& p : f.points) {
    ymin = std::min(ymin, static_cast<double>(p.y()));
    ymax = std::max(ymax, static_cast<double>(p.y()));
  }
  const double z0 = f.table_z, z1 = f.rim_z + 0.02;
  Axes side{{100, 50, 560, 500}, std::floor(ymin * 50) / 50, std::ceil(ymax * 50) / 50, z0, z1};
  // Bands first (under the points): the chosen bin of every iteration.
  const std::size_t n = f.bins.size();
  for (std::size_t k = 0; k < n; ++k) {
    const auto& it = f.bins[k];
    if (it.best < 0) continue;
    const double lo = it.z0 + it.best * it.dz, hi = lo + it.dz;
    cv::Mat overlay = img.clone();
    cv::rectangle(overlay, side.px(side.x0, std::min(hi, z1)), side.px(side.x1, std::max(lo, z0)),
                  iteration_colour(k, n), cv::FILLED);
    cv::addWeighted(overlay, 0.35, img, 0.65, 0, img);
  }
  for (std::size_t i = 0; i < f.points.size(); i += 3) {
    const auto& p = f.points[i];
    if (!side.inside(p.y(), p.z())) continue;
    cv::circle(img, side.px(p.y(), p.z()), 1, cv::Scalar(90, 90, 90), cv::FILLED);
  }
  const auto& last = f.bins.back();
  cv::rectangle(img, side.px(side.x0, last.z_hi), side.px(side.x1, last.z_lo), kRed, 2);
  dashed_hline(img, side, f.true_soil_z, kGreen);
  dashed_hline(img, side, f.rim_z, kBlack);
  draw_axes(img, side, "Side view: filtered points and the chosen bin of each iteration",
            "y (base frame), mm", "z above the table, mm", 0.05, 0.02, 1000.0, 1000.0);
  legend(img, {side.r.x + 10, side.r.y + 20},
         {{"chosen bin, iteration 1 (light) .. " + std::to_string(n) + " (dark)",
           iteration_colour(0, n)},
          {"final band (Eq. 3), RANSAC input", kRed},
          {"true mean soil surface", kGreen},
          {"pot top (z_TT + z_pot)", kBlack}});

  // Histograms: one column per iteration, same z axis as the side view.
  const int col_w = std::max(60, static_cast<int>(560 / std::max<std::size_t>(1, n)));
  for (std::size_t k = 0; k < n; ++k) {
    const auto& it = f.bins[k];
    const std::size_t maxc =
        it.counts.empty() ? 1 : *std::max_element(it.counts.begin(), it.counts.end());
    Axes h{{720 + static_cast<int>(k) * col_w, 50, col_w - 12, 500},
           0.0,
           static_cast<double>(std::max<std::size_t>(1, maxc)),
           z0,
           z1};
    for (std::size_t b = 0; b < it.counts.size(); ++b) {
      const double lo = it.z0 + static_cast<double>(b) * it.dz, hi = lo + it.dz;
      if (hi < z0 || lo > z1) continue;
      const auto c = static_cast<int>(b) == it.best ? iteration_colour(k, n) : kGrey;
      cv::rectangle(img, h.px(0.0, std::min(hi, z1)),
                    h.px(static_cast<double>(it.counts[b]), std::max(lo, z0)), c, cv::FILLED);
      cv::rectangle(img, h.px(0.0, std::min(hi, z1)),
                    h.px(static_cast<double>(it.counts[b]), std::max(lo, z0)), kBlack, 1);
    }
    cv::rectangle(img, h.r, kBlack, 1);
    text(img, "dz " + fmt("%.1f", it.dz * 100.0) + " cm", {h.r.x, h.r.y + h.r.height + 20}, 0.4);
    text(img, std::to_string(k + 1), {h.r.x + h.r.width / 2 - 4, h.r.y - 6}, 0.45);
  }
  text(img, "Points per bin, each iteration (coloured: Eq. 2 winner)", {720, 28}, 0.55);
  return cv::imwrite(path, img);
}

bool write_estimates_png(const std::string& path, const TopViewFigure& t, const ErrorScatter& e) {
  cv::Mat img(640, 1300, CV_8UC3, cv::Scalar(255, 255, 255));
  const double R = std::max(t.true_radius, t.rim_radius) + 0.03;
  const Eigen::Vector2d c0 = t.true_center;
  Axes top{{100, 50, 500, 500}, -R, R, -R, R};
  auto rel = [&](const Eigen::Vector2d& p) { return top.px(p.x() - c0.x(), p.y() - c0.y()); };
  for (std::size_t i = 0; i < t.other.size(); i += 2) {
    const Eigen::Vector2d q(t.other[i].x(), t.other[i].y());
    if (top.inside(q.x() - c0.x(), q.y() - c0.y())) cv::circle(img, rel(q), 1, kGreen, cv::FILLED);
  }
  for (std::size_t i = 0; i < t.soil.size(); i += 2) {
    const Eigen::Vector2d q(t.soil[i].x(), t.soil[i].y());
    if (top.inside(q.x() - c0.x(), q.y() - c0.y())) cv::circle(img, rel(q), 1, kSoil, cv::FILLED);
  }
  const double scale = top.r.width / (top.x1 - top.x0);
  cv::circle(img, rel(c0), static_cast<int>(t.true_radius * scale), kBlack, 2, cv::LINE_AA);
  if (t.rim_radius > 0.0) {
    cv::circle(img, rel(t.rim_center), static_cast<int>(t.rim_radius * scale), kBlue, 1,
               cv::LINE_AA);
  }
  auto cross = [&](cv::Point p, const cv::Scalar& c, int s) {
    cv::line(img, {p.x - s, p.y - s}, {p.x + s, p.y + s}, c, 2, cv::LINE_AA);
    cv::line(img, {p.x - s, p.y + s}, {p.x + s, p.y - s}, c, 2, cv::LINE_AA);
  };
  cv::drawMarker(img, rel(c0), kBlack, cv::MARKER_CROSS, 22, 2);
  cv::drawMarker(img, rel({c0.x(), t.true_gmin_y}), kBlack, cv::MARKER_CROSS, 16, 2);
  cross(rel(t.paper_center), kRed, 8);
  cross(rel({t.paper_center.x(), t.paper_gmin_y}), kRed, 6);
  cv::circle(img, rel(t.rim_center), 7, kBlue, 2, cv::LINE_AA);
  cv::circle(img, rel({t.rim_center.x(), t.rim_gmin_y}), 5, kBlue, 2, cv::LINE_AA);
  cv::drawMarker(img, rel(t.target), kMagenta, cv::MARKER_DIAMOND, 16, 2);
  draw_axes(img, top, "One scene from above (camera at the bottom)", "x - true axis, mm",
            "y - true axis, mm", 0.05, 0.05, 1000.0, 1000.0);
  legend(img, {top.r.x + 8, top.r.y + 18},
         {{"soil plane inliers", kSoil},
          {"other points (plant, rim)", kGreen},
          {"truth: axis, g_min, soil disk (black)", kBlack},
          {"paper: median, min y (x)", kRed},
          {"rim estimator: centre, g_min (o)", kBlue},
          {"probe target (diamond)", kMagenta}});

  constexpr double L = 25.0;
  Axes sc{{770, 50, 500, 500}, -L, L, -L, L};
  std::size_t clipped[2] = {0, 0};
  const std::vector<Eigen::Vector2d>* sets[2] = {&e.paper_mm, &e.rim_mm};
  for (int s = 0; s < 2; ++s) {
    for (const auto& p : *sets[s]) {
      const double x = std::clamp(p.x(), -L, L), y = std::clamp(p.y(), -L, L);
      const bool clip = x != p.x() || y != p.y();
      clipped[s] += clip;
      const auto q = sc.px(x, y);
      if (s == 0) {
        cross(q, kRed, clip ? 6 : 4);
      } else {
        cv::circle(img, q, clip ? 5 : 3, kBlue, clip ? cv::FILLED : 1, cv::LINE_AA);
      }
    }
  }
  cv::drawMarker(img, sc.px(0, 0), kBlack, cv::MARKER_CROSS, 30, 1);
  draw_axes(img, sc,
            "Centre error over " + std::to_string(e.rim_mm.size()) + " scenes (D435 noise)",
            "x error, mm", "y error, mm", 5.0, 5.0);
  legend(img, {sc.r.x + 8, sc.r.y + 18},
         {{"paper (median): " + std::to_string(e.paper_mm.size()) + ", " +
               std::to_string(clipped[0]) + " beyond 25 mm (on the border)",
           kRed},
          {"rim estimator: " + std::to_string(e.rim_mm.size()) + ", " + std::to_string(clipped[1]) +
               " beyond 25 mm",
           kBlue}});
  return cv::imwrite(path, img);
}

}  // namespace iwm::perception_eval
