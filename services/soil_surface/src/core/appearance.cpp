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

namespace {
/// CIELAB (D65) of the given pixels; row i is pixel i (pixels out of the image are skipped).
cv::Mat lab_of(const RgbView& image, const std::vector<std::uint32_t>& pixels) {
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
  cv::Mat lab;
  if (n == 0) return lab;
  cv::cvtColor(rgb.rowRange(0, n), lab, cv::COLOR_RGB2Lab);  // float: L* 0..100, a*, b*
  return lab;
}
}  // namespace

double AppearanceExtractor::reference_lightness(
    const RgbView& image, const std::vector<std::uint32_t>& candidates) const {
  if (!image.check().empty() || candidates.size() < s_.reference_min_pixels) return 0.0;
  const cv::Mat lab = lab_of(image, candidates);
  std::vector<double> L;
  for (int i = 0; i < lab.rows; ++i) {
    const auto v = lab.at<cv::Vec3f>(i, 0);
    if (v[0] >= s_.reference_min_lightness && std::hypot(v[1], v[2]) <= s_.reference_max_chroma) {
      L.push_back(v[0]);
    }
  }
  if (L.size() < s_.reference_min_pixels) return 0.0;
  const auto mid = L.begin() + static_cast<std::ptrdiff_t>(L.size() / 2);
  std::nth_element(L.begin(), mid, L.end());
  return *mid;
}

double AppearanceExtractor::green_fraction(const RgbView& image,
                                           const std::vector<std::uint32_t>& pixels,
                                           std::size_t max_pixels) const {
  if (!image.check().empty() || pixels.empty()) return 0.0;
  const std::size_t stride =
      max_pixels > 0 ? std::max<std::size_t>(1, pixels.size() / max_pixels) : 1;
  std::vector<std::uint32_t> sub;
  sub.reserve(pixels.size() / stride + 1);
  for (std::size_t i = 0; i < pixels.size(); i += stride) sub.push_back(pixels[i]);
  const cv::Mat lab = lab_of(image, sub);
  if (lab.rows == 0) return 0.0;
  int green = 0;
  for (int i = 0; i < lab.rows; ++i) green += lab.at<cv::Vec3f>(i, 0)[1] < -s_.green_min_a;
  return static_cast<double>(green) / lab.rows;
}

Appearance AppearanceExtractor::compute(const RgbView& image,
                                        const std::vector<std::uint32_t>& pixels) const {
  Appearance a;
  if (!image.check().empty() || pixels.size() < s_.min_pixels) return a;
  const std::size_t npx = static_cast<std::size_t>(image.width) * image.height;
  std::size_t valid = 0;
  for (const auto idx : pixels) valid += idx < npx ? 1 : 0;
  if (valid < s_.min_pixels) return a;
  // Statistics on an even subsample of at most max_pixels (medians of 4096 are as good).
  const std::size_t stride =
      s_.max_pixels > 0 ? std::max<std::size_t>(1, valid / s_.max_pixels) : 1;
  cv::Mat rgb(static_cast<int>(valid / stride + 1), 1, CV_32FC3);
  int n = 0;
  std::size_t k = 0;
  for (const auto idx : pixels) {
    if (idx >= npx || (k++ % stride) != 0) continue;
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
  a.pixels = valid;
  a.lightness = median(L);
  a.chroma = median(C);
  const double mean = sum / n;
  a.texture = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
  return a;
}

}  // namespace iwm::soil_surface
