#include "iwm/scheduler/container_filter.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace iwm::scheduler {

namespace {
double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); }
double normal_pdf(double z) { return std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI); }

void symmetrise(Eigen::Matrix4d& P) { P = 0.5 * (P + P.transpose()).eval(); }
}  // namespace

const char* filter_modality_name(int m) {
  switch (m) {
    case kFilterProbe: return "probe";
    case kFilterFeel: return "feel";
    case kFilterAppearance: return "appearance";
  }
  return "?";
}

void ContainerFilter::reset(double aw_pct, double sigma_pct,
                            const std::array<double, 3>& bias_sigma_pct) {
  x_ = Eigen::Vector4d(aw_pct, 0.0, 0.0, 0.0);
  P_ = Eigen::Matrix4d::Zero();
  P_(0, 0) = sigma_pct * sigma_pct;
  for (int m = 0; m < 3; ++m) P_(1 + m, 1 + m) = bias_sigma_pct[m] * bias_sigma_pct[m];
  initialised_ = true;
}

double ContainerFilter::sigma_pct() const { return std::sqrt(std::max(0.0, P_(0, 0))); }
double ContainerFilter::bias_sigma_pct(int m) const {
  return std::sqrt(std::max(0.0, P_(1 + m, 1 + m)));
}

void ContainerFilter::predict(double d_aw_pct, double process_var_pct2, double days,
                              const FilterParams& p) {
  if (std::isfinite(d_aw_pct)) x_(0) += d_aw_pct;
  if (std::isfinite(process_var_pct2) && process_var_pct2 > 0.0) P_(0, 0) += process_var_pct2;
  if (std::isfinite(days) && days > 0.0) {
    for (int m = 1; m < 4; ++m) P_(m, m) += p.bias_drift_pct2_per_day * days;
  }
}

void ContainerFilter::irrigate(double add_pct, double sigma_scale) {
  if (!(add_pct > 0.0) || !std::isfinite(add_pct)) return;
  if (std::isfinite(sigma_scale) && sigma_scale > 1.0) {
    for (int k = 0; k < 4; ++k) {
      P_(0, k) *= sigma_scale;
      P_(k, 0) = P_(0, k);
    }
    P_(0, 0) *= sigma_scale;  // the water's variance by the square
  }
  // a' = min(X, 100) with X = a + add ~ N(m, s^2). Moments of the clipped Gaussian; by Stein's
  // lemma Cov(min(X, c), y) = Cov(X, y) P(X < c) for every other state y.
  const double m = x_(0) + add_pct;
  const double s = sigma_pct();
  if (!(s > 1e-9)) {
    x_(0) = std::min(m, 100.0);
    return;
  }
  const double u = (m - 100.0) / s;  // excess Y = max(0, X - 100)
  const double f_over = normal_cdf(u);
  const double ey = (m - 100.0) * f_over + s * normal_pdf(u);
  const double ey2 = ((m - 100.0) * (m - 100.0) + s * s) * f_over + (m - 100.0) * s * normal_pdf(u);
  const double var_y = std::max(0.0, ey2 - ey * ey);
  const double f_under = 1.0 - f_over;
  const double var = std::max(1e-6, s * s + var_y - 2.0 * s * s * f_over);
  x_(0) = m - ey;
  for (int k = 1; k < 4; ++k) {
    P_(0, k) *= f_under;
    P_(k, 0) = P_(0, k);
  }
  P_(0, 0) = var;
}

