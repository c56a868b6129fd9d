#include "iwm/scheduler/water_balance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace iwm::scheduler {

namespace {
constexpr double kDay = 86400.0;
}

double CropCurve::kc(double d) const {
  if (d <= l_ini) return kc_ini;
  d -= l_ini;
  if (d <= l_dev) return kc_ini + (kc_mid - kc_ini) * d / l_dev;
  d -= l_dev;
  if (d <= l_mid) return kc_mid;
  d -= l_mid;
  if (d <= l_late) return kc_mid + (kc_end - kc_mid) * d / l_late;
  return kc_end;
}

double cover_crop_coefficient(const CoverKcParams& p, double fc, double h) {
  fc = std::clamp(fc, 0.0, 1.0);
  h = std::max(0.0, h);
  const double kd = std::min({1.0, p.ml * fc, std::pow(fc, 1.0 / (1.0 + h))});
  return p.kc_min + kd * (p.kc_full - p.kc_min);
}

WaterBalance::WaterBalance(const common::ContainerSpec& spec, WaterBalanceParams params,
                           WaterState initial)
    : spec_(spec), params_(params), state_(initial) {
  et_.variance = params_.et_scale_sigma * params_.et_scale_sigma;
}

bool WaterBalance::set_canopy(double cover_frac, double height_m, double time_s,
                              const std::string& request_id) {
  if (!params_.cover.enabled) return false;
  if (!std::isfinite(cover_frac) || cover_frac < 0.0 || cover_frac > 1.0 ||
      !std::isfinite(height_m) || height_m < 0.0 || height_m > 2.0 || !std::isfinite(time_s)) {
    return false;
  }
  canopy_ = MeasuredCanopy{cover_frac, height_m,
                           cover_crop_coefficient(params_.cover, cover_frac, height_m), time_s,
                           request_id};
  return true;
}

bool WaterBalance::canopy_holds(double time_s) const {
  // The newest canopy stands for the plant within max_age_days of its visit, either way.
  return canopy_ && params_.cover.enabled &&
         std::abs(time_s - canopy_->time_s) <= params_.cover.max_age_days * kDay;
}

const char* WaterBalance::kc_source(double time_s) const {
  return canopy_holds(time_s) ? "canopy" : "calendar";
}

double WaterBalance::kc_at(double time_s) const {
  return canopy_holds(time_s) ? canopy_->kc : params_.crop.kc(time_s / kDay - spec_.planted_day);
}

double WaterBalance::crop_factor(double time_s) const {
  const double kc = kc_at(time_s);
  // FAO-56 Eq. 84: Ks = (TAW - Dr) / ((1 - p) TAW) once Dr exceeds RAW.
  const double taw = spec_.taw_mm();
  const double raw = spec_.raw_mm();
  double ks = 1.0;
  if (state_.depletion_mm > raw) ks = std::max(0.0, (taw - state_.depletion_mm) / (taw - raw));
  return kc * ks * et_.scale;
}

double WaterBalance::etc_mm_per_day(double time_s) const {
  return crop_factor(time_s) * params_.eto_mm_per_day;
}

double WaterBalance::etc_between(double t0, double t1) const {
  const double eto = eto_ != nullptr ? eto_->eto_mm(t0, t1)
                                     : params_.eto_mm_per_day * (t1 - t0) / kDay;
  return crop_factor(t0) * eto;
}

void WaterBalance::predict(double time_s) {
  if (time_s <= state_.time_s) return;
  // Steps of at most an hour keep Ks current as the depletion crosses RAW.
  while (state_.time_s < time_s) {
    const double dt = std::min(3600.0, time_s - state_.time_s);
    const double days = dt / kDay;
    const double et = etc_between(state_.time_s, state_.time_s + dt);
    state_.depletion_mm = std::clamp(state_.depletion_mm + et, 0.0, spec_.taw_mm());
    // The doubt of the ET scale: the ET since the last estimate is known to its sigma, so
    // the depletion's variance grows by var(scale) x ((E + dE)^2 - E^2), E at scale 1.
    const double e0 = et_since_mm_;
    if (et_.scale > 0.0) et_since_mm_ += et / et_.scale;
    state_.variance_mm2 += params_.process_noise_mm2_per_day * days +
                           std::max(0.0, et_.variance) * (et_since_mm_ * et_since_mm_ - e0 * e0);
    state_.time_s += dt;
  }
}

