// Resuming a visit after a scheduler restart: nothing confirmed is repeated, anything sent but
// unconfirmed is re-sent with its own id, and new commands never reuse an old id.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "iwm/scheduler/scheduler.hpp"
#include "iwm/scheduler/store.hpp"
#include "iwm/scheduler/visit.hpp"

namespace iwm::scheduler {
namespace {

using M = VisitRecordSummary::Mission;
using I = VisitRecordSummary::Irrigation;

TEST(ResumePoint, NothingSentStartsWithAFetch) {
  const auto p = resume_point({});
  EXPECT_EQ(p.step, VisitStep::Fetch);
  EXPECT_TRUE(p.resend_id.empty());
}

TEST(ResumePoint, AnUnconfirmedFetchIsResentWithItsId) {
  VisitRecordSummary r;
  r.missions = {{"v1/fetch-1", "fetch", "sent"}};
  const auto p = resume_point(r);
  EXPECT_EQ(p.step, VisitStep::Fetch);
  EXPECT_EQ(p.resend_id, "v1/fetch-1");
}

TEST(ResumePoint, AContainerAtTheWorkstationIsMeasuredAgain) {
  VisitRecordSummary r;
  r.missions = {{"v1/fetch-1", "fetch", "succeeded"}};
  EXPECT_EQ(resume_point(r).step, VisitStep::Capture);
  r.missions.clear();
  r.at_workstation = true;
  EXPECT_EQ(resume_point(r).step, VisitStep::Capture);
}

TEST(ResumePoint, ADecisionIsNeverTakenTwice) {
  VisitRecordSummary r;
  r.missions = {{"v1/fetch-1", "fetch", "succeeded"}};
  r.decided_volume_l = 0.4;
  auto p = resume_point(r);
  EXPECT_EQ(p.step, VisitStep::Irrigate);
  EXPECT_TRUE(p.resend_id.empty());
  EXPECT_DOUBLE_EQ(p.volume_l, 0.4);
  r.decided_volume_l = 0.0;
  p = resume_point(r);
  EXPECT_EQ(p.step, VisitStep::Return);
  EXPECT_TRUE(p.decided);
}

TEST(ResumePoint, AnUnconfirmedIrrigationIsResentNeverReissued) {
  VisitRecordSummary r;
  r.missions = {{"v1/fetch-1", "fetch", "succeeded"}};
  r.decided_volume_l = 0.4;
  r.irrigations = {{"v1/irrigate-5", "commanded", 0.4}};
  auto p = resume_point(r);
  EXPECT_EQ(p.step, VisitStep::Irrigate);
  EXPECT_EQ(p.resend_id, "v1/irrigate-5");
  EXPECT_DOUBLE_EQ(p.volume_l, 0.4);
  EXPECT_DOUBLE_EQ(p.irrigated_l, 0.0);
  r.irrigations[0].status = "applied";
  p = resume_point(r);
  EXPECT_EQ(p.step, VisitStep::Return);
  EXPECT_TRUE(p.resend_id.empty());
  // What was applied before the interruption is the visit's water when it goes on.
  EXPECT_DOUBLE_EQ(p.irrigated_l, 0.4);
  Visit v("v1", common::ContainerSpec{}, VisitParams{}, [](const VisitFindings&) {
    return Decision{0.0, "not asked"};
  });
  v.resume(p, 1, 0.0);
  EXPECT_DOUBLE_EQ(v.irrigated_l(), 0.4);
}

TEST(ResumePoint, AReturnedContainerClosesTheVisit) {
  VisitRecordSummary r;
  r.missions = {{"v1/fetch-1", "fetch", "succeeded"}, {"v1/return-6", "return", "sent"}};
  r.decided_volume_l = 0.0;
  auto p = resume_point(r);
  EXPECT_EQ(p.step, VisitStep::Return);
  EXPECT_EQ(p.resend_id, "v1/return-6");
  r.missions[1].state = "succeeded";
  p = resume_point(r);
  EXPECT_EQ(p.step, VisitStep::Done);
  EXPECT_EQ(p.outcome, "completed");
  r.decided_volume_l.reset();
  EXPECT_EQ(resume_point(r).outcome, "abandoned");
}

common::ContainerSpec spec() {
  common::ContainerSpec c;
  c.id = "c1";
  c.slot = "A1";
  return c;
}

TEST(VisitResume, ResentCommandsKeepTheirIdNewOnesAreTagged) {
  int decisions = 0;
  Visit v("v1", spec(), VisitParams{}, [&](const VisitFindings&) {
    ++decisions;
    return Decision{0.3, "test"};
  });
  ResumePoint p;
  p.step = VisitStep::Irrigate;
  p.resend_id = "v1/irrigate-5";
  p.volume_l = 0.4;
  p.decided = true;
  auto cmds = v.resume(p, 1, 0.0);
  ASSERT_EQ(cmds.size(), 1u);
  const auto& irr = std::get<IrrigateCommand>(cmds[0]);
  EXPECT_EQ(irr.command_id, "v1/irrigate-5");
  EXPECT_DOUBLE_EQ(irr.volume_l, 0.4);
  // The executor answers from its record; the visit goes home with a new, tagged id.
  cmds = v.on_event(IrrigationEvent{"v1/irrigate-5", "applied", "", 0.4}, 1.0);
  ASSERT_EQ(cmds.size(), 1u);
  const auto& ret = std::get<MissionCommand>(cmds[0]);
  EXPECT_EQ(ret.kind, MissionKind::Return);
  EXPECT_EQ(ret.mission_id.rfind("v1/r1.return-", 0), 0u) << ret.mission_id;
  v.on_event(MissionEvent{ret.mission_id, MissionOutcome::Succeeded, ""}, 2.0);
  EXPECT_TRUE(v.finished());
  EXPECT_EQ(v.outcome(), "completed");
  EXPECT_DOUBLE_EQ(v.irrigated_l(), 0.4);
  EXPECT_EQ(decisions, 0);
}

TEST(VisitResume, FromCaptureMeasuresAndDecidesOnce) {
  int decisions = 0;
  Visit v("v1", spec(), VisitParams{}, [&](const VisitFindings&) {
    ++decisions;
    return Decision{0.0, "test"};
  });
  ResumePoint p;
  p.step = VisitStep::Capture;
  auto cmds = v.resume(p, 2, 0.0);
  ASSERT_EQ(cmds.size(), 1u);
  const auto& cap = std::get<CaptureCommand>(cmds[0]);
  EXPECT_EQ(cap.request_id.rfind("v1/r2.capture-", 0), 0u) << cap.request_id;
  SurfaceEvent s;
  s.request_id = cap.request_id;
  s.status = "ok";
  s.target = {0, 0.5, 0.1};
  cmds = v.on_event(s, 1.0);
  const auto& sample = std::get<SampleCommand>(cmds.at(0));
  SampleEvent r;
  r.request_id = sample.request_id;
  r.status = "ok";
  cmds = v.on_event(r, 2.0);
  EXPECT_EQ(decisions, 1);
  const auto& ret = std::get<MissionCommand>(cmds.at(0));
  EXPECT_EQ(ret.kind, MissionKind::Return);
  v.on_event(MissionEvent{ret.mission_id, MissionOutcome::Succeeded, ""}, 3.0);
  EXPECT_EQ(v.outcome(), "completed");
}

TEST(VisitResume, AReturnWithoutADecisionIsAnAbandonedVisit) {
  Visit v("v1", spec(), VisitParams{}, [](const VisitFindings&) { return Decision{}; });
  ResumePoint p;
  p.step = VisitStep::Return;
  auto cmds = v.resume(p, 1, 0.0);
  const auto& ret = std::get<MissionCommand>(cmds.at(0));
  v.on_event(MissionEvent{ret.mission_id, MissionOutcome::Succeeded, ""}, 1.0);
  EXPECT_EQ(v.outcome(), "abandoned");
}

TEST(StoreResume, MissionsDecisionsAndIrrigationsOfOneVisit) {
  Store s(":memory:");
  common::Greenhouse gh;
  common::ContainerSpec c = spec();
  gh.containers = {c};
  s.register_containers(gh, {});
  s.begin_visit({"v1", "c1", 0, -1, "running", ""});
  s.upsert_mission("v1/fetch-1", "v1", "fetch", "c1", "sent", "");
  s.upsert_mission("v2/fetch-1", "v2", "fetch", "c1", "sent", "");
  s.upsert_mission("v1/fetch-1", "v1", "fetch", "c1", "succeeded", "");
  s.upsert_mission("v1/return-4", "v1", "return", "c1", "sent", "");
  const auto m = s.missions("v1");
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].id, "v1/fetch-1");
  EXPECT_EQ(m[0].state, "succeeded");
  EXPECT_EQ(m[1].type, "return");
  EXPECT_FALSE(s.decision("v1"));
  s.add_decision("v1", "c1", 10, true, 0.5, 12, "dry");
  ASSERT_TRUE(s.decision("v1"));
  EXPECT_DOUBLE_EQ(s.decision("v1")->volume_l, 0.5);
  s.upsert_irrigation({"v1/irrigate-3", "v1", "c1", 0.5, "commanded", "", 11});
  s.upsert_irrigation({"v1/irrigate-3", "v1", "c1", 0.5, "applied", "", 11});
  const auto irr = s.visit_irrigations("v1");
  ASSERT_EQ(irr.size(), 1u);
  EXPECT_EQ(irr[0].status, "applied");
  EXPECT_TRUE(s.visit_irrigations("v2").empty());
}

}  // namespace
}  // namespace iwm::scheduler

