#include "iwm/scheduler/ugv_fleet.hpp"

#include "iwm/scheduler/scheduler.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

namespace iwm::scheduler {
namespace {

UgvSighting at(const std::string& ugv, const std::string& where, const std::string& carrying = "",
               bool running = false) {
  return {ugv, where, carrying, running ? "m" : "", running};
}

TEST(UgvFleet, RefusesAnEmptyOrRepeatedFleet) {
  const auto gh = common::make_greenhouse(4, 1);
  EXPECT_THROW(UgvFleet(gh, {{}, 20.0}), std::invalid_argument);
  EXPECT_THROW(UgvFleet(gh, {{"ugv1", "ugv1"}, 20.0}), std::invalid_argument);
  EXPECT_THROW(UgvFleet(gh, {{"ugv1", ""}, 20.0}), std::invalid_argument);
  EXPECT_THROW(UgvFleet(gh, {{"ugv1"}, 0.0}), std::invalid_argument);
}

TEST(UgvFleet, AMemberSilentPastTheTimeoutIsOutOfThePlanUntilItAnswers) {
  const auto gh = common::make_greenhouse(4, 1);
  UgvFleet f(gh, {{"ugv1", "ugv2"}, 10.0});
  EXPECT_TRUE(f.update(0.0).empty());  // nobody heard yet: nobody answers
  EXPECT_FALSE(f.choose(gh.containers[0].slot));
  EXPECT_FALSE(f.observe(at("intruder", "home"), 0.0));  // not a member: nothing kept
  EXPECT_TRUE(f.observe(at("ugv1", "home"), 0.0));
  EXPECT_TRUE(f.observe(at("ugv2", "home"), 0.0));
  auto c = f.update(0.5);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].ugv_id, "ugv1");
  EXPECT_TRUE(c[0].answering);
  EXPECT_EQ(f.answering_ugvs(), (std::vector<std::string>{"ugv1", "ugv2"}));
  EXPECT_FALSE(f.fresh("ugv1"));  // its status came before it was counted in
  f.observe(at("ugv1", "home"), 1.0);
  EXPECT_TRUE(f.fresh("ugv1"));

  // ugv1 goes quiet; ugv2 keeps answering.
  for (double t = 1.0; t <= 12.0; t += 1.0) f.observe(at("ugv2", "home"), t);
  EXPECT_TRUE(f.update(10.9).empty());  // 9.9 s silent: still in
  c = f.update(11.5);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].ugv_id, "ugv1");
  EXPECT_FALSE(c[0].answering);
  EXPECT_GT(c[0].silent_s, 10.0);
  EXPECT_FALSE(f.answering("ugv1"));
  EXPECT_FALSE(f.fresh("ugv1"));
  EXPECT_EQ(f.choose(gh.containers[0].slot), std::optional<std::string>("ugv2"));
  EXPECT_TRUE(f.update(11.6).empty());  // said once

  // Back: in the plan again, and what it says is current from its next status.
  f.observe(at("ugv1", "workstation", "c0002"), 20.0);
  c = f.update(20.1);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_TRUE(c[0].answering);
  EXPECT_EQ(f.carrier("c0002"), std::optional<std::string>("ugv1"));
  EXPECT_EQ(f.carried("ugv1"), (std::vector<std::string>{"c0002"}));
  EXPECT_TRUE(f.carried("ugv2").empty());
  EXPECT_TRUE(f.carried("intruder").empty());
  EXPECT_FALSE(f.carrier("c0001"));
  EXPECT_FALSE(f.fresh("ugv1"));
  f.observe(at("ugv1", "workstation", "c0002"), 20.3);
  EXPECT_TRUE(f.fresh("ugv1"));
}

TEST(UgvFleet, ChoosesAFreeAnsweringMemberNearestTheSlot) {
  const auto gh = common::make_greenhouse(8, 1);
  // The slot farthest from home (Manhattan), and the slot of another container.
  std::string far, near;
  double far_m = -1, near_m = 1e9;
  for (const auto& c : gh.containers) {
    const double d = (gh.layout.slots.at(c.slot) - gh.layout.ugv_home).cwiseAbs().sum();
    if (d > far_m) far_m = d, far = c.slot;
    if (d < near_m) near_m = d, near = c.slot;
  }
  ASSERT_NE(far, near);
  UgvFleet f(gh, {{"ugv1", "ugv2", "ugv3"}, 10.0});
  f.observe(at("ugv1", "home"), 0.0);
  f.observe(at("ugv2", far), 0.0);
  f.observe(at("ugv3", far, "", true), 0.0);  // on a mission: not free
  f.update(0.1);
  EXPECT_EQ(f.choose(far), std::optional<std::string>("ugv2"));   // already there
  EXPECT_EQ(f.choose(far, {"ugv2"}), std::optional<std::string>("ugv1"));
  EXPECT_EQ(f.choose(near), std::optional<std::string>("ugv1"));  // from home
  f.observe(at("ugv1", "workstation", "c0001"), 0.2);             // loaded: not free
  EXPECT_EQ(f.choose(near), std::optional<std::string>("ugv2"));
  EXPECT_FALSE(f.choose(near, {"ugv2"}));
}