void WaterBalance::set_estimate(double available_water_pct, double sigma_pct) {
  const double taw = spec_.taw_mm();
  state_.depletion_mm = std::clamp(taw * (1.0 - available_water_pct / 100.0), 0.0, taw);
  state_.variance_mm2 = std::pow(taw * std::max(sigma_pct, 0.1) / 100.0, 2);
  anchor_depletion_mm_ = state_.depletion_mm;
  anchor_variance_mm2_ = state_.variance_mm2;
  et_since_mm_ = 0.0;
}

bool WaterBalance::learn_et_scale(double aw_pct, double sigma_pct) {
  if (!params_.learn_et_scale || anchor_variance_mm2_ < 0.0) return false;
  if (!std::isfinite(aw_pct) || !std::isfinite(sigma_pct) || !(sigma_pct > 0.0)) return false;
  if (et_since_mm_ < params_.min_et_for_learning_mm) return false;
  // At the bounds the estimate is clipped (wetter than FC, drier than WP): no scale in it.
  if (aw_pct < 5.0 || aw_pct > 95.0) return false;
  const double taw = spec_.taw_mm();
  const double measured_mm = taw * (1.0 - aw_pct / 100.0);
  const double var_measured = std::pow(taw * sigma_pct / 100.0, 2);
  // Observed scale: the water lost over the ET the model expected at scale 1.
  const double z = (measured_mm - anchor_depletion_mm_) / et_since_mm_;
  const double var_z = (var_measured + anchor_variance_mm2_) / (et_since_mm_ * et_since_mm_);
  const double days = std::max(0.0, (state_.time_s - et_.time_s) / kDay);
  const double p = std::min(params_.et_scale_sigma * params_.et_scale_sigma,
                            et_.variance + params_.et_scale_drift_per_day * days);
  const double k = p / (p + var_z);
  et_.scale = std::clamp(et_.scale + k * (z - et_.scale), 0.3, 3.0);
  et_.variance = (1.0 - k) * p;
  ++et_.updates;
  et_.time_s = state_.time_s;
  return true;
}

double WaterBalance::irrigate_mm(double mm) {
  if (!(mm > 0.0)) return 0.0;
  // The depletion after the water is max(0, D - mm) with D ~ N(mu, P): what goes past field
  // capacity drains. The mean and variance of that rectified Gaussian: a refill well past the
  // believed depletion leaves a pot at field capacity with little doubt (the belief is no
  // longer carried by the measurements' errors), one short of it keeps the doubt.
  const double mu = state_.depletion_mm - mm;
  const double s = sigma_mm();
  double mean = std::max(0.0, mu), var = 0.0;
  if (s > 1e-9) {
    const double z = mu / s;
    const double cdf = 0.5 * std::erfc(-z / std::sqrt(2.0));
    const double pdf = std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI);
    mean = mu * cdf + s * pdf;
    var = std::max(0.0, (mu * mu + s * s) * cdf + mu * s * pdf - mean * mean);
  }
  const double stored = std::max(0.0, state_.depletion_mm - mean);
  state_.depletion_mm = mean;
  state_.variance_mm2 = var;
  // The water added since the last estimate is not ET: the anchor moves with it.
  anchor_depletion_mm_ = std::max(0.0, anchor_depletion_mm_ - stored);
  if (anchor_variance_mm2_ >= 0.0) anchor_variance_mm2_ = std::min(anchor_variance_mm2_, var);
  return stored;
}

void WaterBalance::set_water(double depletion_mm, double variance_mm2) {
  if (std::isfinite(depletion_mm)) state_.depletion_mm = std::clamp(depletion_mm, 0.0, spec_.taw_mm());
  if (std::isfinite(variance_mm2) && variance_mm2 >= 0.0) state_.variance_mm2 = variance_mm2;
  if (anchor_variance_mm2_ >= 0.0) anchor_variance_mm2_ = std::max(anchor_variance_mm2_, state_.variance_mm2);
}

double WaterBalance::refill_litres(double k_sigma) const {
  if (!(state_.depletion_mm > 0.0)) return 0.0;
  const double mm = state_.depletion_mm - k_sigma * sigma_mm();
  return mm > 0 ? spec_.litres_for_mm(mm) : 0.0;
}

