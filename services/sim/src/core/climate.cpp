#include "iwm/sim/climate.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "random.hpp"

namespace iwm::sim {

using detail::mix;
using detail::normal;

namespace {
constexpr double kDay = 86400.0;
constexpr std::uint64_t kDayOffset = 1u << 20;  // day indices as counters, never negative

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("climate: ") + what);
}

std::uint64_t day_counter(long day) { return static_cast<std::uint64_t>(day + kDayOffset); }

/// A standard normal per day, interpolated linearly between the days' noons: weather that
/// changes through the night, not at midnight.
double smooth_daily(std::uint64_t key, double t_s) {
  const double x = t_s / kDay - 0.5;
  const long d = static_cast<long>(std::floor(x));
  const double f = x - static_cast<double>(d);
  return (1.0 - f) * normal(key, day_counter(d)) + f * normal(key, day_counter(d + 1));
}
}  // namespace

Climate::Climate(ClimateParams p, std::uint64_t seed) : p_(p), key_(mix(seed ^ 0xc11a7eULL)) {
  require(std::isfinite(p_.latitude_deg) && std::abs(p_.latitude_deg) < 66.0,
          "latitude_deg must be in (-66, 66) (a greenhouse with a day and a night)");
  require(std::isfinite(p_.longitude_deg) && std::abs(p_.longitude_deg) <= 180.0,
          "longitude_deg must be in [-180, 180]");
  require(std::isfinite(p_.utc_offset_h) && p_.utc_offset_h >= -12.0 && p_.utc_offset_h <= 14.0,
          "utc_offset_h must be in [-12, 14]");
  require(std::isfinite(p_.altitude_m) && p_.altitude_m > -500.0 && p_.altitude_m < 5000.0,
          "altitude_m must be in (-500, 5000)");
  require(p_.start_day_of_year >= 1 && p_.start_day_of_year <= 365,
          "start_day_of_year must be in [1, 365]");
  require(p_.transmissivity > 0.0 && p_.transmissivity <= 1.0, "transmissivity must be in (0, 1]");
  require(p_.cloud_mean >= 0.0 && p_.cloud_mean <= 1.0 && p_.cloud_sigma >= 0.0,
          "cloud_mean must be in [0, 1] and cloud_sigma >= 0");
  require(std::isfinite(p_.t_mean_c) && p_.t_mean_c > -10.0 && p_.t_mean_c < 45.0,
          "t_mean_c must be in (-10, 45)");
  require(p_.heating_setpoint_c < p_.vent_setpoint_c,
          "heating_setpoint_c must be below vent_setpoint_c");
  require(p_.rh_mean_pct > 5.0 && p_.rh_mean_pct < 100.0, "rh_mean_pct must be in (5, 100)");
  require(p_.air_speed_m_s >= 0.0 && p_.air_speed_vent_m_s >= 0.0, "air speeds must be >= 0");
}

eto::Site Climate::site(double t_s) const {
  const long day = static_cast<long>(std::floor(t_s / kDay));
  const long doy = ((p_.start_day_of_year - 1 + day) % 365 + 365) % 365 + 1;
  return {p_.altitude_m, p_.latitude_deg, static_cast<int>(doy)};
}

double Climate::cloud_of_day(long day) const {
  // Persistent weather: each day shares part of the day before's draw.
  const double z = 0.6 * normal(key_ ^ 0xc10dULL, day_counter(day - 1)) +
                   0.8 * normal(key_ ^ 0xc10dULL, day_counter(day));
  return std::clamp(p_.cloud_mean + p_.cloud_sigma * z, 0.0, 1.0);
}

double Climate::anomaly_at(double t_s) const {
  return p_.t_day_sigma_c * smooth_daily(key_ ^ 0x7e3aULL, t_s);
}

ClimateState Climate::state(double t_s, double cloud, double t_shift, double rh_shift) const {
  ClimateState c;
  c.t_s = t_s;
  const double hour = std::fmod(std::fmod(t_s, kDay) + kDay, kDay) / 3600.0;
  const eto::Site s = site(t_s);
  // Global radiation outside from the sun's height now (the extraterrestrial radiation of a
  // 6-minute period around now) and the day's clouds (Angstrom, a_s 0.25, b_s 0.5), then the
  // cover's transmission.
  const double ra_w = eto::extraterrestrial_radiation_period(s, hour, 0.1, p_.longitude_deg,
                                                             p_.utc_offset_h) *
                      1e6 / 360.0;
  c.solar_radiation_w_m2 = p_.transmissivity * ra_w * (0.25 + 0.5 * (1.0 - cloud));
  const double t_mean =
      p_.t_mean_c + p_.t_trend_c_per_day * (t_s / kDay) + anomaly_at(t_s) + t_shift;
  const double amplitude = p_.t_amplitude_c * (0.35 + 0.65 * (1.0 - cloud));
  const double t_free =
      t_mean + amplitude * std::sin(2.0 * std::numbers::pi * (hour - 9.0) / 24.0);
  double t = std::max(p_.heating_setpoint_c, t_free);
  if (t > p_.vent_setpoint_c) t = p_.vent_setpoint_c + 0.4 * (t - p_.vent_setpoint_c);
  c.air_temperature_c = t;
  const double vent_open = std::clamp((t_free - p_.vent_setpoint_c + 2.0) / 6.0, 0.0, 1.0);
  c.air_speed_m_s = p_.air_speed_m_s + p_.air_speed_vent_m_s * vent_open;
  // The day's vapour pressure (the crop and the vents set it), the humidity swings with T.
  const double rh_day = std::clamp(
      p_.rh_mean_pct + rh_shift + p_.rh_day_sigma_pct * smooth_daily(key_ ^ 0x4a1dULL, t_s),
      10.0, 98.0);
  const double ea = rh_day / 100.0 * eto::saturation_vapour_pressure_kpa(t_mean);
  c.relative_humidity_pct =
      std::clamp(100.0 * ea / eto::saturation_vapour_pressure_kpa(t), 5.0, 98.0);
  return c;
}

