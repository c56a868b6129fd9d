#include "iwm/scheduler/planner.hpp"

#include <gtest/gtest.h>

namespace iwm::scheduler {
namespace {

TEST(Planner, UncertainContainersAreDueNow) {
  const auto gh = common::make_greenhouse(2, 3);
  Planner p(PlannerParams{}, WaterBalanceParams{});
  WaterBalance sure(gh.containers[0], WaterBalanceParams{}, WaterState{0.0, 1.0, 1000.0});
  WaterBalance unsure(gh.containers[1], WaterBalanceParams{}, WaterState{0.0, 100.0, 1000.0});
  EXPECT_GT(p.due(sure, -1).first, 1000.0);
  EXPECT_DOUBLE_EQ(p.due(unsure, -1).first, 1000.0);
  EXPECT_NE(p.due(unsure, -1).second.find("uncertain"), std::string::npos);
}

TEST(Planner, TheDueTimeAloneIsTheDueTimeWithItsReason) {
  const auto gh = common::make_greenhouse(4, 3);
  Planner p(PlannerParams{}, WaterBalanceParams{});
  for (const auto& c : gh.containers) {
    for (const double depletion : {0.0, 3.0, 9.0}) {
      for (const double variance : {1.0, 30.0, 400.0}) {
        WaterBalance b(c, WaterBalanceParams{}, WaterState{depletion, variance, 5000.0});
        for (const double last : {-1.0, 0.0, 4000.0}) {
          EXPECT_DOUBLE_EQ(p.due_s(b, last), p.due(b, last).first)
              << c.id << " D " << depletion << " var " << variance << " last " << last;
        }
      }
    }
  }
}

TEST(Planner, MoreDepletedIsSoonerAndPlanIsSequenced) {
  Planner p(PlannerParams{}, WaterBalanceParams{});
  std::vector<WaterBalance> b;
  std::vector<std::string> ids{"a", "b", "c"};
  for (std::size_t i = 0; i < 3; ++i) {
    common::ContainerSpec c;  // same soil: only the depletion differs
    c.id = ids[i];
    b.emplace_back(c, WaterBalanceParams{}, WaterState{2.0 * static_cast<double>(i), 1.0, 0.0});
  }
  std::vector<const WaterBalance*> ptr{&b[0], &b[1], &b[2]};
  const auto plan = p.plan(ptr, {-1, -1, -1}, 0.0, 8 * 86400.0, [](const std::string&) { return 1800.0; });
  ASSERT_GE(plan.size(), 3u);
  EXPECT_EQ(plan[0].container_id, "c");
  EXPECT_EQ(plan[1].container_id, "b");
  for (std::size_t i = 1; i < plan.size(); ++i) {
    EXPECT_GE(plan[i].start_s, plan[i - 1].start_s + 1800.0 - 1e-9);
  }
}

}  // namespace
}  // namespace iwm::scheduler