double WaterBalance::time_reaching_raw_s(double k_sigma) const {
  const double margin = spec_.raw_mm() - (state_.depletion_mm + k_sigma * sigma_mm());
  if (margin <= 0) return state_.time_s;
  double t = state_.time_s;
  double left = margin;
  if (eto_ != nullptr) {
    // The climate's forecast hour by hour for three days (its 48 h and the configured mean
    // after), then a day at a time.
    const double kc_eto = kc_at(t) * et_.scale;
    for (int h = 0; h < 72; ++h) {
      const double mm = kc_eto * eto_->eto_mm(t, t + 3600.0);
      if (mm >= left) return t + (mm > 0.0 ? left / mm : 0.0) * 3600.0;
      left -= mm;
      t += 3600.0;
    }
  }
  // Walk the forecast a day at a time: Kc changes with the growth stage.
  for (int i = 0; i < 3650; ++i) {
    const double kc = kc_at(t);
    const double rate = kc * params_.eto_mm_per_day * et_.scale;  // mm/day, Ks = 1 below RAW
    if (rate <= 0) return std::numeric_limits<double>::infinity();
    if (rate >= left) return t + left / rate * kDay;
    left -= rate;
    t += kDay;
  }
  return std::numeric_limits<double>::infinity();
}

double WaterBalance::sigma_mm() const { return std::sqrt(std::max(0.0, state_.variance_mm2)); }

double WaterBalance::available_water_pct() const {
  return 100.0 * (1.0 - state_.depletion_mm / spec_.taw_mm());
}

bool ProcessNoiseLearner::add(double days, double y_mm2, double weight) {
  if (!std::isfinite(days) || !std::isfinite(y_mm2) || !std::isfinite(weight) || !(days > 0.0) ||
      !(weight > 0.0)) {
    return false;
  }
  const double keep = 1.0 - 1.0 / std::max(1, params_.window);
  sw_tt_ = keep * sw_tt_ + weight * days * days;
  sw_ty_ = keep * sw_ty_ + weight * days * y_mm2;
  sw_yy_ = keep * sw_yy_ + weight * y_mm2 * y_mm2;
  n_ = keep * n_ + 1.0;
  ++samples_;
  return true;
}

double ProcessNoiseLearner::estimate() const {
  if (samples_ < 2 || !(sw_tt_ > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return sw_ty_ / sw_tt_;
}

double ProcessNoiseLearner::standard_error() const {
  const double q = estimate();
  if (!std::isfinite(q) || n_ <= 1.0) return std::numeric_limits<double>::quiet_NaN();
  // Weighted residuals about the fit, their variance per unit weight over n - 1 dof.
  const double rss = std::max(0.0, sw_yy_ - 2.0 * q * sw_ty_ + q * q * sw_tt_);
  return std::sqrt(rss / (n_ - 1.0) / sw_tt_);
}

double ProcessNoiseLearner::value() const {
  if (!params_.learn || samples_ < params_.min_visits) return prior_;
  const double q = estimate() + standard_error();
  if (!std::isfinite(q)) return prior_;
  return std::clamp(q, params_.floor_mm2_per_day, params_.ceiling_mm2_per_day);
}

std::string ProcessNoiseLearner::to_json() const {
  return nlohmann::json{{"sw_tt", sw_tt_}, {"sw_ty", sw_ty_}, {"sw_yy", sw_yy_},
                        {"n", n_},         {"samples", samples_}}
      .dump();
}

void ProcessNoiseLearner::from_json(const std::string& s) {
  const auto j = nlohmann::json::parse(s);
  const double tt = j.at("sw_tt").get<double>(), ty = j.at("sw_ty").get<double>(),
               yy = j.at("sw_yy").get<double>(), n = j.at("n").get<double>();
  const int samples = j.at("samples").get<int>();
  if (!std::isfinite(tt) || !std::isfinite(ty) || !std::isfinite(yy) || !std::isfinite(n) ||
      tt < 0.0 || yy < 0.0 || n < 0.0 || samples < 0) {
    throw std::invalid_argument("process noise state out of range: " + s);
  }
  sw_tt_ = tt;
  sw_ty_ = ty;
  sw_yy_ = yy;
  n_ = n;
  samples_ = samples;
}

}  // namespace iwm::scheduler
