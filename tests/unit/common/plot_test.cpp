#include "iwm/common/plot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <unistd.h>

namespace iwm::plot {
namespace {

bool round_step(double step) {
  const double mag = std::pow(10.0, std::floor(std::log10(step)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (std::abs(step - m * mag) < 1e-9 * mag) return true;
  }
  return false;
}

// The axes the report's readers complained of (ticks at 4.73 and 0.699): every tick now a
// multiple of a round step, the ticks covering the data.
TEST(Plot, TicksAreRoundAndCoverTheData) {
  struct Case {
    double lo, hi;
  } cases[] = {{-38.6, 24.4}, {1.0, 10.0}, {0.0, 4.73}, {0.0, 0.699}, {-0.003, 0.0021},
               {86400.0, 950400.0}, {-7.12, -7.0}, {12.0, 13.0}};
  for (const auto& c : cases) {
    const auto t = nice_ticks(c.lo, c.hi, 5);
    ASSERT_GE(t.size(), 2u) << c.lo << " " << c.hi;
    EXPECT_LE(t.front(), c.lo);
    EXPECT_GE(t.back(), c.hi);
    EXPECT_LE(t.size(), 12u);
    const double step = t[1] - t[0];
    EXPECT_TRUE(round_step(step)) << step;
    for (std::size_t i = 0; i < t.size(); ++i) {
      EXPECT_NEAR(t[i] / step, std::round(t[i] / step), 1e-6) << t[i];
    }
  }
  EXPECT_TRUE(nice_ticks(1.0, 1.0).empty());
  EXPECT_TRUE(nice_ticks(0.0, std::nan("")).empty());
  EXPECT_EQ(tick_text(10.0, 10.0), "10");
  EXPECT_EQ(tick_text(-7.5, 0.5), "-7.5");
  EXPECT_EQ(tick_text(0.25, 0.05), "0.25");
  EXPECT_EQ(tick_text(-0.0, 1.0), "0");
  EXPECT_EQ(tick_text(0.6, 0.2), "0.6");
}

TEST(Plot, DrawsTheSeriesAndALegend) {
  Panel p{"error by visit", "visit", "pp", {}};
  Series a{{1, 2, 3, 4}, {5, -3, 2, 1}, {200, 60, 20}, 2, false, false, "RMSE"};
  Series b{{1, 2, 3}, {4, 0, -2}, {40, 160, 230}, 2, false, true, "coarse"};
  Series c{{1, 2}, {std::nan(""), 3.0}, {60, 180, 60}, 2, false, true, ""};  // NaN skipped
  p.series = {a, b, c};
  char tmpl[] = "/tmp/iwm-plot-XXXXXX";
  const int fd = mkstemp(tmpl);
  ASSERT_GE(fd, 0);
  close(fd);
  const std::string path = std::string(tmpl) + ".png";
  ASSERT_TRUE(write_png(path, {p}, 400, 300));
  const cv::Mat img = cv::imread(path);
  std::remove(path.c_str());
  std::remove(tmpl);
  ASSERT_EQ(img.cols, 400);
  ASSERT_EQ(img.rows, 300);
  // The series' colours are on the image (lines, markers and the legend's swatches).
  int red = 0, blue = 0;
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b v = img.at<cv::Vec3b>(y, x);
      if (v == cv::Vec3b(200, 60, 20)) ++red;
      if (v == cv::Vec3b(40, 160, 230)) ++blue;
    }
  }
  EXPECT_GT(red, 50);
  EXPECT_GT(blue, 10);
  EXPECT_FALSE(write_png(path, {}, 400, 300));
}

}  // namespace
}  // namespace iwm::plot
