// FAO-56 Penman-Monteith against the worked examples of Allen et al. (1998), FAO Irrigation
// and Drainage Paper 56: Example 8 (Ra), 9 (N), 18 (ETo from daily data, Brussels) and 19 (ETo
// from hourly data, N'Diaye, Senegal), with their intermediate values as the paper prints them.
#include <gtest/gtest.h>

#include <cmath>

#include "iwm/common/eto.hpp"

namespace eto = iwm::eto;

namespace {

// FAO-56 Example 18: Brussels (50 deg 48' N, 100 m), 6 July (day 187). Tmax 21.5, Tmin 12.3
// degC, RHmax 84 %, RHmin 63 %, wind 10 km/h at 10 m, 9.25 h of sunshine.
eto::Site brussels() { return {100.0, 50.0 + 48.0 / 60.0, 187}; }
eto::DailyWeather brussels_weather() {
  eto::DailyWeather w;
  w.tmax_c = 21.5;
  w.tmin_c = 12.3;
  w.rh_max_pct = 84.0;
  w.rh_min_pct = 63.0;
  w.sunshine_h = 9.25;
  w.wind_m_s = 10.0 / 3.6;
  w.wind_height_m = 10.0;
  return w;
}

// FAO-56 Example 19: N'Diaye, Senegal (16 deg 13' N, 16 deg 15' W, 8 m), 1 October (day 274);
// the example's time zone centre is Lz = 15 deg W (UTC-1).
eto::Site ndiaye() { return {8.0, 16.0 + 13.0 / 60.0, 274}; }
eto::HourlyWeather ndiaye_hour(double hour, double t, double rh, double wind, double rs) {
  eto::HourlyWeather w;
  w.hour = hour;
  w.t_c = t;
  w.rh_pct = rh;
  w.wind_m_s = wind;
  w.rs_mj_m2 = rs;
  w.longitude_deg = -16.25;
  w.utc_offset_h = -1.0;
  return w;
}

}  // namespace

TEST(Eto, Example8ExtraterrestrialRadiationAndExample9DaylightHours) {
  // 20 deg S on 3 September (day 246): Ra = 32.2 MJ/m2/day, N = 11.7 h.
  EXPECT_NEAR(eto::extraterrestrial_radiation_daily(-20.0, 246), 32.2, 0.05);
  EXPECT_NEAR(eto::daylight_hours(-20.0, 246), 11.7, 0.05);
}

TEST(Eto, Example18DailyBrussels) {
  const auto r = eto::daily(brussels(), brussels_weather());
  const auto& t = r.terms;
  EXPECT_NEAR(t.u2_m_s, 2.078, 0.001);
  EXPECT_NEAR(t.delta_kpa_c, 0.122, 0.0005);
  EXPECT_NEAR(t.gamma_kpa_c, 0.0666, 0.0001);
  EXPECT_NEAR(t.es_kpa, 1.997, 0.001);
  EXPECT_NEAR(t.ea_kpa, 1.409, 0.001);
  EXPECT_NEAR(t.ra, 41.09, 0.01);
  EXPECT_NEAR(t.daylight_h, 16.1, 0.05);
  EXPECT_NEAR(t.rs, 22.07, 0.01);
  EXPECT_NEAR(t.rso, 30.90, 0.01);
  EXPECT_NEAR(t.rns, 17.00, 0.01);
  EXPECT_NEAR(t.rnl, 3.71, 0.01);
  EXPECT_NEAR(t.rn, 13.28, 0.01);
  EXPECT_DOUBLE_EQ(t.g, 0.0);
  EXPECT_NEAR(r.eto_mm_per_day, 3.9, 0.05);  // the paper: 3.9 mm/day
}

TEST(Eto, MeasuredRadiationGivesTheSameAsTheSunshineItCameFrom) {
  auto w = brussels_weather();
  w.sunshine_h.reset();
  w.rs_mj_m2 = 22.07;
  EXPECT_NEAR(eto::daily(brussels(), w).eto_mm_per_day, 3.88, 0.01);
}