namespace iwm::scheduler {
namespace {

// Malformed measurements (NaN from a broken sensor, out-of-range appearance) never become a
// NaN belief or a NaN irrigation volume; an unknown container is refused.
TEST(SchedulerInput, MalformedMeasurementsAreNeverAssimilatedAsNaN) {
  Store store(":memory:");
  Scheduler s(common::make_greenhouse(2, 3), SchedulerParams{}, store);
  const std::string id = s.greenhouse().containers.at(0).id;
  VisitFindings f;
  f.probe = ProbeEvent{"v1/probe-1", "ok", "", std::nan(""), std::nan(""), 0, 0};
  SampleEvent sample;
  sample.request_id = "v1/sample-1";
  sample.status = "ok";
  sample.compliance_m_per_n = std::numeric_limits<double>::infinity();
  sample.soil_compliance_m_per_n = std::nan("");
  f.sample = sample;
  SurfaceEvent surface;
  surface.status = "ok";
  surface.lightness = -40.0;
  surface.soil_pixels = 500;
  f.surface = surface;
  s.begin_visit("v1", id, 100.0);
  const VisitRecord rec = s.assess_and_decide("v1", id, f, 100.0);
  EXPECT_TRUE(std::isfinite(rec.assessment.available_water_pct));
  EXPECT_TRUE(std::isfinite(rec.decision.volume_l));
  EXPECT_GE(rec.decision.volume_l, 0.0);
  EXPECT_TRUE(std::isfinite(s.belief(id).state().depletion_mm));
  EXPECT_TRUE(std::isfinite(s.belief(id).sigma_mm()));
  EXPECT_THROW(s.assess_and_decide("v1", "no-such-container", f, 100.0), std::out_of_range);
}

// The irrigation decision looks ahead: a container below the refill threshold is refilled
// anyway when its forecast reaches RAW before the planner may bring it back (min_revisit) with
// its lead; the same reading on a slowly drying day is left alone.
TEST(SchedulerDecision, RefillsBelowTheThresholdWhenRawComesBeforeARevisit) {
  const common::Greenhouse gh = common::make_greenhouse(2, 3);
  const common::ContainerSpec& c = gh.containers.at(0);
  auto decide = [&](double eto_mm_per_day) {
    Store store(":memory:");
    SchedulerParams params;
    params.water.eto_mm_per_day = eto_mm_per_day;
    // The decision alone: the probe reading sets the depletion (the joint filter would weigh a
    // new container's single reading against its wide prior, container_filter_test.cpp).
    params.filter.enabled = false;
    Scheduler s(gh, params, store);
    VisitFindings f;
    ProbeEvent probe;
    probe.request_id = "v1/probe-1";
    probe.quality = "ok";
    // 90 % of the available water: a depletion of 20 % of RAW, below the 30 % threshold.
    probe.vwc = c.wilting_point + 0.9 * (c.field_capacity - c.wilting_point);
    f.probe = probe;
    s.begin_visit("v1", c.id, 100.0);
    return s.assess_and_decide("v1", c.id, f, 100.0);
  };
  const VisitRecord slow = decide(0.5);
  EXPECT_EQ(slow.decision.volume_l, 0.0) << slow.decision.reason;
  EXPECT_NE(slow.decision.reason.find("below"), std::string::npos) << slow.decision.reason;
  const VisitRecord fast = decide(20.0);
  EXPECT_GT(fast.decision.volume_l, 0.0) << fast.decision.reason;
  EXPECT_NE(fast.decision.reason.find("before a revisit"), std::string::npos)
      << fast.decision.reason;
  EXPECT_LT(fast.depletion_after_mm, SchedulerParams{}.irrigate_above_raw_frac * c.raw_mm());
}

}  // namespace
}  // namespace iwm::scheduler
