// The dashboard's read-only view of the scheduler's record (written here by the scheduler's
// own Store) and its live state.
#include <gtest/gtest.h>

#include <filesystem>

#include "iwm/dashboard/history.hpp"
#include "iwm/dashboard/state.hpp"
#include "iwm/scheduler/scheduler.hpp"
#include "temp_db.hpp"

namespace iwm::dashboard {
namespace {

using namespace std::chrono_literals;

TEST(HistoryDb, ReadsWhatTheSchedulerRecordedWithoutWritingIt) {
  const std::string path = testing::temp_db("dash-history.db");
  const auto gh = common::make_greenhouse(2, 4);
  const auto& c = gh.containers.at(0);
  {
    scheduler::Store store(path);
    scheduler::Scheduler s(gh, scheduler::SchedulerParams{}, store);
    s.begin_visit("v1", c.id, 1000.0);
    store.add_measurement("v1", "soil_surface", "v1/capture-1", "ok", 1060.0, "{}");
    store.add_measurement("v1", "probe", "v1/probe-1", "ok", 1200.0, "{}");
    store.add_assessment({"v1", c.id, 1250.0, 62.0, "50-75", 0.8,
                          R"({"sigma_pct": 4.5, "modalities": [{"modality": "probe", "valid": true,
                              "available_water_pct": 60.0, "sigma_pct": 6.0}]})"});
    store.add_decision("v1", c.id, 1250.0, true, 0.2, 3.0, "refill");
    store.upsert_irrigation({"v1/irrigate-1", "v1", c.id, 0.2, "applied", "", 1300.0});
    store.upsert_irrigation({"v1/irrigate-2", "v1", c.id, 0.1, "failed", "pump", 1310.0});
    s.end_visit("v1", c.id, 1400.0, "completed", "");
    for (int i = 0; i < 100; ++i) store.add_water_sample(c.id, {i * 1800.0, 0.05 * i, 0.5});
    scheduler::OperatorRow op;
    op.command_id = "o1";
    op.action = "visit";
    op.container_id = c.id;
    op.source = "test";
    s.take_operator_command(op, 900.0);
  }
  const auto before = std::filesystem::last_write_time(path);
  HistoryDb h(path);
  const auto cs = h.containers();
  ASSERT_EQ(cs.size(), 2u);
  EXPECT_EQ(cs[0].id, c.id);
  EXPECT_NEAR(cs[0].taw_mm, c.taw_mm(), 1e-9);  // from the record's greenhouse entry
  EXPECT_EQ(cs[0].visits, 1);

  const auto w = h.water(c.id, -1e18, 25);
  ASSERT_EQ(w.size(), 25u);  // thinned evenly from 100
  EXPECT_NEAR(w[1]["available_water_pct"].get<double>(), 100.0 * (1.0 - 0.05 * 4 / c.taw_mm()),
              1e-9);
  const auto a = h.assessments(c.id, -1e18);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(a[0]["sigma_pct"], 4.5);
  EXPECT_EQ(a[0]["modalities"][0]["modality"], "probe");
  const auto v = h.visits(c.id, 10);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0]["duration_s"], 400.0);
  const auto& steps = v[0]["steps"];
  ASSERT_EQ(steps.size(), 7u);  // start, surface, probe, decision, 2 irrigations, end
  EXPECT_EQ(steps[0]["duration_s"], 60.0);
  EXPECT_EQ(steps[1]["step"], "soil_surface");
  EXPECT_EQ(steps.back()["step"], "end (returned)");
  const auto used = h.water_used();
  EXPECT_DOUBLE_EQ(used["season_l"].get<double>(), 0.2);  // the failed one is not water used
  EXPECT_EQ(used["per_container"][0]["irrigations"], 1);
  EXPECT_EQ(h.operator_commands(10)[0]["status"], "accepted");
  EXPECT_EQ(std::filesystem::last_write_time(path), before);
}

TEST(HistoryDb, AMissingFileOrAnotherDatabaseIsRefusedWithItsName) {
  try {
    HistoryDb h("/nonexistent/iwm.db");
    FAIL();
  } catch (const HistoryError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/iwm.db"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists("/nonexistent/iwm.db"));
}

TEST(LiveState, ReadersWaitForChangesAndAreToldWhenTheyFellBehind) {
  LiveState live;
  EXPECT_TRUE(live.changes_after(0, 20ms).empty());
  ContainerLive c;
  c.id = "c1";
  c.stamp_s = 50;
  live.on_status(c);
  auto ch = live.changes_after(0, 20ms);
  ASSERT_EQ(ch.size(), 1u);
  EXPECT_EQ(ch[0].type, "status");
  EXPECT_DOUBLE_EQ(live.now_s(), 50.0);
  for (int i = 0; i < 1500; ++i) live.on_status(c);
  ch = live.changes_after(1, 20ms);
  ASSERT_FALSE(ch.empty());
  EXPECT_EQ(ch[0].type, "resync");  // 1,000 kept: the page reloads instead
  // A replayed event (transient local on a reconnect) is kept once.
  EventLive e{"irrigation", "x/irrigate-1", "c1", "applied", "", "", 0.2, 10};
  live.on_event(e);
  live.on_event(e);
  EXPECT_EQ(live.events("c1").size(), 1u);
  live.stop();
  EXPECT_TRUE(live.changes_after(live.last_seq(), 5s).empty());  // returns at once
}

TEST(LiveState, AServiceWithoutAHeartbeatIsSilent) {
  LiveState live(std::chrono::seconds(5));
  HealthLive h;
  h.service = "iwm_probe";
  h.state = "ok";
  h.received = std::chrono::system_clock::now() - 10s;
  live.on_health(h);
  const auto now = std::chrono::system_clock::now();
  EXPECT_TRUE(live.silent(live.health().at("iwm_probe"), now));
  EXPECT_EQ(to_json(live.health().at("iwm_probe"), true, now)["state"], "silent");
}

}  // namespace
}  // namespace iwm::dashboard