TEST(Eto, Example19HourlyDayAndNight) {
  // 14-15 h: 38 degC, 52 %, 3.3 m/s, Rs 2.450 MJ/m2/h -> ETo 0.63 mm/h.
  const auto day = eto::hourly(ndiaye(), ndiaye_hour(14.5, 38.0, 52.0, 3.3, 2.450));
  EXPECT_TRUE(day.terms.daylight);
  EXPECT_NEAR(day.terms.es_kpa, 6.625, 0.001);
  EXPECT_NEAR(day.terms.ea_kpa, 3.445, 0.001);
  EXPECT_NEAR(day.terms.delta_kpa_c, 0.358, 0.0005);
  EXPECT_NEAR(day.terms.gamma_kpa_c, 0.0673, 0.0001);
  EXPECT_NEAR(day.terms.rns, 1.887, 0.001);
  EXPECT_NEAR(day.terms.ra, 3.543, 0.001);
  EXPECT_NEAR(day.terms.rso, 2.658, 0.001);
  EXPECT_NEAR(day.terms.rnl, 0.137, 0.001);
  EXPECT_NEAR(day.terms.rn, 1.749, 0.002);
  EXPECT_NEAR(day.terms.g, 0.175, 0.001);
  EXPECT_NEAR(day.eto_mm_per_hour, 0.63, 0.005);
  // The ASCE-EWRI standardized form (C_d 0.24 by day) evaporates a little more.
  auto asce = ndiaye_hour(14.5, 38.0, 52.0, 3.3, 2.450);
  asce.asce_standardized = true;
  EXPECT_NEAR(eto::hourly(ndiaye(), asce).eto_mm_per_hour, 0.656, 0.005);
  // 02-03 h: 28 degC, 90 %, 1.9 m/s, no sun; Rs/Rso of the evening 0.8 -> ETo 0.0 mm/h.
  const auto night = eto::hourly(ndiaye(), ndiaye_hour(2.5, 28.0, 90.0, 1.9, 0.0));
  EXPECT_FALSE(night.terms.daylight);
  EXPECT_DOUBLE_EQ(night.terms.ra, 0.0);
  EXPECT_NEAR(night.terms.es_kpa, 3.780, 0.001);
  EXPECT_NEAR(night.terms.ea_kpa, 3.402, 0.001);
  EXPECT_NEAR(night.terms.delta_kpa_c, 0.220, 0.0005);
  EXPECT_NEAR(night.terms.rnl, 0.100, 0.001);
  EXPECT_NEAR(night.terms.rn, -0.100, 0.001);
  EXPECT_NEAR(night.terms.g, -0.050, 0.001);
  EXPECT_NEAR(night.eto_mm_per_hour, 0.0, 0.005);
}

TEST(Eto, HoursOfAClearDaySumToAboutTheDailyForm) {
  // A clear day at N'Diaye with a sine of temperature: the 24 hourly values and the daily form
  // agree within FAO-56's expectation for the two time steps (a few per cent to ~10 %).
  const auto site = ndiaye();
  double sum = 0.0, rs_day = 0.0;
  for (int h = 0; h < 24; ++h) {
    const double hour = h + 0.5;
    const double t = 30.0 + 5.0 * std::sin(2.0 * M_PI * (hour - 9.0) / 24.0);
    // The day's vapour pressure stays 60 % of e(30 degC); the relative humidity swings with T.
    const double rh = 60.0 * eto::saturation_vapour_pressure_kpa(30.0) /
                      eto::saturation_vapour_pressure_kpa(t);
    auto probe = ndiaye_hour(hour, t, rh, 2.0, 0.0);
    const double ra = eto::hourly(site, probe).terms.ra;
    probe.rs_mj_m2 = 0.75 * ra;
    rs_day += probe.rs_mj_m2;
    sum += eto::hourly(site, probe).eto_mm_per_hour;
  }
  eto::DailyWeather w;
  w.tmax_c = 35.0;
  w.tmin_c = 25.0;
  w.rh_max_pct = 60.0 * eto::saturation_vapour_pressure_kpa(30.0) /
                 eto::saturation_vapour_pressure_kpa(25.0);
  w.rh_min_pct = 60.0 * eto::saturation_vapour_pressure_kpa(30.0) /
                 eto::saturation_vapour_pressure_kpa(35.0);
  w.rs_mj_m2 = rs_day;
  const double daily = eto::daily(site, w).eto_mm_per_day;
  EXPECT_GT(daily, 3.0);
  EXPECT_NEAR(sum / daily, 1.0, 0.15);
}

