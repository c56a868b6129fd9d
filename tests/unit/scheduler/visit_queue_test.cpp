// The visits' queue, earliest deadline first (visit_queue.hpp), and the scheduler's capacity
// check built on it (Scheduler::at_risk: simulate-season's `at_risk`, the node's
// `capacity_short`).
#include "iwm/scheduler/visit_queue.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>

#include "iwm/scheduler/report.hpp"
#include "iwm/scheduler/scheduler.hpp"

namespace iwm::scheduler {
namespace {

TEST(VisitQueue, EarliestDeadlineFirstSaysTheSlackAndWhoIsLate) {
  std::vector<QueueDeadline> d{{30.0, 2}, {10.0, 0}, {20.0, 1}};
  std::vector<LateVisit> late;
  EXPECT_DOUBLE_EQ(edf_slack(d, 0.0, 10.0, &late), 10.0);  // starts 0, 10, 20
  EXPECT_TRUE(late.empty());
  EXPECT_EQ(d.front().index, 0u);  // sorted earliest first
  EXPECT_DOUBLE_EQ(edf_slack(d, 0.0, 15.0, &late), 0.0);  // the last starts on its deadline
  EXPECT_TRUE(late.empty());
  EXPECT_DOUBLE_EQ(edf_slack(d, 0.0, 16.0, &late), -2.0);
  ASSERT_EQ(late.size(), 1u);
  EXPECT_EQ(late[0].index, 2u);
  EXPECT_DOUBLE_EQ(late[0].deadline_s, 30.0);
  EXPECT_DOUBLE_EQ(late[0].start_s, 32.0);
  // Equal deadlines: the more depleted first.
  std::vector<QueueDeadline> tie{{5.0, 0, 0.2}, {5.0, 1, 0.9}};
  edf_slack(tie, 0.0, 1.0, nullptr);
  EXPECT_EQ(tie.front().index, 1u);
  std::vector<QueueDeadline> none;
  EXPECT_EQ(edf_slack(none, 0.0, 10.0, &late), std::numeric_limits<double>::infinity());
}

TEST(VisitQueue, AContainerComesBackOnceARefillIntervalOverTheHorizon) {
  std::vector<QueueDeadline> d;
  push_rounds(d, 7, 5.0, 10.0, 0.0, 30.0, 1.0);
  ASSERT_EQ(d.size(), 3u);  // 5, 15, 25
  EXPECT_DOUBLE_EQ(d[2].deadline_s, 25.0);
  EXPECT_EQ(d[2].index, 7u);
  d.clear();
  push_rounds(d, 1, 5.0, 1.0, 0.0, 30.0, 1.0);  // not above the minimum: the first alone
  EXPECT_EQ(d.size(), 1u);
  d.clear();
  push_rounds(d, 1, std::numeric_limits<double>::infinity(), 10.0, 0.0, 30.0, 1.0);
  EXPECT_EQ(d.size(), 1u);
}

// A greenhouse of newcomers, all due within hours: a queue as fast as the visits need has none
// at risk; one visit a day cannot reach most before RAW, and says which and when; two
// workstations share the queue; an operator's pause leaves a container out.
TEST(SchedulerAtRisk, SaysWhichContainersTheQueueCannotReachAndWhen) {
  Store store(":memory:");
  Scheduler s(common::make_greenhouse(24, 2), SchedulerParams{}, store);
  const double now = 0.0;
  EXPECT_TRUE(s.at_risk(now, 60.0).empty());
  const auto slow = s.at_risk(now, 86400.0);
  ASSERT_FALSE(slow.empty());
  for (const auto& a : slow) {
    EXPECT_NE(s.greenhouse().find(a.container_id), nullptr);
    EXPECT_GT(a.earliest_visit_s, a.reaches_raw_s);  // late: that is the risk
    // Its first deadline, or a later round's (refilled at each deadline before it).
    EXPECT_GE(a.reaches_raw_s, s.belief(a.container_id).time_reaching_raw_s(0.0));
    EXPECT_LT(a.reaches_raw_s, now + 3 * 86400.0);
  }
  std::set<std::string> ids;
  for (const auto& a : slow) EXPECT_TRUE(ids.insert(a.container_id).second) << "once each";
  const auto two = s.at_risk(now, 86400.0, 3 * 86400.0, [](const std::string& id) {
    return (id.back() - '0') % 2;  // c0001, c0003, ... at one; c0002, ... at the other
  });
  EXPECT_LT(two.size(), slow.size());
  const std::string paused = slow.front().container_id;
  OperatorRow pause;
  pause.command_id = "op-1";
  pause.action = "pause";
  pause.container_id = paused;
  pause.source = "test";
  ASSERT_EQ(s.take_operator_command(pause, now).status, "executed");
  for (const auto& a : s.at_risk(now, 86400.0)) EXPECT_NE(a.container_id, paused);
}

// `iwm_scheduler plan` ends with the capacity: sufficient for a few pots at the shipped pace,
// short with the containers and days when a visit takes two hours of the workstation.
TEST(PlanTable, SaysWhetherTheQueueReachesEveryContainer) {
  {
    Store store(":memory:");
    Scheduler s(common::make_greenhouse(4, 2), SchedulerParams{}, store);
    EXPECT_GE(s.visit_period_s(), s.params().planner.service_s);
    const std::string t = plan_table(s, 0.0, 86400.0);
    EXPECT_NE(t.find("capacity: every container is reached"), std::string::npos) << t;
  }
  Store store(":memory:");
  SchedulerParams slow;
  slow.planner.service_s = 7200.0;
  Scheduler s(common::make_greenhouse(40, 2), slow, store);
  const auto risk = s.at_risk(0.0, s.visit_period_s());
  ASSERT_FALSE(risk.empty());
  const std::string t = plan_table(s, 0.0, 86400.0);
  EXPECT_NE(t.find("capacity short: " + std::to_string(risk.size()) + " container(s) at risk"),
            std::string::npos)
      << t;
  EXPECT_NE(t.find("  " + risk.front().container_id + "  reaches RAW day"), std::string::npos) << t;
}

}  // namespace
}  // namespace iwm::scheduler
