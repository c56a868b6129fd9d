// The scheduler's climate record: ETo from the station's samples and the forecast, checked input,
// the configured mean where neither covers; and the water balance integrating it.
#include <gtest/gtest.h>

#include <cmath>

#include "iwm/common/eto.hpp"
#include "iwm/scheduler/climate_record.hpp"
#include "iwm/scheduler/water_balance.hpp"

using iwm::scheduler::ClimateObs;
using iwm::scheduler::ClimateRecord;
using iwm::scheduler::ClimateSite;

namespace {
constexpr double kDay = 86400.0;

ClimateObs noon_like(double t) { return {t, 26.0, 55.0, 450.0, 0.4}; }

ClimateSite site() {
  ClimateSite s;
  s.fallback_eto_mm_per_day = 4.0;
  return s;
}
}  // namespace

TEST(ClimateRecord, WithoutDataTheConfiguredMeanSpreadOverTheDay) {
  const ClimateRecord r(site());
  EXPECT_NEAR(r.eto_mm(0.0, kDay), 4.0, 1e-12);
  EXPECT_NEAR(r.eto_mm(3 * 3600.0, 9 * 3600.0), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(r.eto_mm(5.0, 5.0), 0.0);
  EXPECT_NEAR(r.coverage(0.0, kDay).configured_s, kDay, 1e-9);
}

TEST(ClimateRecord, SamplesGiveTheFao56HourlyRateBetweenThem) {
  ClimateRecord r(site());
  const double t0 = 2 * kDay + 11 * 3600.0;
  for (int i = 0; i <= 6; ++i) ASSERT_EQ(r.offer(noon_like(t0 + 600.0 * i)), "");
  // One hour of a steady climate: the FAO-56 eq. 53 rate of it (the sun moves: the rate at
  // each sample's own hour, averaged).
  double expected = 0.0;
  for (int i = 0; i < 6; ++i) {
    expected += 0.5 * (r.eto_rate_mm_per_h(noon_like(t0 + 600.0 * i)) +
                       r.eto_rate_mm_per_h(noon_like(t0 + 600.0 * (i + 1)))) / 6.0;
  }
  EXPECT_NEAR(r.eto_mm(t0, t0 + 3600.0), expected, 1e-9);
  EXPECT_GT(expected, 0.2);  // a sunny greenhouse hour
  EXPECT_LT(expected, 0.8);
  const auto c = r.coverage(t0, t0 + 3600.0);
  EXPECT_NEAR(c.measured_s, 3600.0, 1e-9);
  EXPECT_NEAR(c.configured_s, 0.0, 1e-9);
  // Night samples evaporate (next to) nothing.
  ClimateRecord night(site());
  ASSERT_EQ(night.offer({kDay + 1 * 3600.0, 18.0, 85.0, 0.0, 0.3}), "");
  ASSERT_EQ(night.offer({kDay + 2 * 3600.0, 18.0, 85.0, 0.0, 0.3}), "");
  EXPECT_LT(night.eto_mm(kDay + 3600.0, kDay + 7200.0), 0.02);
}

// Every container's water balance asks for the same interval in a step: the record answers the
// repeat from its last answer, and a new sample or forecast is in the next answer.
TEST(ClimateRecord, ANewSampleOrForecastIsInTheNextAnswerToTheSameQuestion) {
  ClimateRecord r(site());
  const double t0 = 2 * kDay + 11 * 3600.0;
  ASSERT_EQ(r.offer(noon_like(t0)), "");
  ASSERT_EQ(r.offer(noon_like(t0 + 600.0)), "");
  const double a = r.eto_mm(t0, t0 + 1800.0);
  EXPECT_DOUBLE_EQ(r.eto_mm(t0, t0 + 1800.0), a);
  ASSERT_EQ(r.offer({t0 + 1200.0, 30.0, 30.0, 800.0, 1.5}), "");  // hotter, drier, sunnier
  const double b = r.eto_mm(t0, t0 + 1800.0);
  EXPECT_GT(b, a);
  EXPECT_NEAR(b, ClimateRecord(r).eto_mm(t0, t0 + 1800.0), 1e-15);
  std::vector<ClimateObs> hours;
  for (int h = 0; h < 3; ++h) hours.push_back({std::floor(t0 / 3600.0) * 3600.0 + h * 3600.0, 35.0,
                                               20.0, 900.0, 2.0});
  ASSERT_EQ(r.set_forecast(t0, hours), "");
  EXPECT_GT(r.eto_mm(t0, t0 + 1800.0), b);  // the forecast now covers the part after the samples
}

TEST(ClimateRecord, ForecastAfterTheSamplesAndTheConfiguredMeanBeyond) {
  ClimateRecord r(site());
  const double t0 = kDay + 10 * 3600.0;
  ASSERT_EQ(r.offer(noon_like(t0)), "");
  ASSERT_EQ(r.offer(noon_like(t0 + 600.0)), "");
  std::vector<ClimateObs> hours;
  for (int k = 0; k < 3; ++k) hours.push_back({t0 + 3600.0 * k, 20.0, 80.0, 0.0, 0.3});
  ASSERT_EQ(r.set_forecast(t0, hours), "");
  // After the last sample: the forecast's three dark, humid hours (about nothing), then the
  // configured 4 mm/day.
  const double a = t0 + 600.0;
  const double fc_end = t0 + 3 * 3600.0;
  EXPECT_LT(r.eto_mm(a, fc_end), 0.05);
  EXPECT_NEAR(r.eto_mm(fc_end, fc_end + 6 * 3600.0), 1.0, 1e-9);
  const auto c = r.coverage(a, fc_end + 3600.0);
  EXPECT_NEAR(c.forecast_s, fc_end - a, 1e-6);
  EXPECT_NEAR(c.configured_s, 3600.0, 1e-6);
}

TEST(ClimateRecord, AGapLongerThanMaxGapIsNotBridged) {
  ClimateRecord r(site());
  ASSERT_EQ(r.offer({kDay + 12 * 3600.0, 25.0, 50.0, 400.0, 0.4}), "");
  ASSERT_EQ(r.offer({kDay + 15 * 3600.0, 25.0, 50.0, 400.0, 0.4}), "");  // 3 h later
  EXPECT_NEAR(r.eto_mm(kDay + 12 * 3600.0, kDay + 15 * 3600.0), 0.5, 1e-9);  // 3 h of 4/24
}

TEST(ClimateRecord, RefusesWhatCannotBeAndKeepsWhatItHad) {
  ClimateRecord r(site());
  ASSERT_EQ(r.offer(noon_like(kDay)), "");
  EXPECT_NE(r.offer({kDay + 600, std::nan(""), 50, 400, 0.4}).find("air temperature"),
            std::string::npos);
  EXPECT_NE(r.offer({kDay + 600, 25, 120, 400, 0.4}).find("relative humidity"), std::string::npos);
  EXPECT_NE(r.offer({kDay + 600, 25, 50, -3, 0.4}).find("solar radiation"), std::string::npos);
  EXPECT_NE(r.offer({kDay + 600, 25, 50, 400, 99}).find("air speed"), std::string::npos);
  EXPECT_NE(r.offer(noon_like(kDay)).find("not after"), std::string::npos);  // a repeat
  EXPECT_NE(r.offer(noon_like(kDay - 600)).find("not after"), std::string::npos);  // backward
  EXPECT_EQ(r.samples(), 1u);
  std::vector<ClimateObs> hours{noon_like(kDay), noon_like(kDay + 7200.0)};  // a 2 h step
  EXPECT_NE(r.set_forecast(kDay, hours).find("3600 s apart"), std::string::npos);
  hours = {noon_like(kDay), {kDay + 3600.0, 25, 50, 1e9, 0.4}};
  EXPECT_NE(r.set_forecast(kDay, hours).find("hour 1"), std::string::npos);
  EXPECT_EQ(r.forecast_hours(), 0u);
  ClimateSite off = site();
  off.enabled = false;
  ClimateRecord disabled(off);
  EXPECT_NE(disabled.offer(noon_like(kDay)).find("disabled"), std::string::npos);
}

TEST(ClimateRecord, OnAWallClockTheCalendarGivesTheDayAndTheHour) {
  ClimateSite s = site();
  s.epoch_clock = true;
  s.utc_offset_h = 1.0;
  const ClimateRecord r(s);
  // 2026-07-06 10:30 UTC is day 187, 11:30 on a UTC+1 standard clock.
  const double t = 1783333800.0;
  const auto [doy, hour] = r.day_and_hour(t);
  EXPECT_EQ(doy, 187);
  EXPECT_NEAR(hour, 11.5, 1e-9);
  ClimateSite season = site();
  season.start_day_of_year = 152;
  const auto [d2, h2] = ClimateRecord(season).day_and_hour(35.0 * 86400.0 + 6.0 * 3600.0);
  EXPECT_EQ(d2, 187);
  EXPECT_NEAR(h2, 6.0, 1e-9);
}

TEST(ClimateRecord, KeepsABoundedHistory) {
  ClimateSite s = site();
  s.keep_days = 2.0;
  ClimateRecord r(s);
  for (int i = 0; i < 6 * 144; ++i) ASSERT_EQ(r.offer(noon_like(600.0 * i)), "");
  EXPECT_LE(r.samples(), 2u * 144u + 1u);
}

TEST(WaterBalanceWithClimate, IntegratesTheRecordsEtoAndForecastsWithIt) {
  iwm::common::ContainerSpec spec;
  spec.id = "c";
  spec.field_capacity = 0.30;
  spec.wilting_point = 0.15;
  spec.root_depth_m = 0.2;
  spec.depletion_fraction = 0.5;
  spec.planted_day = -61.0;  // mid-season (days 60-100): Kc = kc_mid
  iwm::scheduler::WaterBalanceParams p;
  p.eto_mm_per_day = 4.0;
  iwm::scheduler::WaterBalance b(spec, p, {0.0, 1.0, 0.0});
  ClimateRecord r(site());
  // A day of dark, humid samples: nothing evaporates, where the constant would take 4 mm.
  for (int i = 0; i <= 144; ++i) ASSERT_EQ(r.offer({600.0 * i, 18.0, 90.0, 0.0, 0.3}), "");
  b.set_eto_source(&r);
  b.predict(kDay);
  EXPECT_LT(b.state().depletion_mm, 0.1);
  // Ahead, without a forecast, the configured mean: RAW (15 mm) at Kc 1.05 x 4 mm/day.
  const double raw = spec.raw_mm();
  const double t = b.time_reaching_raw_s(0.0);
  EXPECT_NEAR((t - kDay) / kDay, raw / (1.05 * 4.0), 0.05);
}
