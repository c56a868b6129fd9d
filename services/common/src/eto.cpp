// FAO-56 Penman-Monteith reference evapotranspiration (docs/eto.md). Equation numbers are those
// of Allen et al. (1998), FAO Irrigation and Drainage Paper 56.
#include "iwm/common/eto.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace iwm::eto {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSolarConstant = 0.0820;     // Gsc, MJ/m2/min
constexpr double kStefanBoltzmannDay = 4.903e-9;  // MJ/K4/m2/day
constexpr double kAlbedo = 0.23;              // the hypothetical grass reference
constexpr double kKelvin = 273.16;            // FAO-56 eq. 39 (and eq. 6's 273 below)

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

void require_finite(const std::string& input, double v) {
  if (!std::isfinite(v)) throw InputError(input, "must be a finite number, got " + num(v));
}

void require_range(const std::string& input, double v, double lo, double hi, const char* unit,
                   const char* what) {
  require_finite(input, v);
  if (v < lo || v > hi) {
    throw InputError(input, num(v) + ": " + what + " must be in [" + num(lo) + ", " + num(hi) +
                                "] " + unit);
  }
}

void check_site(const Site& s) {
  require_range("altitude", s.altitude_m, -500.0, 9000.0, "m", "altitude above sea level");
  require_finite("latitude", s.latitude_deg);
  if (s.latitude_deg <= -90.0 || s.latitude_deg >= 90.0) {
    throw InputError("latitude", num(s.latitude_deg) + ": latitude must be in (-90, 90) degrees");
  }
  if (s.day_of_year < 1 || s.day_of_year > 366) {
    throw InputError("day-of-year", std::to_string(s.day_of_year) +
                                        ": the day of the year must be in [1, 366]");
  }
}

void check_wind(double wind, double height) {
  require_range("wind", wind, 0.0, 50.0, "m/s", "wind speed");
  require_range("wind-height", height, 0.5, 100.0, "m", "the height of the wind measurement");
}

/// Solar geometry of a day: inverse relative distance Earth-Sun (eq. 23), declination (eq. 24),
/// sunset hour angle (eq. 25, clamped for polar day and night).
struct Sun {
  double dr, delta, ws, phi;
};
Sun sun(double latitude_deg, int j) {
  Sun s;
  s.phi = latitude_deg * kPi / 180.0;
  s.dr = 1.0 + 0.033 * std::cos(2.0 * kPi / 365.0 * j);
  s.delta = 0.409 * std::sin(2.0 * kPi / 365.0 * j - 1.39);
  s.ws = std::acos(std::clamp(-std::tan(s.phi) * std::tan(s.delta), -1.0, 1.0));
  return s;
}

double pressure_kpa(double z) { return 101.3 * std::pow((293.0 - 0.0065 * z) / 293.0, 5.26); }
double psychrometric_kpa_c(double p) { return 0.665e-3 * p; }
double slope_kpa_c(double t) {
  return 4098.0 * saturation_vapour_pressure_kpa(t) / ((t + 237.3) * (t + 237.3));
}
double clear_sky(double ra, double z) { return (0.75 + 2e-5 * z) * ra; }

/// The cloudiness factor of eq. 39, 1.35 Rs/Rso - 0.35, with Rs/Rso limited to [0.3, 1]
/// (FAO-56: <= 1; ASCE-EWRI 2005: >= 0.3, below which the factor would turn the longwave
/// loss into a gain).
double cloud_factor(double rs_rso) { return 1.35 * std::clamp(rs_rso, 0.3, 1.0) - 0.35; }

}  // namespace

double saturation_vapour_pressure_kpa(double t_c) {
  return 0.6108 * std::exp(17.27 * t_c / (t_c + 237.3));
}

double extraterrestrial_radiation_daily(double latitude_deg, int day_of_year) {
  const Sun s = sun(latitude_deg, day_of_year);
  const double ra = 24.0 * 60.0 / kPi * kSolarConstant * s.dr *
                    (s.ws * std::sin(s.phi) * std::sin(s.delta) +
                     std::cos(s.phi) * std::cos(s.delta) * std::sin(s.ws));
  return std::max(0.0, ra);
}

double daylight_hours(double latitude_deg, int day_of_year) {
  return 24.0 / kPi * sun(latitude_deg, day_of_year).ws;
}

