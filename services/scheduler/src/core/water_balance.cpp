#include "iwm/scheduler/water_balance.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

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

WaterBalance::WaterBalance(const common::ContainerSpec& spec, WaterBalanceParams params,
                           WaterState initial)
    : spec_(spec), params_(params), state_(initial) {
  et_.variance = params_.et_scale_sigma * params_.et_scale_sigma;
}

double WaterBalance::crop_factor(double time_s) const {
  const double kc = params_.crop.kc(time_s / kDay - spec_.planted_day);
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
    if (et_.scale > 0.0) et_since_mm_ += et / et_.scale;
    state_.variance_mm2 += params_.process_noise_mm2_per_day * days;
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
    const double kc_eto = params_.crop.kc(t / kDay - spec_.planted_day) * et_.scale;
    for (int h = 0; h < 72; ++h) {
      const double mm = kc_eto * eto_->eto_mm(t, t + 3600.0);
      if (mm >= left) return t + (mm > 0.0 ? left / mm : 0.0) * 3600.0;
      left -= mm;
      t += 3600.0;
    }
  }
  // Walk the forecast a day at a time: Kc changes with the growth stage.
  for (int i = 0; i < 3650; ++i) {
    const double kc = params_.crop.kc(t / kDay - spec_.planted_day);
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

}  // namespace iwm::scheduler
