// Operators' commands in the scheduler's core: validated, recorded before they take effect,
// executed through the scheduler's own paths (due_now, the visit's decision, the plan), never
// twice, and the same after a restart.
#include <gtest/gtest.h>

#include <cmath>

#include "iwm/scheduler/scheduler.hpp"
#include "temp_db.hpp"

namespace iwm::scheduler {
namespace {

OperatorRow cmd(const std::string& id, const std::string& action, const std::string& container,
                double volume_l = 0, double hours = 0) {
  OperatorRow r;
  r.command_id = id;
  r.action = action;
  r.container_id = container;
  r.volume_l = volume_l;
  r.hours = hours;
  r.source = "test";
  return r;
}

VisitFindings probe_at(const common::ContainerSpec& c, double aw_frac, const std::string& visit) {
  VisitFindings f;
  ProbeEvent p;
  p.request_id = visit + "/probe-1";
  p.quality = "ok";
  p.vwc = c.wilting_point + aw_frac * (c.field_capacity - c.wilting_point);
  f.probe = p;
  return f;
}

TEST(OperatorCommands, AreValidatedAndRecordedEvenWhenRejected) {
  Store store(":memory:");
  Scheduler s(common::make_greenhouse(2, 2), SchedulerParams{}, store);
  const std::string id = s.greenhouse().containers.at(0).id;
  EXPECT_EQ(s.take_operator_command(cmd("o1", "visit", "nope"), 10).status, "rejected");
  EXPECT_NE(s.take_operator_command(cmd("o2", "water", id), 10).reason.find("unknown action"),
            std::string::npos);
  const auto nan = s.take_operator_command(cmd("o3", "irrigate", id, std::nan("")), 10);
  EXPECT_EQ(nan.status, "rejected");
  const auto flood = s.take_operator_command(cmd("o4", "irrigate", id, 100.0), 10);
  EXPECT_EQ(flood.status, "rejected");
  EXPECT_NE(flood.reason.find("twice"), std::string::npos) << flood.reason;
  EXPECT_EQ(s.take_operator_command(cmd("o5", "skip", id, 0, -3), 10).status, "rejected");
  EXPECT_EQ(s.take_operator_command(cmd("", "visit", id), 10).status, "rejected");
  ASSERT_EQ(store.operator_commands().size(), 5u);  // the empty id is not recorded
  for (const auto& r : store.operator_commands()) EXPECT_EQ(r.status, "rejected") << r.command_id;
  // A rejected id is still taken: sent again it is a duplicate, not executed.
  EXPECT_EQ(s.take_operator_command(cmd("o1", "visit", id), 10).status, "duplicate");
  EXPECT_EQ(s.operator_hold(id, 10), "");  // nothing of them took effect
}

TEST(OperatorCommands, AVisitComesFirstAndIsExecutedOnce) {
  Store store(":memory:");
  Scheduler s(common::make_greenhouse(3, 2), SchedulerParams{}, store);
  const std::string last = s.greenhouse().containers.back().id;
  const auto a = s.take_operator_command(cmd("o1", "visit", last), 50);
  EXPECT_EQ(a.status, "accepted");
  ASSERT_TRUE(s.due_now(50).has_value());
  EXPECT_EQ(*s.due_now(50), last);  // before every newcomer the planner would pick
  EXPECT_EQ(s.operator_hold(last, 50), "visit requested");
  s.begin_visit("v1", last, 50);
  const auto updates = s.take_operator_updates();
  ASSERT_EQ(updates.size(), 1u);
  EXPECT_EQ(updates[0].status, "executed");
  EXPECT_EQ(updates[0].visit_id, "v1");
  EXPECT_EQ(store.operator_command("o1")->status, "executed");
  EXPECT_EQ(s.operator_hold(last, 50), "");
  EXPECT_EQ(s.take_operator_command(cmd("o1", "visit", last), 60).status, "duplicate");
}

TEST(OperatorCommands, AnIrrigationReplacesTheDecisionAndSaysBoth) {
  Store store(":memory:");
  SchedulerParams params;
  params.filter.enabled = false;
  Scheduler s(common::make_greenhouse(2, 2), params, store);
  const auto& c = s.greenhouse().containers.at(1);
  ASSERT_EQ(s.take_operator_command(cmd("o1", "irrigate", c.id, 0.123), 100).status, "accepted");
  ASSERT_EQ(*s.due_now(100), c.id);
  s.begin_visit("v1", c.id, 100);
  EXPECT_TRUE(s.take_operator_updates().empty());  // executed at the decision, not the start
  // A wet pot: the scheduler alone would not irrigate it.
  const VisitRecord rec = s.assess_and_decide("v1", c.id, probe_at(c, 0.95, "v1"), 100);
  EXPECT_DOUBLE_EQ(rec.decision.volume_l, 0.123);
  EXPECT_NE(rec.decision.reason.find("operator command o1"), std::string::npos)
      << rec.decision.reason;
  EXPECT_NE(rec.decision.reason.find("own decision was 0 l"), std::string::npos)
      << rec.decision.reason;
  const auto d = store.decision("v1");
  ASSERT_TRUE(d.has_value());
  EXPECT_TRUE(d->irrigate);
  EXPECT_DOUBLE_EQ(d->volume_l, 0.123);
  const auto u = s.take_operator_updates();
  ASSERT_EQ(u.size(), 1u);
  EXPECT_EQ(u[0].status, "executed");
  // The next visit decides on its own again.
  s.end_visit("v1", c.id, 200, "completed", "");
  s.begin_visit("v2", c.id, 300);
  EXPECT_EQ(s.assess_and_decide("v2", c.id, probe_at(c, 0.95, "v2"), 300).decision.volume_l, 0.0);
}

TEST(OperatorCommands, AnIrrigationWhoseVisitIsAbandonedIsRejectedNotRetried) {
  Store store(":memory:");
  Scheduler s(common::make_greenhouse(2, 2), SchedulerParams{}, store);
  const std::string id = s.greenhouse().containers.at(0).id;
  s.take_operator_command(cmd("o1", "irrigate", id, 0.1), 10);
  s.begin_visit("v1", id, 10);
  s.end_visit("v1", id, 20, "abandoned", "the arm failed");
  const auto u = s.take_operator_updates();
  ASSERT_EQ(u.size(), 1u);
  EXPECT_EQ(u[0].status, "rejected");
  EXPECT_NE(u[0].reason.find("the arm failed"), std::string::npos);
  EXPECT_EQ(s.operator_hold(id, 30), "");
}

TEST(OperatorCommands, PauseSkipAndTheSchedulesPauseHoldVisitsBack) {
  Store store(":memory:");
  Scheduler s(common::make_greenhouse(2, 1), SchedulerParams{}, store);
  const std::string a = s.greenhouse().containers.at(0).id;
  const std::string b = s.greenhouse().containers.at(1).id;
  // Both newcomers are due at once.
  ASSERT_TRUE(s.due_now(0).has_value());
  EXPECT_EQ(s.take_operator_command(cmd("o1", "pause", a), 0).status, "executed");
  EXPECT_EQ(s.take_operator_command(cmd("o2", "skip", b, 0, 2.0), 0).status, "executed");
  EXPECT_FALSE(s.due_now(0).has_value());
  EXPECT_EQ(s.operator_hold(a, 0), "paused");
  EXPECT_NE(s.operator_hold(b, 0).find("skipped until day"), std::string::npos);
  for (const auto& v : s.plan(0, 86400)) {
    EXPECT_NE(v.container_id, a);
    if (v.container_id == b) {
      EXPECT_GE(v.start_s, 7200.0);
    }
  }
  // The skip ends by itself; the pause holds until resumed.
  ASSERT_TRUE(s.due_now(7300).has_value());
  EXPECT_EQ(*s.due_now(7300), b);
  // A visit asked of a paused container waits for its resume.
  EXPECT_NE(s.take_operator_command(cmd("o3", "visit", a), 7300).reason.find("paused"),
            std::string::npos);
  EXPECT_NE(s.due_now(7300), std::optional<std::string>(a));
  s.take_operator_command(cmd("o4", "resume", a), 7300);
  EXPECT_EQ(*s.due_now(7300), a);
  s.take_operator_command(cmd("o5", "pause_schedule", ""), 7300);
  EXPECT_TRUE(s.schedule_paused());
  EXPECT_FALSE(s.due_now(7300).has_value());
  s.take_operator_command(cmd("o6", "resume_schedule", ""), 7400);
  EXPECT_EQ(*s.due_now(7400), a);
}

TEST(OperatorCommands, SurviveARestart) {
  const std::string path = testing::temp_db("operator.db");
  const auto gh = common::make_greenhouse(3, 1);
  const std::string a = gh.containers.at(0).id, b = gh.containers.at(1).id,
                    c = gh.containers.at(2).id;
  {
    Store store(path);
    Scheduler s(gh, SchedulerParams{}, store);
    s.take_operator_command(cmd("o1", "pause", a), 0);
    s.take_operator_command(cmd("o2", "irrigate", c, 0.05), 0);
    s.take_operator_command(cmd("o3", "pause_schedule", ""), 0);
  }
  Store store(path);
  Scheduler s(gh, SchedulerParams{}, store);
  EXPECT_TRUE(s.schedule_paused());
  EXPECT_EQ(s.operator_hold(a, 0), "paused");
  EXPECT_EQ(s.operator_hold(c, 0), "irrigation of 50 ml requested");
  EXPECT_EQ(s.take_operator_command(cmd("o2", "irrigate", c, 0.05), 0).status, "duplicate");
  s.take_operator_command(cmd("o4", "resume_schedule", ""), 0);
  EXPECT_EQ(*s.due_now(0), c);
  EXPECT_EQ(s.operator_hold(b, 0), "");
  // The record tells readers (the dashboard) each container's capacities.
  const auto g = store.meta("greenhouse");
  ASSERT_TRUE(g.has_value());
  EXPECT_NE(g->find("\"taw_mm\""), std::string::npos);
}

}  // namespace
}  // namespace iwm::scheduler

