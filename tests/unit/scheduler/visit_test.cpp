#include "iwm/scheduler/visit.hpp"

#include <gtest/gtest.h>

namespace iwm::scheduler {
namespace {

common::ContainerSpec spec() {
  common::ContainerSpec c;
  c.id = "c1";
  c.slot = "A1";
  return c;
}

template <class T>
const T& only(const std::vector<Command>& cmds) {
  EXPECT_EQ(cmds.size(), 1u);
  const T* t = std::get_if<T>(&cmds.at(0));
  if (t == nullptr) throw std::runtime_error("unexpected command type");
  return *t;
}

SurfaceEvent ok_surface(const std::string& id) {
  SurfaceEvent s;
  s.request_id = id;
  s.status = "ok";
  s.target = {0, 0.5, 0.12};
  s.inliers = 1000;
  return s;
}

struct Fixture : ::testing::Test {
  double volume = 0.2;
  int decisions = 0;
  Visit visit{"v1", spec(), VisitParams{}, [this](const VisitFindings&) {
                ++decisions;
                return Decision{volume, "test"};
              }};
};

TEST_F(Fixture, HappyPathRunsEveryStepInOrder) {
  auto fetch = only<MissionCommand>(visit.start(0));
  EXPECT_EQ(fetch.kind, MissionKind::Fetch);
  EXPECT_EQ(fetch.slot, "A1");
  // A status of another mission changes nothing.
  EXPECT_TRUE(visit.on_event(MissionEvent{"other", MissionOutcome::Succeeded, ""}, 1).empty());
  EXPECT_TRUE(visit.on_event(MissionEvent{fetch.mission_id, MissionOutcome::Active, ""}, 1).empty());
  auto cap = only<CaptureCommand>(visit.on_event(MissionEvent{fetch.mission_id, MissionOutcome::Succeeded, ""}, 2));
  EXPECT_EQ(visit.step(), VisitStep::Capture);
  auto sample = only<SampleCommand>(visit.on_event(ok_surface(cap.request_id), 3));
  EXPECT_DOUBLE_EQ(sample.target.y(), 0.5);
  auto probe = only<ProbeCommand>(visit.on_event(HoldEvent{sample.request_id, 0.03}, 4));
  EXPECT_DOUBLE_EQ(probe.insertion_depth_m, 0.03);
  // A second hold notice does not ask the probe twice.
  EXPECT_TRUE(visit.on_event(HoldEvent{sample.request_id, 0.03}, 4.1).empty());
  EXPECT_TRUE(visit.on_event(ProbeEvent{probe.request_id, "ok", "", 0.2, 0.01, 1000, 5000}, 5).empty());
  SampleEvent r;
  r.request_id = sample.request_id;
  r.status = "ok";
  auto irr = only<IrrigateCommand>(visit.on_event(r, 6));
  EXPECT_DOUBLE_EQ(irr.volume_l, 0.2);
  EXPECT_EQ(decisions, 1);
  auto ret = only<MissionCommand>(visit.on_event(IrrigationEvent{irr.command_id, "applied", "", 0.2}, 7));
  EXPECT_EQ(ret.kind, MissionKind::Return);
  EXPECT_TRUE(visit.on_event(MissionEvent{ret.mission_id, MissionOutcome::Succeeded, ""}, 8).empty());
  EXPECT_TRUE(visit.finished());
  EXPECT_EQ(visit.outcome(), "completed");
  EXPECT_DOUBLE_EQ(visit.irrigated_l(), 0.2);
  ASSERT_TRUE(visit.findings().probe);
  EXPECT_DOUBLE_EQ(visit.findings().probe->vwc, 0.2);
}

TEST_F(Fixture, AUgvLostDuringTheFetchFailsTheVisitAndSendsNothingMore) {
  const auto fetch = only<MissionCommand>(visit.start(0));
  visit.lose_vehicle("UGV ugv1 stopped answering during the fetch");
  EXPECT_TRUE(visit.finished());
  EXPECT_EQ(visit.outcome(), "failed");
  EXPECT_EQ(visit.outcome_reason(), "UGV ugv1 stopped answering during the fetch");
  EXPECT_TRUE(visit.vehicle_lost());
  EXPECT_TRUE(visit.pending_id().empty());
  const auto notes = visit.take_notes();
  ASSERT_FALSE(notes.empty());
  EXPECT_EQ(notes.back().step, VisitStep::Fetch);
  EXPECT_TRUE(notes.back().failure);
  // A late success of the lost fetch, or the deadline, sends nothing.
  EXPECT_TRUE(visit.on_event(MissionEvent{fetch.mission_id, MissionOutcome::Succeeded, ""}, 1).empty());
  EXPECT_TRUE(visit.on_tick(1e6).empty());
  EXPECT_EQ(visit.outcome(), "failed");
}

TEST_F(Fixture, PastTheFetchTheContainerIsOnTheUgvAndCannotBeLost) {
  const auto fetch = only<MissionCommand>(visit.start(0));
  only<CaptureCommand>(visit.on_event(MissionEvent{fetch.mission_id, MissionOutcome::Succeeded, ""}, 1));
  EXPECT_THROW(visit.lose_vehicle("gone"), std::logic_error);
  EXPECT_FALSE(visit.vehicle_lost());
  EXPECT_FALSE(visit.finished());
}

TEST_F(Fixture, NoIrrigationGoesStraightHome) {
  volume = 0;
  auto fetch = only<MissionCommand>(visit.start(0));
  auto cap = only<CaptureCommand>(visit.on_event(MissionEvent{fetch.mission_id, MissionOutcome::Succeeded, ""}, 1));
  auto sample = only<SampleCommand>(visit.on_event(ok_surface(cap.request_id), 2));
  SampleEvent r;
  r.request_id = sample.request_id;
  r.status = "ok";
  auto ret = only<MissionCommand>(visit.on_event(r, 3));
  EXPECT_EQ(ret.kind, MissionKind::Return);
}

TEST_F(Fixture, CaptureIsRetriedWithNewIdsThenTheContainerIsReturned) {
  auto fetch = only<MissionCommand>(visit.start(0));
  auto c1 = only<CaptureCommand>(visit.on_event(MissionEvent{fetch.mission_id, MissionOutcome::Succeeded, ""}, 1));
  SurfaceEvent bad;
  bad.request_id = c1.request_id;
  bad.status = "no_plane";
  auto c2 = only<CaptureCommand>(visit.on_event(bad, 2));
  EXPECT_NE(c1.request_id, c2.request_id);
  // A late answer to the first attempt is ignored.
  EXPECT_TRUE(visit.on_event(ok_surface(c1.request_id), 2.5).empty());
  // The second attempt times out, the third fails: give up and bring the container back.
  auto c3 = only<CaptureCommand>(visit.on_tick(2 + VisitParams{}.capture_timeout_s + 1));
  bad.request_id = c3.request_id;
  auto ret = only<MissionCommand>(visit.on_event(bad, 100));
  EXPECT_EQ(ret.kind, MissionKind::Return);
  visit.on_event(MissionEvent{ret.mission_id, MissionOutcome::Succeeded, ""}, 101);
  EXPECT_EQ(visit.outcome(), "abandoned");
  EXPECT_NE(visit.outcome_reason().find("no_plane"), std::string::npos);
  EXPECT_EQ(decisions, 0);
}

TEST_F(Fixture, CaptureAsksForTheConfiguredViews) {
  auto fetch = only<MissionCommand>(visit.start(0));
  auto cap = only<CaptureCommand>(visit.on_event(MissionEvent{fetch.mission_id, MissionOutcome::Succeeded, ""}, 1));
  EXPECT_EQ(cap.views, VisitParams{}.views);
  EXPECT_EQ(cap.views, 3);
  VisitParams one;
  one.views = 1;
  Visit single{"v2", spec(), one, [](const VisitFindings&) { return Decision{0, "test"}; }};
  auto f = only<MissionCommand>(single.start(0));
  EXPECT_EQ(only<CaptureCommand>(single.on_event(MissionEvent{f.mission_id, MissionOutcome::Succeeded, ""}, 1)).views, 1);
}

TEST_F(Fixture, NoClearPathDecidesOnTheAppearanceWithoutASampleOrAnotherCapture) {
  auto fetch = only<MissionCommand>(visit.start(0));
  auto cap = only<CaptureCommand>(visit.on_event(MissionEvent{fetch.mission_id, MissionOutcome::Succeeded, ""}, 1));
  SurfaceEvent covered = ok_surface(cap.request_id);
  covered.status = "no_clear_path";
  covered.reason = "none of 700 targets ... clear";
  covered.lightness = 41.0;
  // Straight to the decision: no SampleCommand, no second CaptureCommand.
  auto irr = only<IrrigateCommand>(visit.on_event(covered, 2));
  EXPECT_DOUBLE_EQ(irr.volume_l, 0.2);
  EXPECT_EQ(decisions, 1);
  ASSERT_TRUE(visit.findings().surface);
  EXPECT_DOUBLE_EQ(visit.findings().surface->lightness, 41.0);
  EXPECT_FALSE(visit.findings().sample);
  auto ret = only<MissionCommand>(visit.on_event(IrrigationEvent{irr.command_id, "applied", "", 0.2}, 3));
  visit.on_event(MissionEvent{ret.mission_id, MissionOutcome::Succeeded, ""}, 4);
  EXPECT_EQ(visit.outcome(), "abandoned");
  EXPECT_NE(visit.outcome_reason().find("no_clear_path"), std::string::npos);
}

TEST_F(Fixture, FailedFetchEndsTheVisitWithoutAReturn) {
  auto f1 = only<MissionCommand>(visit.start(0));
  auto f2 = only<MissionCommand>(visit.on_event(MissionEvent{f1.mission_id, MissionOutcome::Failed, "blocked"}, 1));
  EXPECT_NE(f1.mission_id, f2.mission_id);
  EXPECT_TRUE(visit.on_event(MissionEvent{f2.mission_id, MissionOutcome::Failed, "blocked"}, 2).empty());
  EXPECT_TRUE(visit.finished());
  EXPECT_EQ(visit.outcome(), "failed");
}

TEST_F(Fixture, MissionTimeoutResendsTheSameId) {
  auto f1 = only<MissionCommand>(visit.start(0));
  auto again = only<MissionCommand>(visit.on_tick(VisitParams{}.mission_timeout_s + 1));
  EXPECT_EQ(again.mission_id, f1.mission_id);
}

TEST_F(Fixture, ArmFailureDecidesOnWhatThereIs) {
  auto fetch = only<MissionCommand>(visit.start(0));
  auto cap = only<CaptureCommand>(visit.on_event(MissionEvent{fetch.mission_id, MissionOutcome::Succeeded, ""}, 1));
  auto s1 = only<SampleCommand>(visit.on_event(ok_surface(cap.request_id), 2));
  SampleEvent r;
  r.request_id = s1.request_id;
  r.status = "force_limit";
  auto s2 = only<SampleCommand>(visit.on_event(r, 3));
  EXPECT_NE(s1.request_id, s2.request_id);
  r.request_id = s2.request_id;
  auto irr = only<IrrigateCommand>(visit.on_event(r, 4));
  EXPECT_EQ(decisions, 1);
  EXPECT_FALSE(visit.findings().sample);
  EXPECT_TRUE(visit.findings().surface);
  auto ret = only<MissionCommand>(visit.on_event(IrrigationEvent{irr.command_id, "applied", "", 0.2}, 5));
  visit.on_event(MissionEvent{ret.mission_id, MissionOutcome::Succeeded, ""}, 6);
  EXPECT_EQ(visit.outcome(), "abandoned");
}

TEST_F(Fixture, RejectedIrrigationIsNotRetriedUnderANewId) {
  auto fetch = only<MissionCommand>(visit.start(0));
  auto cap = only<CaptureCommand>(visit.on_event(MissionEvent{fetch.mission_id, MissionOutcome::Succeeded, ""}, 1));
  auto s = only<SampleCommand>(visit.on_event(ok_surface(cap.request_id), 2));
  SampleEvent r;
  r.request_id = s.request_id;
  r.status = "ok";
  auto irr = only<IrrigateCommand>(visit.on_event(r, 3));
  // Timeout: the same id is sent again (the executor deduplicates).
  auto again = only<IrrigateCommand>(visit.on_tick(3 + VisitParams{}.irrigation_timeout_s + 1));
  EXPECT_EQ(again.command_id, irr.command_id);
  auto ret = only<MissionCommand>(visit.on_event(IrrigationEvent{irr.command_id, "rejected", "pump", 0}, 70));
  EXPECT_EQ(ret.kind, MissionKind::Return);
  EXPECT_DOUBLE_EQ(visit.irrigated_l(), 0.0);
}

TEST_F(Fixture, ProbeThatNeverAnswersDoesNotBlockTheVisit) {
  auto fetch = only<MissionCommand>(visit.start(0));
  auto cap = only<CaptureCommand>(visit.on_event(MissionEvent{fetch.mission_id, MissionOutcome::Succeeded, ""}, 1));
  auto s = only<SampleCommand>(visit.on_event(ok_surface(cap.request_id), 2));
  only<ProbeCommand>(visit.on_event(HoldEvent{s.request_id, 0.03}, 3));
  SampleEvent r;
  r.request_id = s.request_id;
  r.status = "ok";
  EXPECT_TRUE(visit.on_event(r, 4).empty());  // waits for the reading
  auto irr = only<IrrigateCommand>(visit.on_tick(1000));
  EXPECT_FALSE(visit.findings().probe);
  (void)irr;
}

TEST_F(Fixture, NonFiniteTargetIsNotSentToTheArm) {
  auto fetch = only<MissionCommand>(visit.start(0));
  auto cap = only<CaptureCommand>(visit.on_event(MissionEvent{fetch.mission_id, MissionOutcome::Succeeded, ""}, 1));
  SurfaceEvent s = ok_surface(cap.request_id);
  s.target.x() = std::nan("");
  only<CaptureCommand>(visit.on_event(s, 2));
}

}  // namespace
}  // namespace iwm::scheduler
