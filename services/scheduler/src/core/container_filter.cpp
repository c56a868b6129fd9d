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
  pending_.active = true;
  pending_.x = x_;
  pending_.P = P_;
  pending_.add_pct = add_pct;
  pending_.have = last_have_;
  pending_.obs = last_obs_;
  last_have_ = {};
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
    pending_.water_after_pct = x_(0);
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
  pending_.water_after_pct = x_(0);
}

DrainageResult ContainerFilter::observe_drainage(double drained_pct, double sigma_pct,
                                                 double threshold_pct) {
  DrainageResult res;
  if (!pending_.active || !std::isfinite(drained_pct) || !std::isfinite(sigma_pct) ||
      !std::isfinite(threshold_pct) || !(sigma_pct > 0.0)) {
    return res;
  }
  const double moved = x_(0) - pending_.water_after_pct;  // ET etc. since the irrigation
  Eigen::Vector4d x = pending_.x;
  Eigen::Matrix4d P = pending_.P;
  const double add = pending_.add_pct;
  if (drained_pct > threshold_pct) {
    // Overflowed: a = 100 + drained - add, measured; the water now at field capacity, known
    // to the measurement's sigma at most, and no longer correlated with the biases.
    const double z = 100.0 + drained_pct - add;
    res.overflowed = true;
    missed_overflows_ = 0;
    anchors_ = std::min(anchors_ + 1, 1000000);
    res.water_before_pct = z;
    for (std::size_t m = 0; m < 3; ++m) {
      res.have[m] = pending_.have[m];
      res.error_pct[m] = pending_.have[m] ? pending_.obs[m] - z : 0.0;
    }
    const double s2 = P(0, 0) + sigma_pct * sigma_pct;
    const Eigen::Vector4d K = P.col(0) / s2;
    x += K * (z - x(0));
    P -= K * P.row(0);
    symmetrise(P);
    x(0) = 100.0 + moved;
    const double fc_var = std::min(P(0, 0), sigma_pct * sigma_pct);
    for (int k = 0; k < 4; ++k) P(0, k) = P(k, 0) = 0.0;
    P(0, 0) = fc_var;
  } else {
    // Did not overflow: X = a + add <= c. The Gaussian of X cut at c; every other state moves
    // with X by its regression on it (Gaussian conditioning on a linear function).
    const double c = 100.0 + threshold_pct;
    const double m = x(0) + add;
    const double s = std::sqrt(std::max(P(0, 0), 1e-12));
    const double beta = (c - m) / s;
    const double cdf = normal_cdf(beta);
    // P(no overflow) below 1/2: the refill was meant to overflow and did not.
    if (cdf < 0.5) missed_overflows_ = std::min(5, missed_overflows_ + 1);
    if (cdf < 1e-9) {  // the belief was sure it overflows: leave the state to the sensors
      pending_.active = false;
      res.applied = true;
      return res;
    }
    const double lambda = normal_pdf(beta) / cdf;
    const double mean_x = m - s * lambda;
    const double var_x = std::max(1e-6, s * s * (1.0 - beta * lambda - lambda * lambda));
    const Eigen::Vector4d g = P.col(0) / (s * s);  // regression of the state on X
    x += g * (mean_x - m);
    P += g * g.transpose() * (var_x - s * s);
    symmetrise(P);
    x(0) = std::min(mean_x, c) + moved;
    P(0, 0) = var_x;
    for (int k = 1; k < 4; ++k) P(0, k) = P(k, 0) = g(k) * var_x;
  }
  x_ = x;
  P_ = P;
  pending_.active = false;
  res.applied = true;
  return res;
}

