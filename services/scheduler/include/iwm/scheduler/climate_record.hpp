#pragma once
// What the scheduler knows of the greenhouse's climate: the station's samples (checked, then
// kept for a bounded time) and the latest forecast, turned into reference evapotranspiration
// with FAO-56 Penman-Monteith (hourly form, eq. 53; iwm/common/eto.hpp). The water balance asks
// it for the ETo of any interval: measured where samples cover it, forecast after them, the
// configured mean ETo where neither does (a greenhouse without a station plans as before).
// Pure: no DDS (docs/eto.md, "In the scheduler").
#include <cstddef>
#include <deque>
#include <string>
#include <utility>
#include <vector>

#include "iwm/common/eto.hpp"

namespace iwm::scheduler {

struct ClimateSite {
  bool enabled = true;            ///< false: ignore the climate topics, plan with the constant
  double latitude_deg = 36.8;
  double longitude_deg = -2.4;    ///< east positive
  double utc_offset_h = 0.0;      ///< of the scheduler's clock (the sim clock: season time)
  double altitude_m = 20.0;
  int start_day_of_year = 152;    ///< day of the year of season day 0 (season clock only)
  /// The scheduler's clock is Unix time (scheduler.clock: wall): the day of the year and the
  /// hour come from the calendar (UTC + utc_offset_h), not from start_day_of_year.
  bool epoch_clock = false;
  double max_gap_s = 3600.0;      ///< samples further apart do not bridge the gap
  double keep_days = 14.0;        ///< samples older than this are dropped
  double fallback_eto_mm_per_day = 4.0;  ///< without climate data (scheduler.eto_mm_per_day)
};

/// A measurement (or a forecast hour's mean) of the climate inside.
struct ClimateObs {
  double t_s = 0.0;  ///< scheduler time (season seconds)
  double air_temperature_c = 0.0;
  double relative_humidity_pct = 0.0;
  double solar_radiation_w_m2 = 0.0;
  double air_speed_m_s = 0.0;
};

/// Reference ET over an interval, mm. The water balance's source of ETo.
class EtoSource {
 public:
  virtual ~EtoSource() = default;
  virtual double eto_mm(double t0_s, double t1_s) const = 0;
};

class ClimateRecord : public EtoSource {
 public:
  explicit ClimateRecord(ClimateSite site);

  /// Takes a station sample; returns "" or why it was refused (not finite, out of physical
  /// range, not after the last sample). Drops samples older than keep_days.
  std::string offer(const ClimateObs& o);
  /// Replaces the forecast (hourly means, each the hour starting at its t_s); returns "" or why
  /// it was refused (any hour refused refuses it: a forecast is taken whole or not at all).
  std::string set_forecast(double issued_s, const std::vector<ClimateObs>& hours);

  double eto_mm(double t0_s, double t1_s) const override;
  /// FAO-56 eq. 53 ETo rate of one observation, mm/h (the sun's position from its time).
  double eto_rate_mm_per_h(const ClimateObs& o) const;
  /// Day of the year (1-366) and standard clock hour of a scheduler time.
  std::pair<int, double> day_and_hour(double t_s) const;

  std::size_t samples() const { return samples_.size(); }
  std::size_t forecast_hours() const { return forecast_.size(); }
  double last_sample_s() const { return samples_.empty() ? -1.0 : samples_.back().t_s; }
  /// Where the ETo of an interval came from, for logs and the report: seconds of it measured,
  /// forecast and configured (the constant).
  struct Coverage {
    double measured_s = 0.0, forecast_s = 0.0, configured_s = 0.0;
  };
  Coverage coverage(double t0_s, double t1_s) const;
  /// The ETo of [t0, t1], mm, and where it came from (eto_mm and coverage in one walk).
  double accumulate(double t0_s, double t1_s, Coverage& c) const;
  const ClimateSite& site() const { return site_; }

 private:
  struct Point {
    double t_s;
    double rate;  ///< mm/h
  };
  std::string check(const ClimateObs& o) const;
  /// Integral of the piecewise-linear rate through `pts` over [a, b] where consecutive points
  /// are at most max_gap apart; adds the covered seconds to `covered`.
  double integrate(const std::deque<Point>& pts, double a, double b, double max_gap,
                   double& covered) const;

  ClimateSite site_;
  std::deque<Point> samples_;
  std::deque<Point> forecast_;  ///< hourly means placed at the middle of their hour
  /// The last eto_mm: every container's water balance asks for the same interval in one
  /// step. Cleared by offer and set_forecast (not thread-safe, as the rest of the record).
  struct Memo {
    bool valid = false;
    double t0_s = 0, t1_s = 0, mm = 0;
  };
  mutable Memo memo_;
};

}  // namespace iwm::scheduler
