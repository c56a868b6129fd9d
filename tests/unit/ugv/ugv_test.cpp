#include "iwm/ugv/ugv.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace {

using namespace iwm::ugv;
using iwm::common::ContainerSpec;
using iwm::common::Greenhouse;

Greenhouse layout() {
  Greenhouse gh;
  gh.layout.workstation = {0.0, 0.0};
  gh.layout.ugv_home = {0.0, -1.0};
  gh.layout.slots = {{"s1", {3.0, 4.0}}, {"s2", {-2.0, 4.0}}, {"s3", {6.0, 0.0}}};
  for (auto [id, slot] : {std::pair{"c1", "s1"}, {"c2", "s2"}}) {
    ContainerSpec c;
    c.id = id;
    c.slot = slot;
    gh.containers.push_back(c);
  }
  return gh;
}

UgvParams params() {
  UgvParams p;
  p.speed_m_per_s = 0.5;
  p.handling_s = 10.0;
  return p;
}

UgvCore make_core(UgvParams p = params(), Greenhouse gh = layout()) {
  auto backend =
      std::make_unique<SimulatedBackend>(gh.layout.ugv_home, p.path, p.speed_m_per_s, p.failures);
  return UgvCore(gh, p, std::move(backend));
}

/// Steps until idle; returns the simulated time it took.
double run_until_idle(UgvCore& core, double dt = 0.5, double limit_s = 1e5) {
  double t = 0.0;
  do {
    core.step(dt);
    t += dt;
  } while (core.busy() && t < limit_s);
  return t;
}

Mission fetch(const std::string& id, const std::string& c) {
  return {id, MissionType::Fetch, c, "", 0.0};
}
Mission ret(const std::string& id, const std::string& c) {
  return {id, MissionType::Return, c, "", 0.0};
}

TEST(Path, ManhattanAndEuclidean) {
  const Eigen::Vector2d a{0.0, 0.0}, b{3.0, 4.0};
  EXPECT_DOUBLE_EQ(path_length(a, b, PathMetric::Manhattan), 7.0);
  EXPECT_DOUBLE_EQ(path_length(a, b, PathMetric::Euclidean), 5.0);
  EXPECT_TRUE(point_along(a, b, PathMetric::Manhattan, 2.0).isApprox(Eigen::Vector2d(2.0, 0.0)));
  EXPECT_TRUE(point_along(a, b, PathMetric::Manhattan, 5.0).isApprox(Eigen::Vector2d(3.0, 2.0)));
  EXPECT_TRUE(point_along(a, b, PathMetric::Euclidean, 2.5).isApprox(Eigen::Vector2d(1.5, 2.0)));
  EXPECT_TRUE(point_along(a, b, PathMetric::Euclidean, 99.0).isApprox(b));
}

TEST(UgvCore, FetchTakesTravelPlusHandlingTimeAndEndsAtTheWorkstation) {
  UgvCore core = make_core();
  // home (0,-1) -> s1 (3,4): 3 + 5 = 8 m; s1 -> workstation (0,0): 3 + 4 = 7 m.
  const double expected = 15.0 / 0.5 + 10.0;
  EXPECT_DOUBLE_EQ(core.estimate_duration_s(fetch("m1", "c1")), expected);
  ASSERT_EQ(core.submit(fetch("m1", "c1")).status.mission_state, MissionState::Accepted);
  const double t = run_until_idle(core, 0.25);
  EXPECT_NEAR(t, expected, 0.25 + 1e-9);
  const Status s = core.status();
  EXPECT_EQ(s.mission_id, "m1");
  EXPECT_EQ(s.mission_state, MissionState::Succeeded);
  EXPECT_EQ(s.location, "workstation");
  EXPECT_EQ(s.carrying, "c1");
  EXPECT_NEAR(s.odometry_m, 15.0, 1e-9);
  EXPECT_EQ(core.container_location("c1"), "ugv");

  // The transitions, in order.
  const auto changes = core.take_status_changes();
  ASSERT_EQ(changes.size(), 3u);
  EXPECT_EQ(changes[0].mission_state, MissionState::Accepted);
  EXPECT_EQ(changes[1].mission_state, MissionState::Active);
  EXPECT_EQ(changes[1].location, "in_transit");
  EXPECT_EQ(changes[2].mission_state, MissionState::Succeeded);

  ASSERT_EQ(core.submit(ret("m2", "c1")).status.mission_state, MissionState::Accepted);
  run_until_idle(core);
  EXPECT_EQ(core.status().location, "s1");
  EXPECT_EQ(core.status().carrying, "");
  EXPECT_EQ(core.container_location("c1"), "s1");
  EXPECT_NEAR(core.odometry_m(), 22.0, 1e-9);
}

