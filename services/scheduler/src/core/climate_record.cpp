#include "iwm/scheduler/climate_record.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <sstream>

namespace iwm::scheduler {

namespace {
constexpr double kDay = 86400.0;
constexpr double kHour = 3600.0;

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

ClimateRecord::ClimateRecord(ClimateSite site) : site_(site) {}

std::string ClimateRecord::check(const ClimateObs& o) const {
  const auto bad = [](double v, double lo, double hi) { return !std::isfinite(v) || v < lo || v > hi; };
  if (!std::isfinite(o.t_s) || o.t_s < 0.0) return "time " + num(o.t_s) + " is not a season time";
  if (bad(o.air_temperature_c, -30.0, 60.0)) {
    return "air temperature " + num(o.air_temperature_c) + " degC outside [-30, 60]";
  }
  if (bad(o.relative_humidity_pct, 0.0, 100.0)) {
    return "relative humidity " + num(o.relative_humidity_pct) + " % outside [0, 100]";
  }
  if (bad(o.solar_radiation_w_m2, 0.0, 1400.0)) {
    return "solar radiation " + num(o.solar_radiation_w_m2) + " W/m2 outside [0, 1400]";
  }
  if (bad(o.air_speed_m_s, 0.0, 20.0)) return "air speed " + num(o.air_speed_m_s) + " m/s outside [0, 20]";
  return "";
}

std::pair<int, double> ClimateRecord::day_and_hour(double t_s) const {
  if (site_.epoch_clock) {
    // Unix time: the calendar's day of the year and the hour of the standard clock.
    const double local = t_s + site_.utc_offset_h * kHour;
    const auto secs = static_cast<std::time_t>(std::floor(local));
    std::tm tm{};
    gmtime_r(&secs, &tm);
    const double hour = tm.tm_hour + tm.tm_min / 60.0 + (tm.tm_sec + (local - std::floor(local))) / kHour;
    return {tm.tm_yday + 1, hour};
  }
  const long day = static_cast<long>(std::floor(t_s / kDay));
  const long doy = ((site_.start_day_of_year - 1 + day) % 365 + 365) % 365 + 1;
  return {static_cast<int>(doy), std::fmod(std::fmod(t_s, kDay) + kDay, kDay) / kHour};
}

double ClimateRecord::eto_rate_mm_per_h(const ClimateObs& o) const {
  const auto [doy, hour] = day_and_hour(o.t_s);
  const eto::Site s{site_.altitude_m, site_.latitude_deg, doy};
  eto::HourlyWeather w;
  w.t_c = o.air_temperature_c;
  w.rh_pct = o.relative_humidity_pct;
  w.wind_m_s = o.air_speed_m_s;
  w.hour = hour;
  w.period_h = 1.0;
  w.longitude_deg = site_.longitude_deg;
  w.utc_offset_h = site_.utc_offset_h;
  // The sample's irradiance held for the hour around it, never above what the sky can give
  // (a pyranometer's reading at dawn against the hour's extraterrestrial mean).
  const double ra = eto::extraterrestrial_radiation_period(s, w.hour, 1.0, w.longitude_deg,
                                                           w.utc_offset_h);
  w.rs_mj_m2 = std::min(o.solar_radiation_w_m2 * kHour * 1e-6, ra);
  // FAO-56 eq. 53; a negative hour (dew at night) counts as none for a potted crop.
  return std::max(0.0, eto::hourly(s, w).eto_mm_per_hour);
}

std::string ClimateRecord::offer(const ClimateObs& o) {
  if (!site_.enabled) return "climate disabled (scheduler.climate.enabled: false)";
  if (auto why = check(o); !why.empty()) return why;
  if (!samples_.empty() && !(o.t_s > samples_.back().t_s)) {
    return "sample at " + num(o.t_s) + " s is not after the last one (" +
           num(samples_.back().t_s) + " s)";
  }
  double rate = 0.0;
  try {
    rate = eto_rate_mm_per_h(o);
  } catch (const eto::InputError& e) {
    return std::string("ETo: ") + e.what();
  }
  samples_.push_back({o.t_s, rate});
  memo_.valid = false;
  while (!samples_.empty() && samples_.front().t_s < o.t_s - site_.keep_days * kDay) {
    samples_.pop_front();
  }
  return "";
}

std::string ClimateRecord::set_forecast(double issued_s, const std::vector<ClimateObs>& hours) {
  if (!site_.enabled) return "climate disabled (scheduler.climate.enabled: false)";
  if (!std::isfinite(issued_s) || issued_s < 0.0) return "issue time " + num(issued_s) + " invalid";
  std::deque<Point> pts;
  double last = -1.0;
  for (std::size_t i = 0; i < hours.size(); ++i) {
    const auto& h = hours[i];
    if (auto why = check(h); !why.empty()) return "hour " + std::to_string(i) + ": " + why;
    if (last >= 0.0 && std::abs(h.t_s - last - kHour) > 60.0) {
      return "hour " + std::to_string(i) + " starts " + num(h.t_s - last) +
             " s after the one before (forecast hours are 3600 s apart)";
    }
    if (h.t_s + kHour < issued_s - kHour) {
      return "hour " + std::to_string(i) + " ends before the forecast was issued";
    }
    last = h.t_s;
    ClimateObs mid = h;
    mid.t_s = h.t_s + 0.5 * kHour;
    try {
      pts.push_back({mid.t_s, eto_rate_mm_per_h(mid)});
    } catch (const eto::InputError& e) {
      return "hour " + std::to_string(i) + ": ETo: " + e.what();
    }
  }
  forecast_ = std::move(pts);
  memo_.valid = false;
  return "";
}

double ClimateRecord::integrate(const std::deque<Point>& pts, double a, double b, double max_gap,
                                double& covered) const {
  // Segments between consecutive points within max_gap; the rate is linear along each.
  double total = 0.0;
  if (pts.size() < 2 || !(b > a)) return 0.0;
  auto it = std::upper_bound(pts.begin(), pts.end(), a,
                             [](double t, const Point& p) { return t < p.t_s; });
  if (it != pts.begin()) --it;
  for (; it + 1 != pts.end() && it->t_s < b; ++it) {
    const Point& p = *it;
    const Point& q = *(it + 1);
    if (q.t_s - p.t_s > max_gap) continue;
    const double lo = std::max(a, p.t_s), hi = std::min(b, q.t_s);
    if (!(hi > lo)) continue;
    const auto rate = [&](double t) {
      return p.rate + (q.rate - p.rate) * (t - p.t_s) / (q.t_s - p.t_s);
    };
    total += 0.5 * (rate(lo) + rate(hi)) * (hi - lo) / kHour;  // exact for a linear rate
    covered += hi - lo;
  }
  return total;
}

double ClimateRecord::eto_mm(double t0_s, double t1_s) const {
  if (memo_.valid && memo_.t0_s == t0_s && memo_.t1_s == t1_s) return memo_.mm;
  Coverage unused;
  const double mm = accumulate(t0_s, t1_s, unused);
  memo_ = {true, t0_s, t1_s, mm};
  return mm;
}

ClimateRecord::Coverage ClimateRecord::coverage(double t0_s, double t1_s) const {
  Coverage c;
  accumulate(t0_s, t1_s, c);
  return c;
}

double ClimateRecord::accumulate(double t0_s, double t1_s, Coverage& c) const {
  c = Coverage{};
  if (!(t1_s > t0_s)) return 0.0;
  const double configured = site_.fallback_eto_mm_per_day / kDay;  // mm/s
  double total = 0.0;
  // Measured where samples cover; the forecast where it covers after the last sample; the rest
  // (gaps between samples included) at the configured mean.
  const double meas_end = samples_.empty() ? t0_s : std::min(t1_s, samples_.back().t_s);
  if (meas_end > t0_s) total += integrate(samples_, t0_s, meas_end, site_.max_gap_s, c.measured_s);
  const double after0 = std::max(t0_s, meas_end);
  if (!forecast_.empty() && t1_s > after0) {
    // The forecast's hours run from half an hour before its first midpoint to half an hour
    // after its last: held flat in those halves.
    const double f0 = forecast_.front().t_s - 0.5 * kHour;
    const double f1 = forecast_.back().t_s + 0.5 * kHour;
    const double a = std::max(after0, f0), b = std::min(t1_s, f1);
    if (b > a) {
      const double lead_in = std::max(0.0, std::min(b, forecast_.front().t_s) - a);
      const double lead_out = std::max(0.0, b - std::max(a, forecast_.back().t_s));
      total += forecast_.front().rate * lead_in / kHour + forecast_.back().rate * lead_out / kHour;
      c.forecast_s += lead_in + lead_out;
      total += integrate(forecast_, std::max(a, forecast_.front().t_s),
                         std::min(b, forecast_.back().t_s), 2.0 * kHour, c.forecast_s);
    }
  }
  c.configured_s = std::max(0.0, (t1_s - t0_s) - c.measured_s - c.forecast_s);
  return total + configured * c.configured_s;
}

}  // namespace iwm::scheduler
