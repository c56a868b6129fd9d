#include "iwm/scheduler/season.hpp"

#include <gtest/gtest.h>

namespace iwm::scheduler {
namespace {

SeasonResult run(const std::string& policy) {
  SeasonOptions o;
  o.containers = 8;
  o.days = 10;
  o.seed = 5;
  o.policy = policy;
  return simulate_season(o, SchedulerParams{});
}

TEST(Season, PlannerKeepsPlantsOutOfStressWithLessWaterThanTheTimer) {
  const auto planner = run("planner");
  const auto timer = run("timer");
  const auto oracle = run("oracle");
  EXPECT_EQ(oracle.stress_days, 0.0);
  EXPECT_LT(planner.stress_days, 0.05);
  EXPECT_GT(planner.visits, 8);
  EXPECT_GT(planner.irrigations, 0);
  EXPECT_LT(planner.water_l, 0.8 * timer.water_l);
  EXPECT_LT(planner.water_l, 1.15 * oracle.water_l);
  EXPECT_LT(planner.drainage_l, timer.drainage_l);
  EXPECT_LT(planner.assessment_rmse_pct, 10.0);
  EXPECT_GT(planner.ugv_km, 0.0);
  EXPECT_EQ(timer.ugv_km, 0.0);
}

TEST(Season, IsReproducibleBySeed) {
  const auto a = run("planner");
  const auto b = run("planner");
  EXPECT_DOUBLE_EQ(a.water_l, b.water_l);
  EXPECT_EQ(a.visits, b.visits);
}

TEST(Season, RejectsBadOptions) {
  SeasonOptions o;
  o.policy = "random";
  o.days = 1;
  EXPECT_THROW(simulate_season(o, SchedulerParams{}), std::invalid_argument);
  o.policy = "planner";
  o.containers = 0;
  EXPECT_THROW(simulate_season(o, SchedulerParams{}), std::invalid_argument);
}

}  // namespace
}  // namespace iwm::scheduler
