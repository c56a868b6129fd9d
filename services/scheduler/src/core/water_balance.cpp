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
    : spec_(spec), params_(params), state_(initial) {}

double WaterBalance::etc_mm_per_day(double time_s) const {
  const double kc = params_.crop.kc(time_s / kDay - spec_.planted_day);
  // FAO-56 Eq. 84: Ks = (TAW - Dr) / ((1 - p) TAW) once Dr exceeds RAW.
  const double taw = spec_.taw_mm();
  const double raw = spec_.raw_mm();
  double ks = 1.0;
  if (state_.depletion_mm > raw) ks = std::max(0.0, (taw - state_.depletion_mm) / (taw - raw));
  return kc * ks * params_.eto_mm_per_day;
}

void WaterBalance::predict(double time_s) {
  if (time_s <= state_.time_s) return;
  // Steps of at most an hour keep Ks current as the depletion crosses RAW.
  while (state_.time_s < time_s) {
    const double dt = std::min(3600.0, time_s - state_.time_s);
    const double days = dt / kDay;
    state_.depletion_mm = std::clamp(state_.depletion_mm + etc_mm_per_day(state_.time_s) * days,
                                     0.0, spec_.taw_mm());
    state_.variance_mm2 += params_.process_noise_mm2_per_day * days;
    state_.time_s += dt;
  }
}

void WaterBalance::set_estimate(double available_water_pct, double sigma_pct) {
  const double taw = spec_.taw_mm();
  state_.depletion_mm = std::clamp(taw * (1.0 - available_water_pct / 100.0), 0.0, taw);
  state_.variance_mm2 = std::pow(taw * std::max(sigma_pct, 0.1) / 100.0, 2);
}

double WaterBalance::irrigate_mm(double mm) {
  const double stored = std::clamp(mm, 0.0, state_.depletion_mm);
  state_.depletion_mm -= stored;
  return stored;
}

double WaterBalance::refill_litres(double k_sigma) const {
  const double mm = state_.depletion_mm - k_sigma * sigma_mm();
  return mm > 0 ? spec_.litres_for_mm(mm) : 0.0;
}

double WaterBalance::time_reaching_raw_s(double k_sigma) const {
  const double margin = spec_.raw_mm() - (state_.depletion_mm + k_sigma * sigma_mm());
  if (margin <= 0) return state_.time_s;
  // Walk the forecast a day at a time: Kc changes with the growth stage.
  double t = state_.time_s;
  double left = margin;
  for (int i = 0; i < 3650; ++i) {
    const double kc = params_.crop.kc(t / kDay - spec_.planted_day);
    const double rate = kc * params_.eto_mm_per_day;  // mm/day, Ks = 1 below RAW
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
