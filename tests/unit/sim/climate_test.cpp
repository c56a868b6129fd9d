// The simulated greenhouse climate: its cycles, its ET, its station and its forecast.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <vector>

#include "iwm/sim/climate.hpp"

using iwm::sim::Climate;
using iwm::sim::ClimateParams;

namespace {
constexpr double kDay = 86400.0;
}

TEST(Climate, DailyCyclesWithinTheGreenhouseControl) {
  const Climate c(ClimateParams{}, 7);
  for (int d = 0; d < 20; ++d) {
    double rs_midnight = c.at(d * kDay + 0.5 * 3600).solar_radiation_w_m2;
    EXPECT_DOUBLE_EQ(rs_midnight, 0.0) << "day " << d;
    const auto noon = c.at(d * kDay + 13.0 * 3600);  // solar noon near 12:10 UTC at -2.4 deg
    EXPECT_GT(noon.solar_radiation_w_m2, 150.0);
    EXPECT_LT(noon.solar_radiation_w_m2, 1000.0);
    const auto dawn = c.at(d * kDay + 5.0 * 3600);
    EXPECT_LT(dawn.air_temperature_c, c.at(d * kDay + 15.0 * 3600).air_temperature_c);
    for (int h = 0; h < 24; ++h) {
      const auto s = c.at(d * kDay + h * 3600.0);
      EXPECT_GE(s.air_temperature_c, ClimateParams{}.heating_setpoint_c - 1e-9);
      EXPECT_GT(s.relative_humidity_pct, 5.0);
      EXPECT_LE(s.relative_humidity_pct, 98.0);
      EXPECT_GE(s.air_speed_m_s, 0.3 - 1e-9);
    }
  }
}

TEST(Climate, ReferenceEtOfAMediterraneanGreenhouseSummer) {
  // Inside a plastic greenhouse in Almeria in summer, measured ETo is about 3-5 mm/day
  // (radiation-driven; FAO-56 ch. 9 and greenhouse lysimeter studies); the world's should be in
  // that range on average and vary from day to day with the clouds.
  const Climate c(ClimateParams{}, 11);
  std::vector<double> days;
  for (int d = 0; d < 40; ++d) days.push_back(c.eto_between(d * kDay, (d + 1) * kDay));
  const double mean = std::accumulate(days.begin(), days.end(), 0.0) / days.size();
  double var = 0;
  for (double e : days) var += (e - mean) * (e - mean);
  const double sd = std::sqrt(var / days.size());
  EXPECT_GT(mean, 3.0);
  EXPECT_LT(mean, 5.0);
  EXPECT_GT(sd / mean, 0.05);
  EXPECT_LT(sd / mean, 0.4);
  // Integrated over any split, the same water (10-minute steps).
  const double whole = c.eto_between(0.0, 2 * kDay);
  const double parts = c.eto_between(0.0, 0.7 * kDay) + c.eto_between(0.7 * kDay, 2 * kDay);
  EXPECT_NEAR(parts, whole, 0.005 * whole);
  // Almost all of it by day.
  EXPECT_LT(c.eto_between(0.0, 6.0 * 3600) + c.eto_between(20.0 * 3600, kDay), 0.1 * days[0]);
}

TEST(Climate, DeterministicInSeedAndTime) {
  const Climate a(ClimateParams{}, 3), b(ClimateParams{}, 3), other(ClimateParams{}, 4);
  EXPECT_DOUBLE_EQ(a.at(123456.0).air_temperature_c, b.at(123456.0).air_temperature_c);
  EXPECT_DOUBLE_EQ(a.eto_between(0, kDay), b.eto_between(0, kDay));
  EXPECT_NE(a.eto_between(0, 5 * kDay), other.eto_between(0, 5 * kDay));
}

TEST(Climate, StationNoiseIsSmallAndUnbiased) {
  const Climate c(ClimateParams{}, 5);
  double sum = 0, sum2 = 0;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    const double t = 3 * kDay + i * 600.0;
    const double e = c.measure(t, i).air_temperature_c - c.at(t).air_temperature_c;
    sum += e;
    sum2 += e * e;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.03);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.2, 0.03);
}

TEST(Climate, ForecastErrorsGrowWithTheLeadTime) {
  const Climate c(ClimateParams{}, 9);
  double early = 0, late = 0;
  int n = 0;
  for (int issue = 0; issue < 60; ++issue) {
    const double t0 = issue * 3 * 3600.0;
    const auto f = c.forecast(t0, 48);
    ASSERT_EQ(f.size(), 48u);
    EXPECT_DOUBLE_EQ(f[0].t_s, t0 + 3600.0);
    for (int k : {0, 1, 2}) {
      early += std::pow(f[k].air_temperature_c - c.at(f[k].t_s).air_temperature_c, 2);
    }
    for (int k : {45, 46, 47}) {
      late += std::pow(f[k].air_temperature_c - c.at(f[k].t_s).air_temperature_c, 2);
    }
    ++n;
  }
  EXPECT_GT(late, 2.0 * early);
  EXPECT_LT(std::sqrt(late / (3 * n)), 3.0);
}

TEST(Climate, RefusesAnImpossibleSite) {
  ClimateParams p;
  p.latitude_deg = 80.0;
  EXPECT_THROW(Climate(p, 1), std::invalid_argument);
  p = ClimateParams{};
  p.heating_setpoint_c = 30.0;
  EXPECT_THROW(Climate(p, 1), std::invalid_argument);
}
