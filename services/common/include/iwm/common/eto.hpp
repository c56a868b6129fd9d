#pragma once
// Reference evapotranspiration ETo with the FAO-56 Penman-Monteith equation (Allen, Pereira,
// Raes & Smith 1998, FAO Irrigation and Drainage Paper 56, chapters 2-4): daily (eq. 6) and
// hourly (eq. 53), from air temperature, humidity, solar radiation (or sunshine hours), wind,
// altitude, latitude and the day of the year. Pure functions, no I/O; every input is checked and
// a value outside its physical range is refused naming the input and the reason
// (docs/eto.md).
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace iwm::eto {

/// An input outside its physical range; `input()` is the CLI option's name without dashes
/// ("tmax", "rh-min", ...), what() the whole reason.
class InputError : public std::invalid_argument {
 public:
  InputError(std::string input, const std::string& reason)
      : std::invalid_argument("--" + input + " " + reason), input_(std::move(input)) {}
  const std::string& input() const { return input_; }

 private:
  std::string input_;
};

/// Where and when: the station.
struct Site {
  double altitude_m = 0.0;    ///< above sea level
  double latitude_deg = 0.0;  ///< north positive
  int day_of_year = 1;        ///< 1..366
};

/// One day's weather (FAO-56 chapter 3). Exactly one of rs / sunshine_h.
struct DailyWeather {
  double tmax_c = 0.0, tmin_c = 0.0;          ///< daily maximum and minimum air temperature
  double rh_max_pct = 0.0, rh_min_pct = 0.0;  ///< daily maximum and minimum relative humidity
  std::optional<double> rs_mj_m2;             ///< measured solar radiation, MJ/m2/day
  std::optional<double> sunshine_h;           ///< actual duration of sunshine n, h (eq. 35)
  double wind_m_s = 2.0;                      ///< mean wind speed at wind_height_m
  double wind_height_m = 2.0;                 ///< converted to 2 m with eq. 47
};

/// One hour's (or shorter period's) weather, FAO-56 eq. 53.
struct HourlyWeather {
  double t_c = 0.0;               ///< mean air temperature of the period
  double rh_pct = 0.0;            ///< mean relative humidity of the period
  double rs_mj_m2 = 0.0;          ///< solar radiation of the period, MJ/m2 per period
  double wind_m_s = 2.0;          ///< at wind_height_m
  double wind_height_m = 2.0;
  double hour = 12.0;             ///< standard clock time at the midpoint of the period, h
  double period_h = 1.0;          ///< length of the period (eq. 28's t1), 0 < t1 <= 1 h
  double longitude_deg = 0.0;     ///< east positive
  double utc_offset_h = 0.0;      ///< of the standard clock time (the time zone's centre, eq. 32)
  double night_rs_rso = 0.8;      ///< Rs/Rso taken at night (FAO-56: that of 2-3 h before sunset)
  /// false: FAO-56 eq. 53 (C_d 0.34 at every hour); true: the ASCE-EWRI (2005) standardized
  /// short reference (C_d 0.24 by day, 0.96 at night).
  bool asce_standardized = false;
};

/// Every intermediate of the computation, in FAO-56's names and units (MJ/m2 per period for
/// radiation, kPa, kPa/degC).
struct Terms {
  double pressure_kpa = 0.0;     ///< P, eq. 7
  double gamma_kpa_c = 0.0;      ///< psychrometric constant, eq. 8
  double delta_kpa_c = 0.0;      ///< slope of the saturation vapour pressure curve, eq. 13
  double es_kpa = 0.0;           ///< saturation vapour pressure, eq. 12 (daily) / eq. 11
  double ea_kpa = 0.0;           ///< actual vapour pressure, eq. 17 (daily) / eq. 54
  double u2_m_s = 0.0;           ///< wind at 2 m, eq. 47
  double ra = 0.0;               ///< extraterrestrial radiation, eq. 21 / eq. 28
  double daylight_h = 0.0;       ///< N, eq. 34 (daily only)
  double rs = 0.0;               ///< solar radiation (measured, or eq. 35 from sunshine)
  double rso = 0.0;              ///< clear-sky solar radiation, eq. 37
  double rns = 0.0;              ///< net shortwave, eq. 38 (albedo 0.23)
  double rnl = 0.0;              ///< net longwave, eq. 39
  double rn = 0.0;               ///< net radiation, eq. 40
  double g = 0.0;                ///< soil heat flux (0 for a day, eq. 42; 0.1 / 0.5 Rn hourly)
  bool daylight = true;          ///< hourly: the sun above the horizon at the midpoint
};

struct Daily {
  double eto_mm_per_day = 0.0;
  Terms terms;
};
struct Hourly {
  double eto_mm_per_hour = 0.0;  ///< for the period (mm per period_h)
  Terms terms;
};

/// FAO-56 eq. 6. Throws InputError.
Daily daily(const Site& site, const DailyWeather& w);
/// FAO-56 eq. 53 (Cn 37, Cd 0.34, G = 0.1 Rn by day, 0.5 Rn at night). Throws InputError.
Hourly hourly(const Site& site, const HourlyWeather& w);

/// Extraterrestrial radiation of a period of `period_h` hours centred on standard clock time
/// `hour`, MJ/m2 (eq. 28-33); `daylight` (optional) says whether the sun is above the horizon
/// at the midpoint. No input checks (the callers check).
double extraterrestrial_radiation_period(const Site& site, double hour, double period_h,
                                         double longitude_deg, double utc_offset_h,
                                         bool* daylight = nullptr);

/// Saturation vapour pressure at t_c, kPa (eq. 11).
double saturation_vapour_pressure_kpa(double t_c);
/// Extraterrestrial radiation of a day, MJ/m2/day (eq. 21), and the daylight hours N (eq. 34).
double extraterrestrial_radiation_daily(double latitude_deg, int day_of_year);
double daylight_hours(double latitude_deg, int day_of_year);
/// Wind speed at 2 m from wind_m_s measured at height_m over grass (eq. 47).
double wind_at_2m(double wind_m_s, double height_m);

}  // namespace iwm::eto