double extraterrestrial_radiation_period(const Site& site, double hour, double period_h,
                                         double longitude_deg, double utc_offset_h,
                                         bool* daylight) {
  // Eq. 28-33: the solar time angle at the midpoint, with the seasonal correction Sc and the
  // longitude's offset from the time zone's centre (FAO-56 counts degrees west: Lz, Lm).
  const Sun s = sun(site.latitude_deg, site.day_of_year);
  const double b = 2.0 * kPi * (site.day_of_year - 81) / 364.0;
  const double sc = 0.1645 * std::sin(2.0 * b) - 0.1255 * std::cos(b) - 0.025 * std::sin(b);
  const double lz = -15.0 * utc_offset_h;
  const double lm = -longitude_deg;
  const double omega = kPi / 12.0 * ((hour + 0.06667 * (lz - lm) + sc) - 12.0);
  const double w1 = std::clamp(omega - kPi * period_h / 24.0, -s.ws, s.ws);
  const double w2 = std::clamp(omega + kPi * period_h / 24.0, -s.ws, s.ws);
  if (daylight != nullptr) *daylight = omega > -s.ws && omega < s.ws;
  return std::max(0.0, 12.0 * 60.0 / kPi * kSolarConstant * s.dr *
                           ((w2 - w1) * std::sin(s.phi) * std::sin(s.delta) +
                            std::cos(s.phi) * std::cos(s.delta) * (std::sin(w2) - std::sin(w1))));
}

double wind_at_2m(double wind_m_s, double height_m) {
  return wind_m_s * 4.87 / std::log(67.8 * height_m - 5.42);
}

Daily daily(const Site& site, const DailyWeather& w) {
  check_site(site);
  require_range("tmax", w.tmax_c, -50.0, 60.0, "degC", "the daily maximum air temperature");
  require_range("tmin", w.tmin_c, -50.0, 60.0, "degC", "the daily minimum air temperature");
  if (w.tmin_c > w.tmax_c) {
    throw InputError("tmin", num(w.tmin_c) + " is above --tmax " + num(w.tmax_c));
  }
  require_range("rh-max", w.rh_max_pct, 0.0, 100.0, "%", "relative humidity");
  require_range("rh-min", w.rh_min_pct, 0.0, 100.0, "%", "relative humidity");
  if (w.rh_min_pct > w.rh_max_pct) {
    throw InputError("rh-min", num(w.rh_min_pct) + " is above --rh-max " + num(w.rh_max_pct));
  }
  check_wind(w.wind_m_s, w.wind_height_m);
  if (w.rs_mj_m2.has_value() == w.sunshine_h.has_value()) {
    throw InputError("rs", "or --sunshine-hours: give exactly one of the two");
  }

  Daily out;
  Terms& t = out.terms;
  const double tmean = 0.5 * (w.tmax_c + w.tmin_c);  // eq. 9
  t.pressure_kpa = pressure_kpa(site.altitude_m);
  t.gamma_kpa_c = psychrometric_kpa_c(t.pressure_kpa);
  t.delta_kpa_c = slope_kpa_c(tmean);
  const double e_max = saturation_vapour_pressure_kpa(w.tmax_c);
  const double e_min = saturation_vapour_pressure_kpa(w.tmin_c);
  t.es_kpa = 0.5 * (e_max + e_min);                                          // eq. 12
  t.ea_kpa = 0.5 * (e_min * w.rh_max_pct / 100.0 + e_max * w.rh_min_pct / 100.0);  // eq. 17
  t.u2_m_s = wind_at_2m(w.wind_m_s, w.wind_height_m);
  t.ra = extraterrestrial_radiation_daily(site.latitude_deg, site.day_of_year);
  t.daylight_h = daylight_hours(site.latitude_deg, site.day_of_year);
  if (w.sunshine_h) {
    require_finite("sunshine-hours", *w.sunshine_h);
    if (*w.sunshine_h < 0.0 || *w.sunshine_h > t.daylight_h + 1e-9) {
      throw InputError("sunshine-hours",
                       num(*w.sunshine_h) + ": sunshine must be in [0, N] where N = " +
                           num(std::round(t.daylight_h * 100.0) / 100.0) +
                           " h is the day's length at this latitude and day of the year");
    }
    const double n_over_n = t.daylight_h > 0.0 ? *w.sunshine_h / t.daylight_h : 0.0;
    t.rs = (0.25 + 0.50 * n_over_n) * t.ra;  // eq. 35, Angstrom a_s 0.25, b_s 0.50
  } else {
    require_finite("rs", *w.rs_mj_m2);
    if (*w.rs_mj_m2 < 0.0 || *w.rs_mj_m2 > t.ra + 1e-9) {
      throw InputError("rs", num(*w.rs_mj_m2) +
                                 ": solar radiation must be in [0, Ra] where Ra = " +
                                 num(std::round(t.ra * 100.0) / 100.0) +
                                 " MJ/m2/day is the radiation above the atmosphere here today");
    }
    t.rs = *w.rs_mj_m2;
  }
  t.rso = clear_sky(t.ra, site.altitude_m);
  t.rns = (1.0 - kAlbedo) * t.rs;
  const double tk4 = 0.5 * (std::pow(w.tmax_c + kKelvin, 4) + std::pow(w.tmin_c + kKelvin, 4));
  // A polar night has no Rso: take the sky as overcast-free (the factor's upper end).
  const double rs_rso = t.rso > 0.0 ? t.rs / t.rso : 1.0;
  t.rnl = kStefanBoltzmannDay * tk4 * (0.34 - 0.14 * std::sqrt(t.ea_kpa)) * cloud_factor(rs_rso);
  t.rn = t.rns - t.rnl;
  t.g = 0.0;  // eq. 42: negligible for a day
  const double num_rad = 0.408 * t.delta_kpa_c * (t.rn - t.g);
  const double num_aero =
      t.gamma_kpa_c * 900.0 / (tmean + 273.0) * t.u2_m_s * (t.es_kpa - t.ea_kpa);
  const double den = t.delta_kpa_c + t.gamma_kpa_c * (1.0 + 0.34 * t.u2_m_s);
  out.eto_mm_per_day = (num_rad + num_aero) / den;
  return out;
}

