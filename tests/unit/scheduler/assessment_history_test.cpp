// The scheduler's use of the assessment's per-container history (iwm/probe/history.hpp): it
// learns each container's feel/appearance offset from its own visits, and the store keeps it
// over a restart.
#include <gtest/gtest.h>

#include "temp_db.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "iwm/scheduler/scheduler.hpp"

namespace iwm::scheduler {
namespace {

using iwm::testing::temp_db;

// Findings of a container whose feel reads `feel_bias` pp of AWC wetter than the truth, with
// a probe and appearance that read the truth (each with a small deterministic scatter).
VisitFindings findings(const common::ContainerSpec& c, double truth_pct, double feel_bias, int i) {
  const probe::AssessmentParams p;
  const probe::TextureModel& m = p.texture[static_cast<std::size_t>(c.texture)];
  const double wiggle = 2.0 * std::sin(1.7 * i);
  VisitFindings f;
  ProbeEvent pr;
  pr.request_id = "probe";
  pr.quality = "ok";
  pr.vwc = c.wilting_point + (c.field_capacity - c.wilting_point) * (truth_pct + wiggle) / 100.0;
  f.probe = pr;
  SampleEvent s;
  s.request_id = "sample";
  s.status = "ok";
  const double beta = std::log(m.stiffness_dry_n_per_m / m.stiffness_fc_n_per_m);
  const double feel_pct = truth_pct + feel_bias - wiggle;
  // Feel takes the compliance after first contact (soil + robot); the final x_r / F_r also
  // holds the surface offset and must not be used.
  s.soil_compliance_m_per_n =
      1.0 / (m.stiffness_dry_n_per_m * std::exp(-beta * feel_pct / 100.0)) +
      p.robot_compliance_m_per_n;
  s.compliance_m_per_n = s.soil_compliance_m_per_n + 0.004 / 10.0;  // 4 mm offset at 10 N
  f.sample = s;
  SurfaceEvent sf;
  sf.status = "ok";
  sf.lightness = m.lightness_dry - m.lightness_drop_fc * (truth_pct + 0.5 * wiggle) / 100.0;
  sf.reference_lightness = p.reference_white_l;
  sf.soil_pixels = 5000;
  f.surface = sf;
  return f;
}

/// The history alone: the greenhouse-wide refit (which, with one container of a texture, would
/// learn the same bias) is off, so the offsets are what is tested; so is the joint filter (it
/// estimates the biases itself: container_filter_test.cpp), whose place they take when it is
/// off.
SchedulerParams history_only() {
  SchedulerParams p;
  p.refit.enabled = false;
  p.filter.enabled = false;
  return p;
}

TEST(SchedulerHistory, LearnsAContainersFeelOffsetAndKeepsItOverARestart) {
  const std::string path = temp_db("iwm_scheduler_history_test.db");
  const auto gh = common::make_greenhouse(2, 3);
  const common::ContainerSpec c = gh.containers.at(0);
  probe::ContainerOffsets learned;
  {
    Store store(path);
    Scheduler s(gh, history_only(), store);
    EXPECT_EQ(s.offsets(c.id).feel.updates, 0);
    for (int i = 0; i < 25; ++i) {
      const double t = 100.0 + 86400.0 * i;
      const std::string visit = "v" + std::to_string(i);
      s.begin_visit(visit, c.id, t);
      s.assess_and_decide(visit, c.id, findings(c, 30.0 + 2.0 * i, 12.0, i), t);
      s.end_visit(visit, c.id, t + 60.0, "completed", "");
    }
    learned = s.offsets(c.id);
    EXPECT_EQ(learned.feel.updates, 25);
    EXPECT_NEAR(learned.feel.offset_pct, 12.0, 3.0);
    EXPECT_NEAR(learned.appearance.offset_pct, 0.0, 3.0);
    // The other container was never visited: nothing learned.
    EXPECT_EQ(s.offsets(gh.containers.at(1).id).feel.updates, 0);
    // The record says what was removed.
    const auto rows = store.assessments(c.id);
    ASSERT_EQ(rows.size(), 25u);
    const auto first = nlohmann::json::parse(rows.front().detail_json);
    EXPECT_EQ(first["history"]["feel"]["learned_from_visits"], 0);
    EXPECT_TRUE(first["history"]["feel"]["updated"].get<bool>());
    const auto last = nlohmann::json::parse(rows.back().detail_json);
    EXPECT_EQ(last["history"]["feel"]["learned_from_visits"], 24);
    EXPECT_GT(last["history"]["feel"]["offset_pct"].get<double>(), 8.0);
  }
  // Restart: a new scheduler on the same database resumes with what was learned.
  Store store(path);
  EXPECT_EQ(store.schema_version(), Store::kSchemaVersion);
  Scheduler s(gh, history_only(), store);
  const probe::ContainerOffsets& again = s.offsets(c.id);
  EXPECT_DOUBLE_EQ(again.feel.offset_pct, learned.feel.offset_pct);
  EXPECT_DOUBLE_EQ(again.feel.variance_pct2, learned.feel.variance_pct2);
  EXPECT_EQ(again.feel.updates, learned.feel.updates);
  EXPECT_DOUBLE_EQ(again.feel.time_s, learned.feel.time_s);
  EXPECT_DOUBLE_EQ(again.feel.scatter_ratio_sum, learned.feel.scatter_ratio_sum);
  EXPECT_DOUBLE_EQ(again.appearance.offset_pct, learned.appearance.offset_pct);
  EXPECT_EQ(again.appearance.updates, learned.appearance.updates);
}

TEST(SchedulerHistory, TheCorrectionBringsTheMeasuredEstimateOfABiasedContainerCloser) {
  const auto gh = common::make_greenhouse(1, 5);
  const common::ContainerSpec c = gh.containers.at(0);
  Store with_store(":memory:"), without_store(":memory:");
  SchedulerParams off = history_only();
  off.history.enabled = false;
  Scheduler with(gh, history_only(), with_store), without(gh, off, without_store);
  double se_with = 0.0, se_without = 0.0;
  for (int i = 0; i < 30; ++i) {
    const double t = 100.0 + 86400.0 * i, truth = 30.0 + 2.0 * i;
    const std::string visit = "v" + std::to_string(i);
    const VisitFindings f = findings(c, truth, 15.0, i);
    const auto a = with.assess_and_decide(visit, c.id, f, t);
    const auto b = without.assess_and_decide(visit, c.id, f, t);
    if (i == 0) {
      EXPECT_DOUBLE_EQ(a.assessment.available_water_pct, b.assessment.available_water_pct);
    }
    if (i >= 10) {
      se_with += std::pow(a.assessment.modalities[1].raw_pct - truth, 2);
      se_without += std::pow(b.assessment.modalities[1].raw_pct - truth, 2);
    }
  }
  EXPECT_LT(std::sqrt(se_with / 20), 5.0);
  EXPECT_GT(std::sqrt(se_without / 20), 12.0);
  EXPECT_EQ(without.offsets(c.id).feel.updates, 0);
}

// A greenhouse whose soils of one texture are all twice as stiff as the calibration says: the
// per-container offsets are bounded and centred on the greenhouse (a shared bias is left
// alone), the refit of the texture's line takes it, and persists.
TEST(SchedulerRefit, AGreenhouseWideShiftIsLearnedIntoTheTexturesLine) {
  const std::string path = temp_db("iwm_scheduler_refit_test.db");
  const auto all = common::make_greenhouse(24, 7);
  common::Greenhouse gh;
  gh.layout = all.layout;
  for (const auto& c : all.containers) {
    if (c.texture == common::Texture::Medium) gh.containers.push_back(c);
  }
  ASSERT_EQ(gh.containers.size(), 6u);
  SchedulerParams base;
  base.filter.enabled = false;  // the measured-only estimate of the independent fusion
  const auto& m = base.assessment.texture[static_cast<std::size_t>(common::Texture::Medium)];
  const double beta = std::log(m.stiffness_dry_n_per_m / m.stiffness_fc_n_per_m);
  // Twice as stiff: ln k + ln 2, which the calibrated line reads as ln2 / beta drier.
  const double shift_pct = 100.0 * std::log(2.0) / beta;
  SchedulerParams off = base;
  off.refit.enabled = false;
  double se_with = 0.0, se_without = 0.0;
  int n = 0;
  {
    Store with_store(path), without_store(":memory:");
    Scheduler with(gh, base, with_store), without(gh, off, without_store);
    for (int day = 0; day < 12; ++day) {
      for (std::size_t k = 0; k < gh.containers.size(); ++k) {
        const auto& c = gh.containers[k];
        const double t = 100.0 + 86400.0 * day + 600.0 * k, truth = 30.0 + 4.0 * day + k;
        const std::string visit = "v" + std::to_string(day) + "-" + std::to_string(k);
        const VisitFindings f = findings(c, truth, -shift_pct, day + static_cast<int>(k));
        const auto a = with.assess_and_decide(visit, c.id, f, t);
        const auto b = without.assess_and_decide(visit, c.id, f, t);
        if (day >= 6) {
          se_with += std::pow(a.assessment.modalities[1].raw_pct - truth, 2);
          se_without += std::pow(b.assessment.modalities[1].raw_pct - truth, 2);
          ++n;
        }
      }
    }
    EXPECT_LT(std::sqrt(se_with / n), 5.0);
    EXPECT_GT(std::sqrt(se_without / n), 0.5 * shift_pct);
    EXPECT_GT(with.refits().feel[static_cast<std::size_t>(common::Texture::Medium)].updates, 50);
  }
  Store store(path);
  Scheduler again(gh, base, store);
  EXPECT_GT(again.refits().feel[static_cast<std::size_t>(common::Texture::Medium)].updates, 50);
}

// With the drain gauge, a container none of whose refills has overflowed is refilled at its
// visit even when wet (the drainage then measures its sensors' biases); not again while the
// gauge has not answered (a workstation without one), and not once a refill has overflowed.
TEST(SchedulerDrainage, RefillsUntilAnOverflowIsMeasuredButNotWithoutAGauge) {
  const std::string path = temp_db("iwm_scheduler_anchor_refill_test.db");
  const auto gh = common::make_greenhouse(8, 3);
  // The slowest to dry (largest RAW): no visit here is due for a refill by its forecast.
  const common::ContainerSpec c = *std::max_element(
      gh.containers.begin(), gh.containers.end(),
      [](const auto& a, const auto& b) { return a.raw_mm() < b.raw_mm(); });
  Store store(path);
  Scheduler s(gh, SchedulerParams{}, store);
  double t = 3600.0;
  auto visit = [&](const std::string& id, double truth_pct) {
    s.begin_visit(id, c.id, t);
    const VisitRecord r = s.assess_and_decide(id, c.id, findings(c, truth_pct, 0.0, 1), t);
    s.end_visit(id, c.id, t + 60.0, "completed", "");
    t += 6.0 * 3600.0;
    return r;
  };
  auto apply = [&](const std::string& id, double litres) {
    store.upsert_irrigation({id + "/irrigate", id, c.id, litres, "commanded", "", t});
    EXPECT_EQ(s.record_irrigation({id + "/irrigate", id, c.id, litres, "applied", "", t}),
              Scheduler::IrrigationIntake::Applied);
  };
  const VisitRecord first = visit("v1", 97.0);
  ASSERT_GT(first.decision.volume_l, 0.0) << first.decision.reason;
  EXPECT_NE(first.decision.reason.find("no refill of this container has overflowed"),
            std::string::npos)
      << first.decision.reason;
  apply("v1", first.decision.volume_l);
  // No gauge answered: the next wet visit does not refill again.
  const VisitRecord second = visit("v2", 97.0);
  EXPECT_DOUBLE_EQ(second.decision.volume_l, 0.0) << second.decision.reason;
  // The gauge answers: it overflowed, the container is anchored, wet visits leave it alone.
  EXPECT_EQ(s.record_drainage({"v1/irrigate", c.id, 0.05, 0.003, false, t}),
            Scheduler::DrainageIntake::Applied);
  const VisitRecord third = visit("v3", 97.0);
  EXPECT_DOUBLE_EQ(third.decision.volume_l, 0.0) << third.decision.reason;
  // Switched off: a wet first visit is not refilled.
  SchedulerParams off;
  off.drainage.anchor_refill = false;
  Store store2(temp_db("iwm_scheduler_anchor_refill_off_test.db"));
  Scheduler s2(gh, off, store2);
  s2.begin_visit("w1", c.id, 3600.0);
  EXPECT_DOUBLE_EQ(
      s2.assess_and_decide("w1", c.id, findings(c, 97.0, 0.0, 1), 3600.0).decision.volume_l, 0.0);
}

}  // namespace
}  // namespace iwm::scheduler