TEST(Eto, MoreSunMoreWindAndDrierAirEvaporateMore) {
  auto w = brussels_weather();
  w.sunshine_h.reset();
  double last = -1.0;
  for (double rs = 5.0; rs <= 40.0; rs += 5.0) {
    w.rs_mj_m2 = rs;
    const double e = eto::daily(brussels(), w).eto_mm_per_day;
    EXPECT_GT(e, last) << "rs " << rs;
    last = e;
  }
  w.rs_mj_m2 = 22.0;
  const double base = eto::daily(brussels(), w).eto_mm_per_day;
  w.wind_m_s *= 2.0;
  EXPECT_GT(eto::daily(brussels(), w).eto_mm_per_day, base);
  w = brussels_weather();
  w.rh_min_pct = 30.0;
  EXPECT_GT(eto::daily(brussels(), w).eto_mm_per_day,
            eto::daily(brussels(), brussels_weather()).eto_mm_per_day);
}

TEST(Eto, PolarDayAndNightStayFinite) {
  auto w = brussels_weather();
  w.sunshine_h.reset();
  w.rs_mj_m2 = 0.0;
  const auto night = eto::daily({0.0, 80.0, 355}, w);  // 80 N in December: no sun at all
  EXPECT_DOUBLE_EQ(night.terms.ra, 0.0);
  EXPECT_TRUE(std::isfinite(night.eto_mm_per_day));
  w.rs_mj_m2 = 25.0;
  const auto day = eto::daily({0.0, 80.0, 172}, w);  // midsummer: the sun never sets
  EXPECT_NEAR(day.terms.daylight_h, 24.0, 1e-9);
  EXPECT_TRUE(std::isfinite(day.eto_mm_per_day));
}

namespace {
std::string refusal(const eto::Site& s, const eto::DailyWeather& w) {
  try {
    eto::daily(s, w);
  } catch (const eto::InputError& e) {
    return e.input() + " | " + e.what();
  }
  return "accepted";
}
}  // namespace

TEST(Eto, InputsOutOfPhysicalRangeAreRefusedNamingTheInput) {
  const auto s = brussels();
  auto w = brussels_weather();
  w.tmax_c = 75.0;
  EXPECT_EQ(refusal(s, w).rfind("tmax | --tmax 75:", 0), 0u) << refusal(s, w);
  w = brussels_weather();
  w.tmin_c = 25.0;
  EXPECT_NE(refusal(s, w).find("is above --tmax"), std::string::npos);
  w = brussels_weather();
  w.rh_min_pct = 90.0;
  EXPECT_EQ(refusal(s, w).rfind("rh-min |", 0), 0u);
  w = brussels_weather();
  w.rh_max_pct = 101.0;
  EXPECT_EQ(refusal(s, w).rfind("rh-max |", 0), 0u);
  w = brussels_weather();
  w.sunshine_h = 17.0;  // the day is 16.1 h long
  EXPECT_NE(refusal(s, w).find("N = 16.1"), std::string::npos) << refusal(s, w);
  w = brussels_weather();
  w.rs_mj_m2 = 20.0;  // both given
  EXPECT_NE(refusal(s, w).find("exactly one"), std::string::npos);
  w.sunshine_h.reset();
  w.rs_mj_m2 = 45.0;  // above Ra = 41.09
  EXPECT_NE(refusal(s, w).find("Ra = 41.09"), std::string::npos) << refusal(s, w);
  w.rs_mj_m2 = std::nan("");
  EXPECT_NE(refusal(s, w).find("finite"), std::string::npos);
  w = brussels_weather();
  w.wind_m_s = -1.0;
  EXPECT_EQ(refusal(s, w).rfind("wind |", 0), 0u);
  EXPECT_EQ(refusal({100.0, 90.0, 187}, brussels_weather()).rfind("latitude |", 0), 0u);
  EXPECT_EQ(refusal({100.0, 50.0, 0}, brussels_weather()).rfind("day-of-year |", 0), 0u);
  EXPECT_EQ(refusal({12000.0, 50.0, 187}, brussels_weather()).rfind("altitude |", 0), 0u);
  auto h = ndiaye_hour(2.5, 28.0, 90.0, 1.9, 1.0);  // sun at night
  EXPECT_THROW(eto::hourly(ndiaye(), h), eto::InputError);
  h = ndiaye_hour(14.5, 38.0, 52.0, 3.3, 2.45);
  h.period_h = 2.0;
  EXPECT_THROW(eto::hourly(ndiaye(), h), eto::InputError);
}