FilterUpdate ContainerFilter::update(const std::array<FilterObservation, 3>& obs,
                                     const FilterParams& p) {
  FilterUpdate u;
  struct Row {
    int m;
    double z, r;
  };
  std::vector<Row> rows;
  double wsum = 0.0, wz = 0.0;
  for (int m = 0; m < 3; ++m) {
    const auto& o = obs[static_cast<std::size_t>(m)];
    if (!o.valid) continue;
    if (!std::isfinite(o.value_pct) || !std::isfinite(o.sigma_pct) || !(o.sigma_pct > 0.0)) {
      u.note[m] = "not finite";
      continue;
    }
    const auto mi = static_cast<std::size_t>(m);
    const double c2 = std::max(0.0, o.container_sigma_pct * o.container_sigma_pct);
    const double r = std::max(p.min_visit_sigma_pct * p.min_visit_sigma_pct,
                              o.sigma_pct * o.sigma_pct - c2);
    // Against the state before this visit: a + b_m.
    const double pred = x_(0) + x_(1 + m);
    const double s2 = P_(0, 0) + 2.0 * P_(0, 1 + m) + P_(1 + m, 1 + m) + r;
    const double nu = o.value_pct - pred;
    const double z = nu / std::sqrt(s2);
    u.z[mi] = z;
    if (std::abs(z) > p.gate_sigma) {
      u.note[m] = "inconsistent with the container's state (" + std::to_string(z).substr(0, 5) +
                  " sigma), left out";
      continue;
    }
    rows.push_back({m, o.value_pct, r});
    // The measurement alone, less the bias learned so far.
    const double v = r + P_(1 + m, 1 + m);
    wsum += 1.0 / v;
    wz += (o.value_pct - x_(1 + m)) / v;
  }
  if (wsum > 0.0) {
    u.measured_valid = true;
    u.measured_pct = wz / wsum;
    u.measured_sigma_pct = std::sqrt(1.0 / wsum);
  }
  for (const auto& row : rows) {
    Eigen::RowVector4d H = Eigen::RowVector4d::Zero();
    H(0) = 1.0;
    H(1 + row.m) = 1.0;
    const double s2 = (H * P_ * H.transpose())(0, 0) + row.r;
    const Eigen::Vector4d K = P_ * H.transpose() / s2;
    const double nu = row.z - (H * x_)(0, 0);
    x_ += K * nu;
    // Joseph form: stays symmetric and positive.
    const Eigen::Matrix4d A = Eigen::Matrix4d::Identity() - K * H;
    P_ = A * P_ * A.transpose() + K * row.r * K.transpose();
    symmetrise(P_);
    u.used[static_cast<std::size_t>(row.m)] = true;
    u.chi2 += u.z[static_cast<std::size_t>(row.m)] * u.z[static_cast<std::size_t>(row.m)];
    ++u.dof;
  }
  return u;
}

std::string ContainerFilter::to_json() const {
  nlohmann::json j;
  j["x"] = std::vector<double>(x_.data(), x_.data() + 4);
  std::vector<double> P;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) P.push_back(P_(r, c));
  }
  j["P"] = P;
  j["synced_depletion_mm"] = synced_depletion_mm;
  j["synced_variance_mm2"] = synced_variance_mm2;
  j["synced_time_s"] = synced_time_s;
  return j.dump();
}

ContainerFilter ContainerFilter::from_json(const std::string& text) {
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("x") || !j.contains("P") ||
      !j["x"].is_array() || !j["P"].is_array() || j["x"].size() != 4 || j["P"].size() != 16) {
    throw std::invalid_argument("container filter state: expected {x: [4], P: [16], ...}");
  }
  ContainerFilter f;
  for (int i = 0; i < 4; ++i) {
    if (!j["x"][i].is_number()) throw std::invalid_argument("container filter state: x not numeric");
    f.x_(i) = j["x"][i].get<double>();
  }
  for (int i = 0; i < 16; ++i) {
    if (!j["P"][i].is_number()) throw std::invalid_argument("container filter state: P not numeric");
    f.P_(i / 4, i % 4) = j["P"][i].get<double>();
  }
  if (!f.x_.allFinite() || !f.P_.allFinite()) {
    throw std::invalid_argument("container filter state: not finite");
  }
  for (int i = 0; i < 4; ++i) {
    if (!(f.P_(i, i) >= 0.0)) throw std::invalid_argument("container filter state: negative variance");
  }
  f.synced_depletion_mm = j.value("synced_depletion_mm", 0.0);
  f.synced_variance_mm2 = j.value("synced_variance_mm2", 0.0);
  f.synced_time_s = j.value("synced_time_s", 0.0);
  f.initialised_ = true;
  return f;
}

}  // namespace iwm::scheduler