TEST(UgvCore, EuclideanPathIsShorter) {
  UgvParams p = params();
  p.path = PathMetric::Euclidean;
  UgvCore core = make_core(p);
  const double expected = (std::hypot(3.0, 5.0) + 5.0) / 0.5 + 10.0;
  EXPECT_NEAR(core.estimate_duration_s(fetch("m1", "c1")), expected, 1e-9);
}

TEST(UgvCore, RepeatedMissionIdIsNotExecutedTwice) {
  UgvCore core = make_core();
  core.submit(fetch("m1", "c1"));
  const auto again = core.submit(fetch("m1", "c1"));
  EXPECT_TRUE(again.duplicate);
  run_until_idle(core);
  const double odo = core.odometry_m();
  const auto after = core.submit(fetch("m1", "c1"));
  EXPECT_TRUE(after.duplicate);
  EXPECT_EQ(after.status.mission_state, MissionState::Succeeded);
  EXPECT_FALSE(core.busy());
  run_until_idle(core);
  EXPECT_DOUBLE_EQ(core.odometry_m(), odo);
  EXPECT_EQ(core.carrying().size(), 1u);
}

TEST(UgvCore, RefusesMalformedMissionsWithAReason) {
  UgvCore core = make_core();
  auto rejected = [&](const Mission& m, const std::string& word) {
    auto r = core.submit(m);
    EXPECT_EQ(r.status.mission_state, MissionState::Rejected) << m.id;
    EXPECT_NE(r.status.reason.find(word), std::string::npos) << m.id << ": " << r.status.reason;
  };
  rejected(fetch("", "c1"), "empty");
  rejected(fetch("a", "nope"), "unknown container");
  rejected({"b", MissionType::Fetch, "c1", "s9", 0.0}, "unknown slot");
  rejected({"c", MissionType::Irrigate, "c1", "", -1.0}, "negative");
  rejected({"d", MissionType::Irrigate, "c1", "", std::nan("")}, "finite");
  rejected({"e", MissionType::Irrigate, "c1", "", 50.0}, "max_volume_l");

  // State-dependent refusals happen when the mission starts.
  core.submit(ret("f", "c1"));
  run_until_idle(core);
  EXPECT_EQ(core.mission_status("f")->mission_state, MissionState::Rejected);
  EXPECT_NE(core.mission_status("f")->reason.find("not carrying"), std::string::npos);

  core.submit({"g", MissionType::Fetch, "c1", "s2", 0.0});  // c1 is in s1
  run_until_idle(core);
  EXPECT_EQ(core.mission_status("g")->mission_state, MissionState::Rejected);

  core.submit(fetch("h", "c1"));
  core.submit(fetch("i", "c2"));  // capacity 1: FETCH while carrying
  run_until_idle(core);
  EXPECT_EQ(core.mission_status("h")->mission_state, MissionState::Succeeded);
  EXPECT_EQ(core.mission_status("i")->mission_state, MissionState::Rejected);
  EXPECT_NE(core.mission_status("i")->reason.find("capacity"), std::string::npos);
  EXPECT_EQ(core.carrying(), std::vector<std::string>{"c1"});
  // A rejected id stays recorded: resubmitting it does not execute it.
  EXPECT_TRUE(core.submit(fetch("i", "c2")).duplicate);
}

