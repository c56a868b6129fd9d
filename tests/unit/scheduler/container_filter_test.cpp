// The joint filter of a container's water and its sensors' persistent biases.
#include "iwm/scheduler/container_filter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace iwm::scheduler {
namespace {

FilterObservation obs(double v, double sigma, double container_sigma) {
  return {true, v, sigma, container_sigma};
}

TEST(ContainerFilter, AVisitMovesTheWaterAndTheBiasesByTheirShares) {
  ContainerFilter f;
  f.reset(50.0, 20.0, {6.0, 8.0, 10.0});
  const FilterParams p;
  const auto u = f.update({obs(70.0, 7.0, 6.0), obs(66.0, 9.0, 8.0), obs(72.0, 11.0, 10.0)}, p);
  EXPECT_EQ(u.dof, 3);
  EXPECT_TRUE(u.used[0] && u.used[1] && u.used[2]);
  EXPECT_GT(f.aw_pct(), 60.0);
  EXPECT_LT(f.aw_pct(), 72.0);
  EXPECT_LT(f.sigma_pct(), 20.0);
  // The persistent part of each sensor's error is not known after one visit: the water's sigma
  // cannot fall below what the biases leave.
  EXPECT_GT(f.sigma_pct(), 3.0);
  EXPECT_TRUE(u.measured_valid);
}

TEST(ContainerFilter, ARefillPastFieldCapacityLeavesTheWaterKnown) {
  ContainerFilter f;
  f.reset(40.0, 10.0, {6.0, 8.0, 10.0});
  const FilterParams p;
  f.update({obs(45.0, 7.0, 6.0), obs(38.0, 9.0, 8.0), obs(41.0, 11.0, 10.0)}, p);
  const double cov_before = f.covariance()(0, 1);
  f.irrigate(60.0 + 3.0 * f.sigma_pct());  // three sigma past field capacity
  EXPECT_NEAR(f.aw_pct(), 100.0, 0.1);
  EXPECT_LT(f.sigma_pct(), 0.5);
  EXPECT_LT(std::abs(f.covariance()(0, 1)), std::abs(cov_before) * 0.05 + 1e-9);
  // Short of field capacity nothing is clipped: the doubt stays.
  ContainerFilter g;
  g.reset(40.0, 5.0, {6.0, 8.0, 10.0});
  g.irrigate(20.0);
  EXPECT_NEAR(g.aw_pct(), 60.0, 1e-6);
  EXPECT_NEAR(g.sigma_pct(), 5.0, 1e-3);
}

// A probe that reads 12 pp wet in this container, visit after visit: refills to field capacity
// and a known ET pin the water down, and the filter learns the probe's bias instead of
// believing it.
TEST(ContainerFilter, LearnsAPersistentProbeBiasAgainstTheWaterBalance) {
  ContainerFilter f;
  f.reset(60.0, 15.0, {6.0, 8.0, 10.0});
  const FilterParams p;
  std::mt19937 rng(4);
  std::normal_distribution<double> n(0.0, 1.0);
  double truth = 60.0;
  for (int visit = 0; visit < 12; ++visit) {
    const double probe = truth + 12.0 + 4.0 * n(rng);
    const double feel = truth - 3.0 + 5.0 * n(rng);
    const double appearance = truth + 2.0 + 6.0 * n(rng);
    f.update({obs(probe, 7.5, 6.0), obs(feel, 9.0, 8.0), obs(appearance, 11.0, 10.0)}, p);
    f.irrigate(120.0 - truth);  // refill well past field capacity
    truth = 100.0;
    const double et = 30.0;  // a day of ET, known to 2 pp
    truth -= et;
    f.predict(-et, 4.0, 1.0, p);
  }
  EXPECT_NEAR(f.bias_pct(kFilterProbe), 12.0, 4.0);
  EXPECT_NEAR(f.aw_pct(), truth, 4.0);
}

TEST(ContainerFilter, LeavesOutAModalityFarFromTheState) {
  ContainerFilter f;
  f.reset(70.0, 3.0, {3.0, 3.0, 3.0});
  const auto u = f.update({obs(71.0, 4.0, 3.0), obs(5.0, 4.0, 3.0), obs(69.0, 4.0, 3.0)}, {});
  EXPECT_FALSE(u.used[kFilterFeel]);
  EXPECT_NE(u.note[kFilterFeel].find("inconsistent"), std::string::npos);
  EXPECT_EQ(u.dof, 2);
  EXPECT_NEAR(f.aw_pct(), 70.0, 2.0);
}

// The published sigma is honest when the sensors' errors are persistent: over many containers
// whose biases are drawn from the prior the filter assumes, |error| <= 2 sigma on about 95 % of
// the visits (a fusion that treats each visit as independent is right far less often).
TEST(ContainerFilter, SigmaIsHonestUnderPersistentBiases) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  const std::array<double, 3> c{6.0, 8.0, 10.0}, r{4.0, 5.0, 6.0};
  const FilterParams p;
  int inside = 0, total = 0;
  for (int k = 0; k < 400; ++k) {
    ContainerFilter f;
    f.reset(60.0, 20.0, c);
    std::array<double, 3> b{};
    for (int m = 0; m < 3; ++m) b[static_cast<std::size_t>(m)] = c[static_cast<std::size_t>(m)] * n(rng);
    double truth = 60.0 + 20.0 * n(rng);
    for (int visit = 0; visit < 6; ++visit) {
      std::array<FilterObservation, 3> o;
      for (std::size_t m = 0; m < 3; ++m) {
        o[m] = obs(truth + b[m] + r[m] * n(rng), std::hypot(c[m], r[m]), c[m]);
      }
      f.update(o, p);
      inside += std::abs(f.aw_pct() - truth) <= 2.0 * f.sigma_pct();
      ++total;
      const double et = 10.0 + 2.0 * n(rng);
      truth -= et;
      f.predict(-10.0, 4.0, 1.0, p);
    }
  }
  const double share = static_cast<double>(inside) / total;
  EXPECT_GT(share, 0.92);
  EXPECT_LT(share, 0.985);
}

