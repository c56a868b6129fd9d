#include "iwm/scheduler/water_balance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace iwm::scheduler {
namespace {

common::ContainerSpec spec() {
  common::ContainerSpec c;
  c.id = "c1";
  c.field_capacity = 0.30;
  c.wilting_point = 0.15;
  c.root_depth_m = 0.15;  // TAW 22.5 mm, RAW 11.25 mm
  c.planted_day = -80;    // mid-season: Kc = Kc_mid
  return c;
}

TEST(CropCurve, FollowsTheFaoStages) {
  CropCurve k;
  EXPECT_DOUBLE_EQ(k.kc(0), k.kc_ini);
  EXPECT_DOUBLE_EQ(k.kc(25 + 35 + 10), k.kc_mid);
  EXPECT_NEAR(k.kc(25 + 17.5), 0.5 * (k.kc_ini + k.kc_mid), 1e-12);
  EXPECT_DOUBLE_EQ(k.kc(500), k.kc_end);
}

TEST(WaterBalance, DepletionGrowsByKcEt0PerDay) {
  WaterBalanceParams p;
  p.eto_mm_per_day = 4.0;
  WaterBalance b(spec(), p, WaterState{0.0, 1.0, 0.0});
  b.predict(86400.0);
  EXPECT_NEAR(b.state().depletion_mm, 1.05 * 4.0, 1e-9);
  // The process noise and the ET scale's doubt over the day's ET.
  EXPECT_NEAR(b.state().variance_mm2,
              1.0 + p.process_noise_mm2_per_day + std::pow(p.et_scale_sigma * 1.05 * 4.0, 2), 1e-9);
  b.predict(1000.0);  // the past: no change
  EXPECT_NEAR(b.state().depletion_mm, 1.05 * 4.0, 1e-9);
}

TEST(CoverKc, DensityCoefficientOfAllenAndPereira2009) {
  CoverKcParams p;
  EXPECT_DOUBLE_EQ(cover_crop_coefficient(p, 0.0, 0.2), p.kc_min);
  EXPECT_DOUBLE_EQ(cover_crop_coefficient(p, 1.0, 0.2), p.kc_full);
  // Sparse: M_L fc limits K_d; denser: fc^(1/(1+h)).
  EXPECT_NEAR(cover_crop_coefficient(p, 0.05, 0.2), p.kc_min + 0.075 * (p.kc_full - p.kc_min), 1e-12);
  const double kd = std::pow(0.6, 1.0 / 1.2);
  EXPECT_NEAR(cover_crop_coefficient(p, 0.6, 0.2), p.kc_min + kd * (p.kc_full - p.kc_min), 1e-12);
  // A taller canopy of the same cover transpires more.
  EXPECT_GT(cover_crop_coefficient(p, 0.6, 0.5), cover_crop_coefficient(p, 0.6, 0.1));
  double last = 0.0;
  for (double fc = 0.0; fc <= 1.0; fc += 0.05) {
    const double kc = cover_crop_coefficient(p, fc, 0.2);
    EXPECT_GE(kc, last);
    last = kc;
  }
  EXPECT_DOUBLE_EQ(cover_crop_coefficient(p, 1.7, 0.2), p.kc_full);  // clamped
}

TEST(WaterBalance, AMeasuredCanopySetsTheKcNearItsTimeAndTheCalendarOtherwise) {
  WaterBalanceParams p;
  p.eto_mm_per_day = 4.0;
  p.learn_et_scale = false;
  WaterBalance b(spec(), p, WaterState{0.0, 1.0, 0.0});
  EXPECT_STREQ(b.kc_source(0.0), "calendar");
  EXPECT_DOUBLE_EQ(b.kc_at(0.0), 1.05);
  EXPECT_FALSE(b.set_canopy(1.2, 0.2, 0.0));
  EXPECT_FALSE(b.set_canopy(0.5, std::nan(""), 0.0));
  EXPECT_FALSE(b.set_canopy(0.5, -0.1, 0.0));
  EXPECT_FALSE(b.canopy().has_value());
  ASSERT_TRUE(b.set_canopy(0.3, 0.15, 0.0, "r1"));
  const double kc = cover_crop_coefficient(p.cover, 0.3, 0.15);
  EXPECT_STREQ(b.kc_source(86400.0), "canopy");
  EXPECT_DOUBLE_EQ(b.kc_at(86400.0), kc);
  EXPECT_STREQ(b.kc_source(11 * 86400.0), "calendar");  // older than max_age_days
  b.predict(86400.0);
  EXPECT_NEAR(b.state().depletion_mm, kc * 4.0, 1e-9);
  // Disabled: the calendar whatever was measured.
  p.cover.enabled = false;
  WaterBalance off(spec(), p, WaterState{0.0, 1.0, 0.0});
  EXPECT_FALSE(off.set_canopy(0.3, 0.15, 0.0));
  EXPECT_STREQ(off.kc_source(0.0), "calendar");
}

TEST(WaterBalance, StressSlowsUseAndNeverExceedsTaw) {
  WaterBalance b(spec(), WaterBalanceParams{}, WaterState{0.0, 1.0, 0.0});
  b.predict(30 * 86400.0);
  EXPECT_GT(b.state().depletion_mm, spec().raw_mm());
  EXPECT_LE(b.state().depletion_mm, spec().taw_mm());
  EXPECT_LT(b.etc_mm_per_day(b.state().time_s), 1.05 * 4.0);
}

TEST(WaterBalance, PosteriorOfAnAssessmentReplacesTheBelief) {
  WaterBalance b(spec(), WaterBalanceParams{}, WaterState{10.0, 25.0, 0.0});
  // 80 % available water of TAW 22.5 mm = 4.5 mm depletion; 2 pp sigma = 0.45 mm.
  b.set_estimate(80.0, 2.0);
  EXPECT_NEAR(b.state().depletion_mm, 4.5, 1e-9);
  EXPECT_NEAR(b.sigma_mm(), 0.45, 1e-9);
  b.set_estimate(120.0, 2.0);  // clipped: never wetter than field capacity
  EXPECT_DOUBLE_EQ(b.state().depletion_mm, 0.0);
}

TEST(WaterBalance, WaterPastFieldCapacityDrainsAndLeavesThePotKnownFull) {
  WaterBalance b(spec(), WaterBalanceParams{}, WaterState{10.0, 4.0, 0.0});
  EXPECT_NEAR(b.refill_litres(0.5), spec().litres_for_mm(10.0 - 0.5 * 2.0), 1e-12);
  EXPECT_NEAR(b.refill_litres(-1.0), spec().litres_for_mm(10.0 + 1.0 * 2.0), 1e-12);
  EXPECT_NEAR(b.irrigate_mm(50.0), 10.0, 1e-9);  // only the depletion is stored
  EXPECT_NEAR(b.state().depletion_mm, 0.0, 1e-9);
  EXPECT_NEAR(b.sigma_mm(), 0.0, 1e-6);  // 20 sigma past the depletion: surely full
  EXPECT_DOUBLE_EQ(b.refill_litres(0.5), 0.0);
  // Short of the depletion the doubt stays; one sigma past it, most of it goes.
  WaterBalance c(spec(), WaterBalanceParams{}, WaterState{10.0, 4.0, 0.0});
  c.irrigate_mm(4.0);
  EXPECT_NEAR(c.state().depletion_mm, 6.0, 0.01);  // 3 sigma from full: hardly clipped
  EXPECT_NEAR(c.sigma_mm(), 2.0, 0.01);
  WaterBalance d(spec(), WaterBalanceParams{}, WaterState{10.0, 4.0, 0.0});
  d.irrigate_mm(12.0);
  EXPECT_GT(d.state().depletion_mm, 0.0);
  EXPECT_LT(d.state().depletion_mm, 0.3);
  EXPECT_LT(d.sigma_mm(), 0.7);
}

TEST(WaterBalance, ForecastOfReachingRaw) {
  WaterBalance b(spec(), WaterBalanceParams{}, WaterState{0.0, 0.0, 0.0});
  const double t = b.time_reaching_raw_s(0.0);
  EXPECT_NEAR(t / 86400.0, spec().raw_mm() / (1.05 * 4.0), 1e-6);
  WaterBalance late(spec(), WaterBalanceParams{}, WaterState{20.0, 0.0, 5.0});
  EXPECT_DOUBLE_EQ(late.time_reaching_raw_s(0.0), 5.0);
}

// A greenhouse that evaporates 40 % more than the configured ET0 says: visit after visit the
// measurements show more water lost than the forecast expected, and the container's ET scale
// learns it (so the forecast, and the prior it makes, stop leaning wet).
TEST(WaterBalance, LearnsTheScaleOfItsOwnEvapotranspiration) {
  WaterBalanceParams p;
  p.eto_mm_per_day = 4.0;
  p.et_scale_sigma = 0.3;  // no climate station: the configured ET0 may be far off
  const auto c = spec();
  const double taw = c.taw_mm();
  WaterBalance b(c, p, WaterState{0.0, 1.0, 0.0});
  b.set_estimate(100.0, 2.0);
  double truth = 0.0;  // depletion, mm
  for (int visit = 1; visit <= 12; ++visit) {
    const double t = visit * 86400.0;
    b.predict(t);
    truth += 1.4 * 1.05 * 4.0;  // a day of the real ET
    const double measured = 100.0 * (1.0 - truth / taw) + (visit % 2 ? 1.5 : -1.5);
    EXPECT_TRUE(b.learn_et_scale(measured, 4.0)) << "visit " << visit;
    b.set_estimate(measured, 4.0);
    if (truth > 0.6 * taw) {  // refill, as the scheduler would
      const double mm = b.state().depletion_mm;
      b.irrigate_mm(mm);
      truth = 0.0;
      b.set_estimate(100.0 - 0.0, 4.0);
    }
  }
  EXPECT_NEAR(b.et_scale().scale, 1.4, 0.1);
  EXPECT_LT(b.et_scale().variance, 0.01);
  // At a bound (clipped) or with too little ET since the last estimate nothing is learned.
  b.set_estimate(50.0, 4.0);
  EXPECT_FALSE(b.learn_et_scale(49.0, 4.0));  // no time has passed
  b.predict(b.state().time_s + 86400.0);
  EXPECT_FALSE(b.learn_et_scale(100.0, 4.0));
  // Disabled: the scale stays 1.
  p.learn_et_scale = false;
  WaterBalance fixed(c, p, WaterState{0.0, 1.0, 0.0});
  fixed.set_estimate(100.0, 2.0);
  fixed.predict(86400.0);
  EXPECT_FALSE(fixed.learn_et_scale(50.0, 4.0));
  EXPECT_DOUBLE_EQ(fixed.et_scale().scale, 1.0);
}

// Samples of q x days with noise of known variance (weight = 1/variance): the regression finds
// q within its own standard error, is used only from min_visits on and then errs wide by one
// standard error, within its floor and ceiling; junk is ignored; the state round-trips.
TEST(ProcessNoiseLearner, RecoversTheProcessNoiseOfSamplesAndErrsWide) {
  ProcessNoiseParams p;
  p.min_visits = 30;
  ProcessNoiseLearner l(p, 3.0);
  EXPECT_DOUBLE_EQ(l.value(), 3.0);
  EXPECT_TRUE(std::isnan(l.estimate()));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> days(0.5, 4.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double q = 0.4;
  for (int i = 0; i < 29; ++i) {
    const double t = days(rng);
    ASSERT_TRUE(l.add(t, q * t + 0.5 * noise(rng), 1.0 / 0.25));
  }
  EXPECT_DOUBLE_EQ(l.value(), 3.0);  // not enough revisits yet
  for (int i = 0; i < 400; ++i) {
    const double t = days(rng);
    ASSERT_TRUE(l.add(t, q * t + 0.5 * noise(rng), 1.0 / 0.25));
  }
  const double se = l.standard_error();
  EXPECT_GT(se, 0.0);
  EXPECT_LT(se, 0.05);
  EXPECT_NEAR(l.estimate(), q, 3.0 * se);
  EXPECT_NEAR(l.value(), l.estimate() + se, 1e-12);
  EXPECT_FALSE(l.add(std::nan(""), 1.0, 1.0));
  EXPECT_FALSE(l.add(1.0, std::nan(""), 1.0));
  EXPECT_FALSE(l.add(0.0, 1.0, 1.0));
  EXPECT_FALSE(l.add(1.0, 1.0, -1.0));
  EXPECT_EQ(l.samples(), 429);
  ProcessNoiseLearner back(p, 3.0);
  back.from_json(l.to_json());
  EXPECT_DOUBLE_EQ(back.value(), l.value());
  EXPECT_EQ(back.samples(), l.samples());
  EXPECT_ANY_THROW(
      back.from_json("{\"sw_tt\": -1, \"sw_ty\": 0, \"sw_yy\": 0, \"n\": 1, \"samples\": 1}"));
  EXPECT_ANY_THROW(back.from_json("not json"));
  // A forecast that misses by nothing: the floor; one that misses by a lot: the ceiling.
  p.min_visits = 2;
  ProcessNoiseLearner quiet(p, 3.0), wild(p, 3.0);
  for (int i = 1; i <= 50; ++i) {
    quiet.add(i % 4 + 1.0, 0.0, 1.0);
    wild.add(i % 4 + 1.0, 100.0 * (i % 4 + 1.0), 1.0);
  }
  EXPECT_DOUBLE_EQ(quiet.value(), p.floor_mm2_per_day);
  EXPECT_DOUBLE_EQ(wild.value(), p.ceiling_mm2_per_day);
  // Switched off: the configured value, whatever was learned.
  p.learn = false;
  ProcessNoiseLearner off(p, 3.0);
  off.from_json(wild.to_json());
  EXPECT_DOUBLE_EQ(off.value(), 3.0);
}

// Between estimates the depletion's variance grows by the process noise it is given and by
// the ET scale's doubt over all the ET since the last estimate (var(scale) E^2, not a sum of
// daily squares: one scale error misses every day's ET the same way).
TEST(WaterBalance, ItsVarianceGrowsByTheProcessNoiseItIsGivenAndTheScalesDoubt) {
  WaterBalanceParams p;
  p.eto_mm_per_day = 4.0;
  const double s2 = p.et_scale_sigma * p.et_scale_sigma;
  const double day_et = 1.05 * 4.0;
  WaterBalance b(spec(), p, WaterState{0.0, 1.0, 0.0});
  b.predict(86400.0);
  EXPECT_NEAR(b.state().variance_mm2, 1.0 + p.process_noise_mm2_per_day + s2 * day_et * day_et,
              1e-9);
  b.set_process_noise(0.2);
  EXPECT_DOUBLE_EQ(b.process_noise(), 0.2);
  b.predict(2 * 86400.0);
  EXPECT_NEAR(b.state().variance_mm2,
              1.0 + p.process_noise_mm2_per_day + 0.2 + s2 * std::pow(2.0 * day_et, 2), 1e-9);
  // A new estimate starts the ET over: the next day adds one day's share again.
  b.set_estimate(90.0, 1.0);  // below RAW for the day to come: Ks = 1
  const double v0 = b.state().variance_mm2;
  b.predict(3 * 86400.0);
  EXPECT_NEAR(b.state().variance_mm2, v0 + 0.2 + s2 * day_et * day_et, 1e-9);
}

}  // namespace
}  // namespace iwm::scheduler