TEST(UgvCore, CapacityTwoCarriesTwo) {
  UgvParams p = params();
  p.capacity = 2;
  UgvCore core = make_core(p);
  core.submit(fetch("m1", "c1"));
  core.submit(fetch("m2", "c2"));
  run_until_idle(core);
  EXPECT_EQ(core.carrying().size(), 2u);
  EXPECT_EQ(core.status().carrying, "c1,c2");
  core.submit(ret("m3", "c2"));
  run_until_idle(core);
  EXPECT_EQ(core.carrying(), std::vector<std::string>{"c1"});
}

TEST(UgvCore, ReturnToAnOccupiedSlotIsRefused) {
  UgvCore core = make_core();
  core.submit(fetch("m1", "c1"));
  run_until_idle(core);
  core.submit({"m2", MissionType::Return, "c1", "s2", 0.0});
  run_until_idle(core);
  EXPECT_EQ(core.mission_status("m2")->mission_state, MissionState::Rejected);
  EXPECT_NE(core.mission_status("m2")->reason.find("occupied"), std::string::npos);
  core.submit({"m3", MissionType::Return, "c1", "s3", 0.0});
  run_until_idle(core);
  EXPECT_EQ(core.container_location("c1"), "s3");
}

TEST(UgvCore, BlockedSlotFailsAndLeavesEverythingWhereItWas) {
  UgvParams p = params();
  p.failures.blocked_slots = {"s1"};
  UgvCore core = make_core(p);
  core.submit(fetch("m1", "c1"));
  run_until_idle(core);
  const auto s = core.status();
  EXPECT_EQ(s.mission_state, MissionState::Failed);
  EXPECT_NE(s.reason.find("blocked"), std::string::npos) << s.reason;
  EXPECT_EQ(s.location, "home");
  EXPECT_EQ(s.carrying, "");
  EXPECT_EQ(core.container_location("c1"), "s1");
  EXPECT_NEAR(s.odometry_m, 8.0, 1e-9);  // half-way there and back
  core.submit(fetch("m2", "c2"));
  run_until_idle(core);
  EXPECT_EQ(core.status().mission_state, MissionState::Succeeded);
}

TEST(UgvCore, RandomBlockAndStallAreInjectedAndTimeOut) {
  UgvParams p = params();
  p.failures.blocked_probability = 1.0;
  UgvCore blocked = make_core(p);
  blocked.submit(fetch("m1", "c1"));
  run_until_idle(blocked);
  EXPECT_EQ(blocked.status().mission_state, MissionState::Failed);

  UgvParams q = params();
  q.failures.stall_probability = 1.0;
  q.mission_timeout_s = 120.0;
  UgvCore stalled = make_core(q);
  stalled.submit(fetch("m1", "c1"));
  const double t = run_until_idle(stalled, 1.0);
  EXPECT_EQ(stalled.status().mission_state, MissionState::Failed);
  EXPECT_NE(stalled.status().reason.find("timeout"), std::string::npos);
  EXPECT_NEAR(t, 122.0, 2.0);
  EXPECT_DOUBLE_EQ(stalled.odometry_m(), 0.0);
}

TEST(UgvCore, FailureInjectionIsSeeded) {
  auto outcomes = [](std::uint64_t seed) {
    UgvParams p = params();
    p.failures.seed = seed;
    p.failures.blocked_probability = 0.5;
    UgvCore core = make_core(p);
    std::string out;
    for (int i = 0; i < 12; ++i) {
      const std::string id = std::to_string(i);
      core.submit(core.carrying().empty() ? fetch("f" + id, "c1") : ret("r" + id, "c1"));
      run_until_idle(core, 2.0);
      out += core.status().mission_state == MissionState::Succeeded ? 'S' : 'F';
    }
    return out;
  };
  EXPECT_EQ(outcomes(7), outcomes(7));
  const std::string o = outcomes(7);
  EXPECT_NE(o.find('S'), std::string::npos);
  EXPECT_NE(o.find('F'), std::string::npos);
}