TEST(ContainerFilter, StateRoundTripsAndRejectsGarbage) {
  ContainerFilter f;
  f.reset(42.0, 7.0, {6.0, 8.0, 10.0});
  f.update({obs(50.0, 7.0, 6.0), FilterObservation{}, obs(45.0, 11.0, 10.0)}, {});
  f.synced_depletion_mm = 12.5;
  f.synced_time_s = 3600.0;
  const ContainerFilter g = ContainerFilter::from_json(f.to_json());
  EXPECT_TRUE(g.initialised());
  EXPECT_DOUBLE_EQ(g.aw_pct(), f.aw_pct());
  EXPECT_TRUE(g.covariance().isApprox(f.covariance()));
  EXPECT_DOUBLE_EQ(g.synced_depletion_mm, 12.5);
  EXPECT_DOUBLE_EQ(g.synced_time_s, 3600.0);
  EXPECT_THROW(ContainerFilter::from_json("{}"), std::invalid_argument);
  EXPECT_THROW(ContainerFilter::from_json("not json"), std::invalid_argument);
  EXPECT_THROW(ContainerFilter::from_json(R"({"x":[1,2,3],"P":[]})"), std::invalid_argument);
}

// Every sensor reads 30 pp dry in this greenhouse (a world the calibration never saw): the
// water balance alone learns that slowly. The drain gauge says by how much each refill
// overflowed, which measures the water before it, and with it the sensors' biases, at once.
TEST(ContainerFilter, DrainageMeasuresTheWaterBeforeTheRefillAndTheBiases) {
  const FilterParams p;
  auto run = [&](bool gauge) {
    ContainerFilter f;
    f.reset(50.0, 20.0, {26.0, 26.0, 26.0});
    double truth = 55.0;
    for (int visit = 0; visit < 3; ++visit) {
      f.update({obs(truth - 30.0, 7.0, 6.0), obs(truth - 30.0, 9.0, 8.0), obs(truth - 30.0, 11.0, 10.0)}, p);
      const double add = 100.0 - f.aw_pct() + f.sigma_pct();  // one sigma past field capacity
      const double drained = std::max(0.0, truth + add - 100.0);
      f.irrigate(add, p.refill_sigma_scale);
      EXPECT_TRUE(f.awaiting_drainage());
      if (gauge) {
        EXPECT_TRUE(f.observe_drainage(drained, 1.0, 0.5).applied);
        EXPECT_FALSE(f.awaiting_drainage());
        EXPECT_FALSE(f.observe_drainage(drained, 1.0, 0.5).applied);  // once per irrigation
      }
      truth = std::min(100.0, truth + add);
      f.predict(-40.0, 4.0, 1.0, p);
      truth -= 40.0;
    }
    return f;
  };
  const ContainerFilter with = run(true), without = run(false);
  for (int m = 0; m < 3; ++m) {
    EXPECT_NEAR(with.bias_pct(m), -30.0, 3.0) << filter_modality_name(m);
    EXPECT_GT(std::abs(without.bias_pct(m) + 30.0), std::abs(with.bias_pct(m) + 30.0));
  }
  EXPECT_NEAR(with.aw_pct(), 60.0, 3.0);
}