FilterUpdate ContainerFilter::update(const std::array<FilterObservation, 3>& obs,
                                     const FilterParams& p) {
  FilterUpdate u;
  last_have_ = {};
  struct Row {
    int m;
    double z, r;
  };
  std::vector<Row> rows;
  double wsum = 0.0, wz = 0.0;
  for (int k = 0; k < 3; ++k) {
    const int m = k < 2 ? 0 : 1;
    const int n = k == 0 ? 1 : 2;
    u.pair_state_cov[static_cast<std::size_t>(k)] =
        P_(0, 0) + P_(0, 1 + m) + P_(0, 1 + n) + P_(1 + m, 1 + n);
  }
  for (int m = 0; m < 3; ++m) {
    const auto& o = obs[static_cast<std::size_t>(m)];
    if (!o.valid) continue;
    if (!std::isfinite(o.value_pct) || !std::isfinite(o.sigma_pct) || !(o.sigma_pct > 0.0)) {
      u.note[m] = "not finite";
      continue;
    }
    const auto mi = static_cast<std::size_t>(m);
    const double c2 = std::max(0.0, o.container_sigma_pct * o.container_sigma_pct);
    const double r = std::max({p.min_visit_sigma_pct * p.min_visit_sigma_pct,
                               o.sigma_pct * o.sigma_pct - c2, p.visit_var_floor_pct2[mi]});
    last_have_[mi] = true;
    last_obs_[mi] = o.value_pct;
    // Against the state before this visit: a + b_m.
    const double pred = x_(0) + x_(1 + m);
    const double s2 = P_(0, 0) + 2.0 * P_(0, 1 + m) + P_(1 + m, 1 + m) + r;
    const double nu = o.value_pct - pred;
    const double z = nu / std::sqrt(s2);
    u.z[mi] = z;
    u.scored[mi] = true;
    u.nu[mi] = nu;
    u.state_var[mi] = s2 - r;
    u.r[mi] = r;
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
  if (missed_overflows_ > 0) j["missed_overflows"] = missed_overflows_;
  if (anchors_ > 0) j["anchors"] = anchors_;
  if (pending_.active) {
    std::vector<double> pending_p;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) pending_p.push_back(pending_.P(r, c));
    }
    j["pending"] = {{"x", std::vector<double>(pending_.x.data(), pending_.x.data() + 4)},
                    {"P", pending_p},
                    {"add_pct", pending_.add_pct},
                    {"water_after_pct", pending_.water_after_pct}};
    // The readings of the visit before the irrigation (null: not measured): an overflow
    // scores them against the water it measures.
    nlohmann::json obs = nlohmann::json::array();
    for (std::size_t m = 0; m < 3; ++m) {
      obs.push_back(pending_.have[m] ? nlohmann::json(pending_.obs[m]) : nlohmann::json());
    }
    j["pending"]["obs"] = obs;
  }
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
  if (j.contains("missed_overflows") && j["missed_overflows"].is_number_integer()) {
    f.missed_overflows_ = std::clamp(j["missed_overflows"].get<int>(), 0, 5);
  }
  if (j.contains("anchors") && j["anchors"].is_number_integer()) {
    f.anchors_ = std::clamp(j["anchors"].get<int>(), 0, 1000000);
  }
  if (j.contains("pending") && j["pending"].is_object()) {
    const auto& p = j["pending"];
    bool ok = p.contains("x") && p.contains("P") && p["x"].is_array() && p["P"].is_array() &&
              p["x"].size() == 4 && p["P"].size() == 16 && p.value("add_pct", 0.0) > 0.0;
    for (int i = 0; ok && i < 4; ++i) ok = p["x"][i].is_number();
    for (int i = 0; ok && i < 16; ++i) ok = p["P"][i].is_number();
    if (ok) {  // a malformed pending part is dropped: the drainage is then just not used
      for (int i = 0; i < 4; ++i) f.pending_.x(i) = p["x"][i].get<double>();
      for (int i = 0; i < 16; ++i) f.pending_.P(i / 4, i % 4) = p["P"][i].get<double>();
      f.pending_.add_pct = p.value("add_pct", 0.0);
      f.pending_.water_after_pct = p.value("water_after_pct", f.x_(0));
      if (p.contains("obs") && p["obs"].is_array() && p["obs"].size() == 3) {
        for (std::size_t m = 0; m < 3; ++m) {
          const auto& o = p["obs"][m];
          f.pending_.have[m] = o.is_number() && std::isfinite(o.get<double>());
          f.pending_.obs[m] = f.pending_.have[m] ? o.get<double>() : 0.0;
        }
      }
      f.pending_.active = f.pending_.x.allFinite() && f.pending_.P.allFinite() &&
                          std::isfinite(f.pending_.water_after_pct);
    }
  }
  f.initialised_ = true;
  return f;
}

}  // namespace iwm::scheduler