// Who has a container: known only when the fleet can tell (every member current, or the
// carrier current).
TEST(UgvFleet, TellsWhoHasAContainerOnlyWhenItCan) {
  const auto gh = common::make_greenhouse(4, 1);
  UgvFleet f(gh, {{"ugv1", "ugv2"}, 10.0});
  const auto speak = [&](double t, const std::string& ugv1_carries) {
    f.observe(at("ugv1", ugv1_carries.empty() ? "home" : "workstation", ugv1_carries), t);
    f.observe(at("ugv2", "home"), t);
    f.update(t);
  };
  EXPECT_FALSE(f.whereabouts("c0001").known);  // nobody heard
  speak(0.0, "c0001");
  EXPECT_FALSE(f.whereabouts("c0001").known);  // heard once: not yet current
  EXPECT_TRUE(f.loads().empty());
  speak(0.5, "c0001");
  auto w = f.whereabouts("c0001");
  EXPECT_TRUE(w.known);
  EXPECT_EQ(w.ugv, "ugv1");
  w = f.whereabouts("c0002");
  EXPECT_TRUE(w.known);
  EXPECT_EQ(w.ugv, "");  // every member current, none carries it: in its slot
  const auto loads = f.loads();
  ASSERT_EQ(loads.size(), 1u);
  EXPECT_EQ(loads[0].container_id, "c0001");
  EXPECT_EQ(loads[0].ugv_id, "ugv1");
  EXPECT_TRUE(loads[0].at_workstation);
  // ugv1 goes silent: what it holds is unknown, and so is whether anyone holds c0002.
  for (double t = 1.0; t <= 12.0; t += 1.0) f.observe(at("ugv2", "home"), t);
  f.update(12.0);
  EXPECT_FALSE(f.whereabouts("c0001").known);
  EXPECT_FALSE(f.whereabouts("c0002").known);
  EXPECT_TRUE(f.loads().empty());
}

// scheduler.fleet.*: the shipped default is one UGV; a malformed list is refused naming the key.
TEST(UgvFleetConfig, ListsTheFleetAndRefusesAMalformedOneNamingTheKey) {
  const auto& schema = scheduler_schema();
  const auto shipped = scheduler_params_from(schema.load_string("scheduler: {}\n"));
  EXPECT_EQ(shipped.fleet.ugvs, (std::vector<std::string>{"ugv1"}));
  const auto two = scheduler_params_from(schema.load_string(
      "scheduler:\n  fleet:\n    ugvs: [ugv1, ugv2]\n    ugv_timeout_s: 5\n"));
  EXPECT_EQ(two.fleet.ugvs, (std::vector<std::string>{"ugv1", "ugv2"}));
  EXPECT_DOUBLE_EQ(two.fleet.ugv_timeout_s, 5.0);
  const auto refused = [&](const std::string& fleet, const std::string& key,
                           const std::string& says) {
    try {
      scheduler_params_from(schema.load_string("scheduler:\n  fleet:\n" + fleet));
      ADD_FAILURE() << "accepted: " << fleet;
    } catch (const common::ConfigError& e) {
      EXPECT_EQ(e.key(), key) << e.what();
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  refused("    ugvs: []\n", "scheduler.fleet.ugvs", "non-empty list");
  refused("    ugvs: ugv1\n", "scheduler.fleet.ugvs", "non-empty list");
  refused("    ugvs: [ugv1, ugv1]\n", "scheduler.fleet.ugvs[1]", "a second time");
  refused("    ugvs: [ugv1, [a]]\n", "scheduler.fleet.ugvs[1]", "ugv_id");
  refused("    ugvs: [ugv1, '']\n", "scheduler.fleet.ugvs[1]", "ugv_id");
  EXPECT_THROW(schema.load_string("scheduler:\n  fleet:\n    ugv_timeout_s: 0\n"),
               common::ConfigError);
}

}  // namespace
}  // namespace iwm::scheduler

namespace iwm::scheduler {
namespace {

// A visit whose UGV was lost during the fetch never had the container: it is due again at
// once (another UGV fetches it), while a failed visit that had it holds off min_revisit_h.
TEST(UgvFleetReplan, AVisitWithoutTheContainerDoesNotHoldOffTheNext) {
  Store store(":memory:");
  Scheduler s(common::make_greenhouse(1, 2), SchedulerParams{}, store);
  const std::string id = s.greenhouse().containers.at(0).id;
  ASSERT_EQ(s.due_now(0.0), std::optional<std::string>(id));  // a newcomer is due at once
  s.begin_visit("v1", id, 0.0);
  s.end_visit("v1", id, 10.0, "failed", "UGV ugv1 stopped answering during the fetch", false);
  EXPECT_EQ(s.due_now(20.0), std::optional<std::string>(id));
  EXPECT_EQ(s.row(id).visits, 0);
  EXPECT_EQ(store.visits(id).at(0).status, "failed");  // on record all the same
  s.begin_visit("v2", id, 20.0);
  s.end_visit("v2", id, 30.0, "failed", "the return failed");
  EXPECT_EQ(s.row(id).visits, 1);
  EXPECT_FALSE(s.due_now(40.0));  // min_revisit_h from the visit that had it
}

}  // namespace
}  // namespace iwm::scheduler
