#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "iwm/soil_surface/stages.hpp"

namespace iwm::soil_surface {

void warm_up_colour_conversion() {
  static const bool done = [] {
    cv::Mat px(1, 1, CV_32FC3, cv::Scalar(0.5, 0.4, 0.3)), lab;
    cv::cvtColor(px, lab, cv::COLOR_RGB2Lab);
    return true;
  }();
  (void)done;
}

Appearance AppearanceExtractor::compute(const RgbView& image,
                                        const std::vector<std::uint32_t>& pixels) const {
  Appearance a;
  if (!image.check().empty() || pixels.size() < s_.min_pixels) return a;
  const std::size_t npx = static_cast<std::size_t>(image.width) * image.height;
  cv::Mat rgb(static_cast<int>(pixels.size()), 1, CV_32FC3);
  int n = 0;
  for (const auto idx : pixels) {
    if (idx >= npx) continue;
    const std::uint8_t* p = image.data +
                            static_cast<std::size_t>(idx / image.width) * image.effective_step() +
                            static_cast<std::size_t>(idx % image.width) * 3;
    rgb.at<cv::Vec3f>(n++, 0) = cv::Vec3f(p[0] / 255.0f, p[1] / 255.0f, p[2] / 255.0f);
  }
  if (static_cast<std::size_t>(n) < s_.min_pixels) return a;
  rgb = rgb.rowRange(0, n);
  cv::Mat lab;
  cv::cvtColor(rgb, lab, cv::COLOR_RGB2Lab);  // float input: L* 0..100, a*, b*
  std::vector<double> L(static_cast<std::size_t>(n)), C(static_cast<std::size_t>(n));
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const auto v = lab.at<cv::Vec3f>(i, 0);
    L[static_cast<std::size_t>(i)] = v[0];
    C[static_cast<std::size_t>(i)] = std::hypot(v[1], v[2]);
    sum += v[0];
    sum2 += static_cast<double>(v[0]) * v[0];
  }
  auto median = [](std::vector<double>& v) {
    const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
  };
  a.pixels = static_cast<std::size_t>(n);
  a.lightness = median(L);
  a.chroma = median(C);
  const double mean = sum / n;
  a.texture = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
  return a;
}

}  // namespace iwm::soil_surface