TEST(UgvCore, IrrigatesTheCarriedContainerOnceWithAnEvent) {
  UgvCore core = make_core();
  // Not carried yet: refused.
  core.submit_irrigation("k0", "c1", 0.3);
  run_until_idle(core);
  auto ev = core.take_irrigation_events();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].status, "rejected");

  core.submit(fetch("m1", "c1"));
  run_until_idle(core);
  EXPECT_FALSE(core.submit_irrigation("k1", "c1", 0.3).event.has_value());
  EXPECT_TRUE(core.submit_irrigation("k1", "c1", 0.3).duplicate);
  const double t = run_until_idle(core, 0.5);
  EXPECT_NEAR(t, 60.0 * 0.3 / 2.0, 0.5 + 1e-9);  // pump 2 l/min
  ev = core.take_irrigation_events();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].command_id, "k1");
  EXPECT_EQ(ev[0].status, "applied");
  EXPECT_DOUBLE_EQ(ev[0].volume_l, 0.3);
  const auto dup = core.submit_irrigation("k1", "c1", 0.3);
  EXPECT_TRUE(dup.duplicate);
  ASSERT_TRUE(dup.event.has_value());
  EXPECT_EQ(dup.event->status, "applied");
  run_until_idle(core);
  EXPECT_TRUE(core.take_irrigation_events().empty());

  // An IRRIGATE mission produces an event keyed by its mission id.
  core.submit({"m2", MissionType::Irrigate, "c1", "", 0.2});
  run_until_idle(core);
  ev = core.take_irrigation_events();
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].command_id, "m2");
  EXPECT_EQ(ev[0].status, "applied");
  EXPECT_EQ(core.mission_status("m2")->mission_state, MissionState::Succeeded);

  EXPECT_EQ(core.submit_irrigation("k2", "c1", -1.0).event->status, "rejected");
  EXPECT_EQ(core.submit_irrigation("k3", "zz", 0.1).event->status, "rejected");
}

TEST(UgvCore, WorkstationModeNeedsTheContainerAtTheWorkstation) {
  UgvParams p = params();
  p.irrigation_mode = IrrigationMode::Any;
  UgvCore any = make_core(p);
  any.submit_irrigation("k1", "c2", 0.1);
  run_until_idle(any);
  EXPECT_EQ(any.take_irrigation_events().at(0).status, "applied");

  p.irrigation_mode = IrrigationMode::Workstation;
  UgvCore ws = make_core(p);
  ws.submit(fetch("m1", "c1"));
  ws.submit(ret("m2", "c1"));
  ws.submit(fetch("m3", "c1"));
  run_until_idle(ws);
  ws.submit_irrigation("k1", "c1", 0.1);
  run_until_idle(ws);
  EXPECT_EQ(ws.take_irrigation_events().back().status, "applied");
}

TEST(UgvCore, ReportsProgressAndOdometryWhileDrivingAndBoundsItsQueue) {
  UgvParams p = params();
  p.queue_limit = 2;
  UgvCore core = make_core(p);
  core.submit(fetch("m1", "c1"));
  core.step(10.0);  // 5 m of the 15 m drive (+10 s handling) done
  const Status s = core.status();
  EXPECT_EQ(s.mission_state, MissionState::Active);
  EXPECT_EQ(s.location, "in_transit");
  EXPECT_NEAR(s.progress, 10.0 / 40.0, 1e-9);
  EXPECT_NEAR(s.odometry_m, 5.0, 1e-9);
  core.submit(ret("m2", "c1"));
  core.submit(fetch("m3", "c2"));
  const auto full = core.submit(fetch("m4", "c2"));
  EXPECT_EQ(full.status.mission_state, MissionState::Rejected);
  EXPECT_NE(full.status.reason.find("queue full"), std::string::npos);
  run_until_idle(core);
  EXPECT_EQ(core.mission_status("m2")->mission_state, MissionState::Succeeded);
  EXPECT_EQ(core.mission_status("m3")->mission_state, MissionState::Succeeded);
  EXPECT_EQ(core.carrying(), std::vector<std::string>{"c2"});
  EXPECT_THROW(core.step(-1.0), std::invalid_argument);
}

