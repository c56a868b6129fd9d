#pragma once
// The climate topics' samples as the scheduler core takes them (ClimateRecord checks every
// value: this only moves fields). Header-only so that the libFuzzer harness
// (tests/fuzz/project/climate_fuzz.cpp) converts exactly as the scheduler node does.
#include <vector>

#include "greenhouse.h"
#include "iwm/scheduler/climate_record.hpp"

namespace iwm::scheduler {

inline double climate_seconds(const msg::Time& t) {
  return static_cast<double>(t.sec()) + static_cast<double>(t.nanosec()) * 1e-9;
}

inline ClimateObs climate_obs_from(const msg::ClimateSample& c) {
  return {climate_seconds(c.header().stamp()), c.air_temperature_c(), c.relative_humidity_pct(),
          c.solar_radiation_w_m2(), c.air_speed_m_s()};
}

inline std::vector<ClimateObs> forecast_hours_from(const msg::ClimateForecast& f) {
  std::vector<ClimateObs> hours;
  hours.reserve(f.hours().size());
  for (const auto& h : f.hours()) {
    hours.push_back({climate_seconds(h.start()), h.air_temperature_c(), h.relative_humidity_pct(),
                     h.solar_radiation_w_m2(), h.air_speed_m_s()});
  }
  return hours;
}

}  // namespace iwm::scheduler