TEST(ContainerFilter, NoDrainageSaysThePotWasNotFilled) {
  ContainerFilter f;
  f.reset(40.0, 15.0, {6.0, 8.0, 10.0});
  f.irrigate(50.0);  // believed: most likely past field capacity
  EXPECT_GT(f.aw_pct(), 85.0);
  ASSERT_TRUE(f.observe_drainage(0.0, 1.0, 1.0).applied);
  // Not filled: 40 + 50 <= 101 cut the wet tail off; the water is below field capacity.
  EXPECT_LT(f.aw_pct(), 90.0);
  EXPECT_GT(f.aw_pct(), 60.0);
  EXPECT_LT(f.sigma_pct(), 15.0);
  // Overflowed by 10 pp: the water before was 100 + 10 - 50 = 60, now at field capacity.
  ContainerFilter g;
  g.reset(40.0, 15.0, {6.0, 8.0, 10.0});
  g.irrigate(50.0);
  const DrainageResult r = g.observe_drainage(10.0, 1.0, 1.0);
  ASSERT_TRUE(r.applied);
  EXPECT_TRUE(r.overflowed);
  EXPECT_NEAR(r.water_before_pct, 60.0, 1e-9);
  EXPECT_NEAR(g.aw_pct(), 100.0, 1e-9);
  EXPECT_LE(g.sigma_pct(), 1.0 + 1e-9);
  EXPECT_DOUBLE_EQ(g.covariance()(0, 1), 0.0);
  // The ET the water balance moved the water by since the irrigation is kept.
  ContainerFilter h;
  h.reset(40.0, 15.0, {6.0, 8.0, 10.0});
  h.irrigate(80.0);
  h.predict(-5.0, 0.0, 0.1, FilterParams{});
  ASSERT_TRUE(h.observe_drainage(20.0, 1.0, 1.0).applied);
  EXPECT_NEAR(h.aw_pct(), 95.0, 1e-9);
  // Garbage or nothing waiting: refused, nothing changes.
  EXPECT_FALSE(h.observe_drainage(5.0, 1.0, 1.0).applied);
  ContainerFilter k;
  k.reset(40.0, 15.0, {6.0, 8.0, 10.0});
  k.irrigate(30.0);
  EXPECT_FALSE(k.observe_drainage(std::nan(""), 1.0, 1.0).applied);
  EXPECT_FALSE(k.observe_drainage(1.0, 0.0, 1.0).applied);
  EXPECT_TRUE(k.awaiting_drainage());
}

// The scheduler refills a container until one refill overflowed (its sensors' biases then
// measured), and adds water after each refill that was meant to overflow and did not.
TEST(ContainerFilter, CountsAnchorsAndRefillsThatShouldHaveOverflowed) {
  ContainerFilter f;
  f.reset(60.0, 5.0, {6.0, 8.0, 10.0});
  EXPECT_EQ(f.anchors(), 0);
  f.irrigate(45.0);  // believed 105 %: overflow expected
  ASSERT_TRUE(f.observe_drainage(0.0, 1.0, 1.0).applied);
  EXPECT_EQ(f.missed_overflows(), 1);
  f.predict(-50.0, 0.0, 1.0, FilterParams{});  // a day's ET: the pot well short of full
  f.irrigate(10.0);  // believed short of field capacity: no overflow expected, none missed
  ASSERT_TRUE(f.observe_drainage(0.0, 1.0, 1.0).applied);
  EXPECT_EQ(f.missed_overflows(), 1);
  f.irrigate(60.0);
  ASSERT_TRUE(f.observe_drainage(0.0, 1.0, 1.0).applied);
  EXPECT_EQ(f.missed_overflows(), 2);
  const ContainerFilter g = ContainerFilter::from_json(f.to_json());
  EXPECT_EQ(g.missed_overflows(), 2);
  EXPECT_EQ(g.anchors(), 0);
  f.irrigate(80.0);
  ASSERT_TRUE(f.observe_drainage(20.0, 1.0, 1.0).overflowed);
  EXPECT_EQ(f.missed_overflows(), 0);
  EXPECT_EQ(f.anchors(), 1);
  EXPECT_EQ(ContainerFilter::from_json(f.to_json()).anchors(), 1);
}

TEST(ContainerFilter, AnIrrigationWaitingForItsDrainageSurvivesARestart) {
  const FilterParams p;
  ContainerFilter f;
  f.reset(40.0, 15.0, {6.0, 8.0, 10.0});
  // The visit before the refill read appearance and probe, not feel.
  FilterObservation none;
  f.update({obs(35.0, 7.0, 6.0), none, obs(45.0, 11.0, 10.0)}, p);
  f.irrigate(70.0);
  ContainerFilter g = ContainerFilter::from_json(f.to_json());
  ASSERT_TRUE(g.awaiting_drainage());
  const DrainageResult rf = f.observe_drainage(10.0, 1.0, 1.0);
  const DrainageResult rg = g.observe_drainage(10.0, 1.0, 1.0);
  ASSERT_TRUE(rf.applied);
  ASSERT_TRUE(rg.applied);
  EXPECT_DOUBLE_EQ(g.aw_pct(), f.aw_pct());
  EXPECT_TRUE(g.covariance().isApprox(f.covariance()));
  // The readings the overflow scores are kept with it: 100 + 10 - 70 = 40 before the refill.
  for (std::size_t m = 0; m < 3; ++m) {
    EXPECT_EQ(rg.have[m], rf.have[m]) << m;
    EXPECT_DOUBLE_EQ(rg.error_pct[m], rf.error_pct[m]) << m;
  }
  EXPECT_TRUE(rg.have[0]);
  EXPECT_FALSE(rg.have[1]);
  EXPECT_NEAR(rg.error_pct[0], -5.0, 1e-9);
  EXPECT_NEAR(rg.error_pct[2], 5.0, 1e-9);
}

}  // namespace
}  // namespace iwm::scheduler