TEST(UgvConfig, ShippedSectionEqualsTheSchemaDefaults) {
  const auto& schema = ugv_schema();
  const auto file = schema.load_file(std::string(IWM_TEST_CONFIG_DIR) + "/sections/ugv.yaml");
  const auto def = schema.defaults();
  for (const auto& spec : schema.specs()) {
    switch (spec.type) {
      case iwm::common::ParamType::Double:
        EXPECT_EQ(file.get_double(spec.key), def.get_double(spec.key)) << spec.key;
        break;
      case iwm::common::ParamType::Int:
        EXPECT_EQ(file.get_int(spec.key), def.get_int(spec.key)) << spec.key;
        break;
      case iwm::common::ParamType::String:
        EXPECT_EQ(file.get_string(spec.key), def.get_string(spec.key)) << spec.key;
        break;
      default:
        break;
    }
  }
  const auto u = ugv_params_from(file);
  EXPECT_EQ(u.capacity, 1);
  EXPECT_TRUE(u.failures.blocked_slots.empty());
  const auto bad = schema.load_string("ugv:\n  failures:\n    blocked_slots: {a: 1}\n");
  EXPECT_THROW(ugv_params_from(bad), iwm::common::ConfigError);
  EXPECT_THROW(schema.load_string("ugv:\n  capacity: 0\n"), iwm::common::ConfigError);
}

}  // namespace

// A restarted UGV service goes on from where its last mission ended: carrying what it carried,
// so the irrigation and the return of the visit it was serving still work.
TEST(UgvCore, RestoresWhereItWasAfterARestart) {
  UgvCore before = make_core();
  before.submit(fetch("m1", "c1"));
  run_until_idle(before);
  const UgvCore::Where w = before.where();
  EXPECT_EQ(w.place, "workstation");
  ASSERT_EQ(w.carrying, std::vector<std::string>{"c1"});

  UgvCore after = make_core();  // the new process: empty at home
  EXPECT_EQ(after.status().carrying, "");
  ASSERT_FALSE(after.restore(w).has_value());
  EXPECT_EQ(after.status().location, "workstation");
  EXPECT_EQ(after.status().carrying, "c1");
  EXPECT_EQ(after.container_location("c1"), "ugv");
  EXPECT_NEAR(after.odometry_m(), before.odometry_m(), 1e-9);
  ASSERT_FALSE(after.submit_irrigation("i1", "c1", 0.2).event.has_value());
  run_until_idle(after);
  after.submit(ret("m2", "c1"));
  run_until_idle(after);
  EXPECT_EQ(after.status().mission_state, MissionState::Succeeded);
  EXPECT_EQ(after.container_location("c1"), "s1");
  // The return drove from the workstation, not from home: 3 + 4 m.
  EXPECT_NEAR(after.odometry_m(), before.odometry_m() + 7.0, 1e-9);
}

TEST(UgvCore, RefusesAStateThatDoesNotFitTheGreenhouse) {
  UgvCore core = make_core();
  UgvCore::Where w;
  w.place = "nowhere";
  EXPECT_TRUE(core.restore(w).has_value());
  w.place = "s1";
  w.carrying = {"ghost"};
  EXPECT_TRUE(core.restore(w).has_value());
  w.carrying = {"c1", "c2"};  // capacity 1
  EXPECT_TRUE(core.restore(w).has_value());
  EXPECT_EQ(core.status().location, "home");  // unchanged
}

namespace {

// The vehicle comes from the config: the simulated one by default; a name this build lacks is
// refused with the reason (the service then exits non-zero).
TEST(UgvBackendFactory, SimByDefaultAndUnknownRefused) {
  const Greenhouse gh = layout();
  UgvParams p = params();
  const auto b = make_ugv_backend(gh, p);
  EXPECT_NEAR((b->position() - gh.layout.ugv_home).norm(), 0.0, 1e-12);
  EXPECT_EQ(ugv_params_from(ugv_schema().defaults()).backend, "sim");
  p.backend = "amr";
  try {
    make_ugv_backend(gh, p);
    FAIL() << "an unknown vehicle was made";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("ugv.backend 'amr' is not built"), std::string::npos);
  }
}

}  // namespace
