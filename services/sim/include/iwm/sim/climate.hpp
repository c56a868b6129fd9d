#pragma once
// The simulated greenhouse's climate (docs/world.md, "Climate"): air temperature, humidity,
// solar radiation inside the cover and air speed, with daily and seasonal cycles and seeded
// day-to-day weather; the world's reference evapotranspiration from it; what a climate station
// measures of it (with the station's noise) and what a weather service forecasts of it (with
// errors that grow with the lead time). Deterministic in (seed, time): no state, so the sim node
// and simulate-season see the same weather. Pure: no DDS.
#include <cstdint>
#include <vector>

#include "iwm/common/eto.hpp"

namespace iwm::sim {

struct ClimateParams {
  bool enabled = true;            ///< false: the configured-ETo half-sine weather (WorldParams)
  double latitude_deg = 36.8;     ///< a greenhouse region (Almeria, Spain)
  double longitude_deg = -2.4;    ///< east positive
  double utc_offset_h = 0.0;      ///< the sim's clock is this standard time
  double altitude_m = 20.0;
  int start_day_of_year = 152;    ///< season day 0 (1 June)
  double transmissivity = 0.62;   ///< of the cover and structure to global radiation
  double cloud_mean = 0.25;       ///< mean cloud fraction of a day (0 clear, 1 overcast)
  double cloud_sigma = 0.22;      ///< day-to-day
  double t_mean_c = 22.0;         ///< mean air temperature inside on day 0
  double t_trend_c_per_day = 0.04;  ///< the season warming
  double t_day_sigma_c = 1.5;     ///< day-to-day anomaly of the mean
  double t_amplitude_c = 6.0;     ///< half the day's range on a clear day
  double heating_setpoint_c = 15.0;
  double vent_setpoint_c = 28.0;  ///< above it the vents open and damp the rise
  double rh_mean_pct = 68.0;      ///< at the day's mean temperature
  double rh_day_sigma_pct = 6.0;
  double air_speed_m_s = 0.3;     ///< vents closed
  double air_speed_vent_m_s = 0.5;  ///< added with the vents fully open
  // The station (what the scheduler receives): 1-sigma noise.
  double station_t_sigma_c = 0.2;
  double station_rh_sigma_pct = 2.0;
  double station_rs_sigma_rel = 0.03;
  double station_air_sigma_m_s = 0.05;
  // The forecast: errors at lead 0 and their growth per hour of lead.
  double forecast_t_sigma_c = 0.5, forecast_t_growth_c_per_h = 0.03;
  double forecast_cloud_sigma = 0.08, forecast_cloud_growth_per_h = 0.004;
  double forecast_rh_sigma_pct = 3.0, forecast_rh_growth_pct_per_h = 0.08;
};

/// The climate at one moment.
struct ClimateState {
  double t_s = 0.0;                     ///< simulated time, s since season day 0 00:00
  double air_temperature_c = 0.0;
  double relative_humidity_pct = 0.0;
  double solar_radiation_w_m2 = 0.0;    ///< global radiation inside the cover
  double air_speed_m_s = 0.0;
};

class Climate {
 public:
  /// Throws std::invalid_argument naming a parameter out of range.
  Climate(ClimateParams p, std::uint64_t seed);

  /// The true climate at t_s.
  ClimateState at(double t_s) const;
  /// The world's reference evapotranspiration between t0 and t1, mm: the ASCE-EWRI (2005)
  /// standardized hourly Penman-Monteith form on the true climate at the midpoints of steps of
  /// at most 10 minutes (the scheduler estimates with FAO-56's form on what the station saw).
  double eto_between(double t0_s, double t1_s) const;
  /// The station's sample number `seq` taken at t_s: the truth with the station's noise.
  ClimateState measure(double t_s, std::uint64_t seq) const;
  /// The forecast issued at `issued_s`: `hours` hourly values (the climate at issued + k h,
  /// k = 1..hours) with errors that grow with the lead time and are shared within a day.
  std::vector<ClimateState> forecast(double issued_s, int hours) const;
  /// The forecast as published: `hours` hourly means, each with t_s = the start of its hour
  /// (issued, issued + 1 h, ...) and the value expected half an hour in.
  std::vector<ClimateState> hourly_forecast(double issued_s, int hours) const;
  /// Where and which day of the year it is at t_s.
  eto::Site site(double t_s) const;
  const ClimateParams& params() const { return p_; }

 private:
  double cloud_of_day(long day) const;
  double anomaly_at(double t_s) const;  ///< the mean temperature's anomaly, smooth in time
  ClimateState state(double t_s, double cloud, double t_shift, double rh_shift) const;

  ClimateParams p_;
  std::uint64_t key_;
};

}  // namespace iwm::sim