Hourly hourly(const Site& site, const HourlyWeather& w) {
  check_site(site);
  require_range("t", w.t_c, -50.0, 60.0, "degC", "the air temperature");
  require_range("rh", w.rh_pct, 0.0, 100.0, "%", "relative humidity");
  check_wind(w.wind_m_s, w.wind_height_m);
  require_range("hour", w.hour, 0.0, 24.0, "h", "the clock time at the period's midpoint");
  require_finite("period", w.period_h);
  if (w.period_h <= 0.0 || w.period_h > 1.0) {
    throw InputError("period", num(w.period_h) + ": the period must be in (0, 1] h");
  }
  require_range("longitude", w.longitude_deg, -180.0, 180.0, "degrees", "longitude (east positive)");
  require_range("utc-offset", w.utc_offset_h, -12.0, 14.0, "h", "the time zone's offset from UTC");
  require_range("night-rs-rso", w.night_rs_rso, 0.3, 1.0, "", "the night's Rs/Rso");
  require_finite("rs", w.rs_mj_m2);

  Hourly out;
  Terms& t = out.terms;
  t.pressure_kpa = pressure_kpa(site.altitude_m);
  t.gamma_kpa_c = psychrometric_kpa_c(t.pressure_kpa);
  t.delta_kpa_c = slope_kpa_c(w.t_c);
  t.es_kpa = saturation_vapour_pressure_kpa(w.t_c);
  t.ea_kpa = t.es_kpa * w.rh_pct / 100.0;  // eq. 54
  t.u2_m_s = wind_at_2m(w.wind_m_s, w.wind_height_m);

  t.ra = extraterrestrial_radiation_period(site, w.hour, w.period_h, w.longitude_deg,
                                          w.utc_offset_h, &t.daylight);
  // A pyranometer at night reads a few W/m2 of noise: 0.01 MJ/m2/h (2.8 W/m2) is let through.
  if (w.rs_mj_m2 < 0.0 || w.rs_mj_m2 > t.ra + 0.01) {
    throw InputError("rs", num(w.rs_mj_m2) + ": solar radiation must be in [0, Ra] where Ra = " +
                               num(std::round(t.ra * 1000.0) / 1000.0) +
                               " MJ/m2 is the radiation above the atmosphere in this period");
  }
  t.rs = w.rs_mj_m2;
  t.rso = clear_sky(t.ra, site.altitude_m);
  t.rns = (1.0 - kAlbedo) * t.rs;
  // With the sun at or below the horizon Rs/Rso means nothing: the night's ratio instead (the
  // same rule near sunrise and sunset, where Rso is a few hundredths of an MJ).
  const double rs_rso = t.rso > 0.05 * w.period_h ? t.rs / t.rso : w.night_rs_rso;
  t.rnl = kStefanBoltzmannDay / 24.0 * w.period_h * std::pow(w.t_c + kKelvin, 4) *
          (0.34 - 0.14 * std::sqrt(t.ea_kpa)) * cloud_factor(rs_rso);
  t.rn = t.rns - t.rnl;
  t.g = (t.daylight ? 0.1 : 0.5) * t.rn;  // eq. 45, 46
  const double num_rad = 0.408 * t.delta_kpa_c * (t.rn - t.g);
  const double num_aero = t.gamma_kpa_c * 37.0 / (w.t_c + 273.0) * w.period_h * t.u2_m_s *
                          (t.es_kpa - t.ea_kpa);
  const double cd = w.asce_standardized ? (t.daylight ? 0.24 : 0.96) : 0.34;
  const double den = t.delta_kpa_c + t.gamma_kpa_c * (1.0 + cd * t.u2_m_s);
  out.eto_mm_per_hour = (num_rad + num_aero) / den;
  return out;
}

}  // namespace iwm::eto