namespace iwm::scheduler {
namespace {

// The canopy of a multi-view visit sets the container's Kc, persistently; what cannot be used
// is said, and changes nothing.
TEST(CanopyKc, AMeasuredCoverSetsTheKcAndSurvivesARestart) {
  const std::string path = testing::temp_db("iwm_scheduler_canopy_test.db");
  const auto gh = common::make_greenhouse(2, 1);
  const std::string id = gh.containers.at(0).id;
  const double t = 3.0 * 86400.0;
  double kc = 0.0;
  {
    Store store(path);
    Scheduler s(gh, SchedulerParams{}, store);
    EXPECT_STREQ(s.belief(id).kc_source(t), "calendar");
    EXPECT_EQ(s.record_canopy("nope", "r0", 0.4, 0.2, 3, t), "unknown container");
    EXPECT_EQ(s.record_canopy(id, "r0", 0.4, 0.2, 1, t), "fewer than 2 views");
    EXPECT_EQ(s.record_canopy(id, "r0", std::nan(""), 0.2, 3, t),
              "cover_frac or height_m out of range");
    EXPECT_EQ(s.record_canopy(id, "r0", 0.4, 3.0, 3, t), "cover_frac or height_m out of range");
    EXPECT_FALSE(s.belief(id).canopy().has_value());
    ASSERT_EQ(s.record_canopy(id, "r1", 0.4, 0.2, 3, t), "");
    kc = cover_crop_coefficient(SchedulerParams{}.water.cover, 0.4, 0.2);
    EXPECT_STREQ(s.belief(id).kc_source(t), "canopy");
    EXPECT_DOUBLE_EQ(s.belief(id).kc_at(t), kc);
    EXPECT_EQ(s.record_canopy(id, "r1", 0.9, 0.3, 3, t + 10), "already taken");
    EXPECT_DOUBLE_EQ(s.belief(id).kc_at(t), kc);
    // The other container keeps the calendar.
    EXPECT_STREQ(s.belief(gh.containers.at(1).id).kc_source(t), "calendar");
  }
  Store store(path);
  Scheduler s(gh, SchedulerParams{}, store);
  ASSERT_TRUE(s.belief(id).canopy().has_value());
  EXPECT_EQ(s.belief(id).canopy()->request_id, "r1");
  EXPECT_DOUBLE_EQ(s.belief(id).kc_at(t + 3600.0), kc);
  SchedulerParams off;
  off.water.cover.enabled = false;
  Store store2(":memory:");
  Scheduler s2(gh, off, store2);
  EXPECT_EQ(s2.record_canopy(id, "r1", 0.4, 0.2, 3, t), "crop_cover disabled");
}

}  // namespace
}  // namespace iwm::scheduler