ClimateState Climate::at(double t_s) const {
  return state(t_s, cloud_of_day(static_cast<long>(std::floor(t_s / kDay))), 0.0, 0.0);
}

double Climate::eto_between(double t0_s, double t1_s) const {
  if (!(t1_s > t0_s)) return 0.0;
  const int steps = static_cast<int>(std::ceil((t1_s - t0_s) / 600.0));
  const double dt = (t1_s - t0_s) / steps;
  double total = 0.0;
  for (int i = 0; i < steps; ++i) {
    const double tm = t0_s + (i + 0.5) * dt;
    const ClimateState c = at(tm);
    eto::HourlyWeather w;
    w.t_c = c.air_temperature_c;
    w.rh_pct = c.relative_humidity_pct;
    w.wind_m_s = c.air_speed_m_s;
    w.hour = std::fmod(tm, kDay) / 3600.0;
    w.period_h = dt / 3600.0;
    w.rs_mj_m2 = c.solar_radiation_w_m2 * dt * 1e-6;
    w.longitude_deg = p_.longitude_deg;
    w.utc_offset_h = p_.utc_offset_h;
    w.asce_standardized = true;
    // A potted crop's soil takes no dew worth counting: ET is never negative.
    total += std::max(0.0, eto::hourly(site(tm), w).eto_mm_per_hour);
  }
  return total;
}

ClimateState Climate::measure(double t_s, std::uint64_t seq) const {
  ClimateState c = at(t_s);
  const std::uint64_t k = key_ ^ 0x57a7ULL;
  c.air_temperature_c += p_.station_t_sigma_c * normal(k, 4 * seq);
  c.relative_humidity_pct = std::clamp(
      c.relative_humidity_pct + p_.station_rh_sigma_pct * normal(k, 4 * seq + 1), 0.0, 100.0);
  c.solar_radiation_w_m2 = std::max(
      0.0, c.solar_radiation_w_m2 * (1.0 + p_.station_rs_sigma_rel * normal(k, 4 * seq + 2)));
  c.air_speed_m_s =
      std::max(0.0, c.air_speed_m_s + p_.station_air_sigma_m_s * normal(k, 4 * seq + 3));
  return c;
}

std::vector<ClimateState> Climate::forecast(double issued_s, int hours) const {
  std::vector<ClimateState> out;
  if (hours <= 0) return out;
  out.reserve(static_cast<std::size_t>(hours));
  const auto issue = static_cast<std::uint64_t>(std::max(0.0, std::floor(issued_s / 60.0)));
  const std::uint64_t k = mix(key_ ^ 0xf0ecULL ^ mix(issue));
  for (int h = 1; h <= hours; ++h) {
    const double t = issued_s + 3600.0 * h;
    const long day = static_cast<long>(std::floor(t / kDay));
    const auto dc = day_counter(day);
    // One error per forecast and target day (a front a day early is wrong all that day).
    const double cloud = std::clamp(
        cloud_of_day(day) +
            (p_.forecast_cloud_sigma + p_.forecast_cloud_growth_per_h * h) * normal(k, 3 * dc),
        0.0, 1.0);
    const double dt = (p_.forecast_t_sigma_c + p_.forecast_t_growth_c_per_h * h) *
                      normal(k, 3 * dc + 1);
    const double drh = (p_.forecast_rh_sigma_pct + p_.forecast_rh_growth_pct_per_h * h) *
                       normal(k, 3 * dc + 2);
    out.push_back(state(t, cloud, dt, drh));
  }
  return out;
}

std::vector<ClimateState> Climate::hourly_forecast(double issued_s, int hours) const {
  auto out = forecast(issued_s - 1800.0, hours);  // values at issued + (k - 0.5) h
  for (auto& c : out) c.t_s -= 1800.0;
  return out;
}

}  // namespace iwm::sim
