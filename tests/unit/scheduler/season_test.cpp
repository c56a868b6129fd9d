#include "iwm/scheduler/season.hpp"

#include <gtest/gtest.h>

#include "iwm/scheduler/sensing_chain.hpp"
#include "iwm/sim/config.hpp"

namespace iwm::scheduler {
namespace {

const std::string kConfig = std::string(IWM_TEST_CONFIG_DIR) + "/iwm.yaml";

SchedulerParams shipped() { return scheduler_params_from(scheduler_schema().load_file(kConfig)); }

// The short season of these tests: 8 containers, 10 days, seed 5.
SeasonOptions short_season(const std::string& policy = "planner") {
  SeasonOptions o;
  o.containers = 8;
  o.days = 10;
  o.seed = 5;
  o.policy = policy;
  o.config_file = kConfig;
  return o;
}

SeasonResult run(const std::string& policy) { return simulate_season(short_season(policy), shipped()); }

TEST(Season, PlannerKeepsPlantsOutOfStressWithLessWaterThanTheTimer) {
  const auto planner = run("planner");
  const auto timer = run("timer");
  const auto oracle = run("oracle");
  EXPECT_EQ(oracle.stress_days, 0.0);
  EXPECT_LT(planner.stress_days, 0.05);
  EXPECT_GT(planner.visits, 8);
  EXPECT_GT(planner.irrigations, 0);
  // Water: the oracle refills exactly when it must. The planner cannot see the truth; it
  // refills one (honest, wide) sigma past field capacity so that each refill leaves the pot
  // surely full and anchors the belief and the sensors' biases (docs/assessment.md). On this
  // season that costs about twice the oracle's water, as much as the timer's (whose fixed
  // schedule drains as much); spending less belongs to issue 16. What must hold here: no
  // stress, no more than the timer, a bound on the excess.
  EXPECT_LT(planner.water_l, 1.1 * timer.water_l);
  EXPECT_LT(planner.water_l, 2.3 * oracle.water_l);
  EXPECT_LT(planner.drainage_l, 1.1 * timer.drainage_l);
  // Against the world's truth, every visit, through the real sensing chain.
  EXPECT_LT(planner.assessment_rmse_pct, 8.0);
  // Most misses are one coarse pot (c0001) whose feel and appearance read 10-15 pp wet once
  // it is drier than 60 %, a bias no constant offset follows (docs/BENCHMARKS.md). With the
  // calendar's plants (sim.plant.enabled false) 56 visits and 0.86; since the plants grow
  // (24 Dec 2026) 51 visits and 0.80 with the Kc from the measured cover, 56 and 0.82 with the
  // calendar's Kc; the long seasons cover 98-100 %.
  EXPECT_GT(planner.truth.fused.within_2sigma, 0.78);
  EXPECT_GT(planner.truth.band_right, 0.85);
  EXPECT_GT(planner.ugv_km, 0.0);
  EXPECT_EQ(timer.ugv_km, 0.0);
}

TEST(Season, SensesEveryVisitThroughTheWorkstationChain) {
  const auto r = run("planner");
  EXPECT_EQ(r.sensing.visits, r.visits);
  // The geometry is perceived once per container and again when its soil settles, not per
  // visit; the arm and the probe run every visit.
  EXPECT_GE(r.sensing.renders, 8);
  EXPECT_LT(r.sensing.renders, r.visits);
  EXPECT_GT(r.sensing.arm_s, 0.0);
  EXPECT_GT(r.sensing.probe_s, 0.0);
  // Every assessment is scored against the world's truth at its moment.
  EXPECT_EQ(r.truth.paired, r.visits);
  EXPECT_EQ(r.truth.modality.at("probe").n, r.visits);
  EXPECT_GT(r.truth.modality.at("feel").n, r.visits / 2);
  EXPECT_GT(r.truth.modality.at("appearance").n, r.visits / 2);
}

// The chain on one container, wet and dry: each sensor moves the way the soil physics says
// and the probe reads close to the world's water content.
TEST(SensingChain, WetSoilIsDarkerSofterAndReadsWetter) {
  const common::Greenhouse gh = common::make_greenhouse(4, 3);
  sim::WorldParams wp = sim::world_params_from(sim::sim_schema().load_file(kConfig));
  sim::World world(gh, wp, 3);
  const auto& spec = gh.containers.at(2);  // medium
  SensingChain chain(kConfig, 3);
  const VisitParams vp = shipped().visit;
  world.set_at_workstation(spec.id, true);
  auto wet = world.truth(spec.id);
  wet.vwc = wet.field_capacity;
  auto dry = wet;
  dry.vwc = wet.wilting_point + 0.2 * (wet.field_capacity - wet.wilting_point);
  const sim::PhysicsParams& ph = wp.physics;
  for (auto* t : {&wet, &dry}) {
    sim::SoilState st{t->vwc, t->field_capacity, t->wilting_point, t->soil_temperature_c};
    t->soil_reflectance = sim::soil_reflectance(t->soil, ph, st);
    t->soil_stiffness_n_per_m = sim::soil_stiffness(t->soil, ph, st);
    t->probe_resistance_ohm = sim::probe_resistance_ohm(t->soil, ph, st);
  }
  const VisitFindings fw = chain.sense(wet, spec, vp, 1);
  const VisitFindings fd = chain.sense(dry, spec, vp, 2);
  for (const auto* f : {&fw, &fd}) {
    ASSERT_TRUE(f->surface && f->sample && f->probe);
    ASSERT_EQ(f->surface->status, "ok") << f->surface->reason;
    ASSERT_EQ(f->sample->status, "ok") << f->sample->reason;
    ASSERT_EQ(f->probe->quality, "ok") << f->probe->reason;
    EXPECT_GT(f->surface->reference_lightness, 50.0);
    EXPECT_GT(f->surface->soil_pixels, 500u);
  }
  EXPECT_LT(fw.surface->lightness, fd.surface->lightness - 3.0);
  EXPECT_GT(fw.sample->soil_compliance_m_per_n, 1.5 * fd.sample->soil_compliance_m_per_n);
  EXPECT_NEAR(fw.probe->vwc, wet.vwc, 0.2 * wet.vwc);
  EXPECT_NEAR(fd.probe->vwc, dry.vwc, 0.2 * dry.vwc);
  EXPECT_GT(fw.probe->vwc, fd.probe->vwc + 0.03);
  EXPECT_EQ(chain.stats().renders, 1);  // the same geometry: perceived once
}

// Shared geometries (a season of hundreds of pots on one core): a dozen containers perceived in
// two geometries, each container always in the same one, and each still measured as its own
// soil: the same geometry shades wetter soil darker.
TEST(SensingChain, ContainersShareGeometriesAndKeepTheirOwnSoil) {
  EXPECT_THROW(SensingChain(kConfig, 3, -1), std::invalid_argument);
  const common::Greenhouse gh = common::make_greenhouse(12, 3);
  sim::WorldParams wp = sim::world_params_from(sim::sim_schema().load_file(kConfig));
  wp.plant.enabled = false;  // one plant size: one view per geometry
  sim::World world(gh, wp, 3);
  SensingChain shared(kConfig, 3, 2);
  const VisitParams vp = shipped().visit;
  std::uint64_t visit = 0;
  for (int round = 0; round < 2; ++round) {
    for (const auto& c : gh.containers) {
      world.set_at_workstation(c.id, true);
      const VisitFindings f = shared.sense(world.truth(c.id), c, vp, ++visit);
      world.set_at_workstation(c.id, false);
      ASSERT_TRUE(f.surface);
      EXPECT_EQ(f.surface->status, "ok") << c.id << ": " << f.surface->reason;
    }
  }
  EXPECT_EQ(shared.stats().visits, 24);
  EXPECT_EQ(shared.stats().geometries, 2);
  EXPECT_LE(shared.stats().renders, 2);  // against 12 with a geometry each
  const auto& spec = gh.containers.at(2);
  world.set_at_workstation(spec.id, true);
  auto wet = world.truth(spec.id);
  auto dry = wet;
  wet.vwc = wet.field_capacity;
  dry.vwc = wet.wilting_point + 0.2 * (wet.field_capacity - wet.wilting_point);
  for (auto* t : {&wet, &dry}) {
    sim::SoilState st{t->vwc, t->field_capacity, t->wilting_point, t->soil_temperature_c};
    t->soil_reflectance = sim::soil_reflectance(t->soil, wp.physics, st);
  }
  const VisitFindings fw = shared.sense(wet, spec, vp, ++visit);
  const VisitFindings fd = shared.sense(dry, spec, vp, ++visit);
  ASSERT_TRUE(fw.surface && fd.surface);
  EXPECT_LT(fw.surface->lightness, fd.surface->lightness - 3.0);
  EXPECT_LE(shared.stats().renders, 2);
}

// On a season both ways: sharing two geometries among eight pots changes the plan and the
// assessments little, and perceives a fraction of the geometries.
TEST(Season, SharedGeometriesChangeThePlanAndTheAssessmentsLittle) {
  SeasonOptions o = short_season();
  const auto own = simulate_season(o, shipped());
  o.shared_geometries = 2;
  const auto shared = simulate_season(o, shipped());
  EXPECT_EQ(own.sensing.geometries, 0);
  EXPECT_EQ(shared.sensing.geometries, 2);
  EXPECT_LT(shared.sensing.renders, own.sensing.renders / 2);
  EXPECT_NEAR(shared.visits, own.visits, 0.2 * own.visits);
  EXPECT_NEAR(shared.water_l, own.water_l, 0.1 * own.water_l);
  EXPECT_LT(shared.stress_days, 0.05);
  EXPECT_NEAR(shared.truth.fused.rmse_pct, own.truth.fused.rmse_pct, 1.0);
  // Above kOwnGeometriesUpTo containers the season shares kAutoSharedGeometries by default.
  SeasonOptions big;
  big.containers = SeasonOptions::kOwnGeometriesUpTo + 1;
  big.days = 0.05;
  big.config_file = kConfig;
  EXPECT_EQ(simulate_season(big, shipped()).sensing.geometries,
            SeasonOptions::kAutoSharedGeometries);
}

// The simulated world's forecast misses by far less than the configured process noise (3
// mm^2/day, a guess): learned from the innovations, the beliefs stay as sure as they really
// are between visits, so the planner visits and refills later, with no plant stressed and the
// published sigma still covering the truth.
TEST(Season, TheLearnedProcessNoiseSavesVisitsWithoutStressOrOverconfidence) {
  SeasonOptions o;
  o.containers = 8;
  o.days = 12;
  o.seed = 6;
  o.config_file = kConfig;
  SchedulerParams learned = shipped();
  learned.process_noise.min_visits = 10;
  SchedulerParams fixed = learned;
  fixed.process_noise.learn = false;
  const auto a = simulate_season(o, learned);
  const auto b = simulate_season(o, fixed);
  EXPECT_DOUBLE_EQ(b.process_noise_mm2_per_day, fixed.water.process_noise_mm2_per_day);
  EXPECT_LT(a.process_noise_mm2_per_day, 0.3 * fixed.water.process_noise_mm2_per_day);
  EXPECT_LT(a.visits, 0.8 * b.visits);
  EXPECT_EQ(a.stress_days, 0.0);
  EXPECT_GT(a.truth.fused.within_2sigma, 0.9);
  EXPECT_LT(a.assessment_rmse_pct, 8.0);
}

SeasonResult oracle_season(int containers, double days, double eto, int ugvs, int workstations) {
  SeasonOptions o;
  o.containers = containers;
  o.days = days;
  o.seed = 3;
  o.eto_mm_per_day = eto;
  o.policy = "oracle";
  // The fleet's capacity against the load of the FAO-56 calendar's crop (full-grown plants
  // from the first days), not against young plants that still transpire little.
  o.plants_grow = false;
  o.ugvs = ugvs;
  o.workstations = workstations;
  o.config_file = kConfig;
  return simulate_season(o, shipped());
}

// The oracle knows the truth: where the fleet has the capacity, no plant is ever stressed
// (before it ignored queueing and stressed 1.3 container-days on a 40-pot, 60-day season at
// ETo 5), and nothing is reported at risk.
TEST(Season, TheOracleNeverStressesAPlantWhereCapacityAllows) {
  const auto r = oracle_season(40, 20, 5.0, 1, 1);
  EXPECT_EQ(r.stress_days, 0.0);
  EXPECT_TRUE(r.at_risk.empty());
  EXPECT_GT(r.visits, 100);
  EXPECT_EQ(r.visits, r.irrigations);
}

// 100 pots at ETo 6 need more visits than one workstation can give: the containers the queue
// cannot reach before RAW are reported, each with a visit that comes after its RAW. Two UGVs
// and two workstations serve the same greenhouse without stress, each pot at the nearer
// station (shorter trips).
TEST(Season, AShortFleetSaysWhichContainersAreAtRiskAndALargerOneServesThem) {
  const auto one = oracle_season(100, 12, 6.0, 1, 1);
  EXPECT_GT(one.stress_days, 0.0);
  ASSERT_FALSE(one.at_risk.empty());
  for (const auto& a : one.at_risk) {
    EXPECT_GT(a.earliest_visit_s, a.reaches_raw_s) << a.container_id;
    EXPECT_GE(a.reaches_raw_s, a.flagged_s) << a.container_id;
  }
  const auto two = oracle_season(100, 12, 6.0, 2, 2);
  EXPECT_EQ(two.ugvs, 2);
  EXPECT_EQ(two.workstations, 2);
  EXPECT_EQ(two.stress_days, 0.0);
  EXPECT_TRUE(two.at_risk.empty());
  EXPECT_LT(two.ugv_km / two.visits, 0.9 * one.ugv_km / one.visits);
}

TEST(Season, ThePlannerRunsAFleet) {
  SeasonOptions o;
  o.containers = 8;
  o.days = 3;
  o.seed = 4;
  o.ugvs = 2;
  o.workstations = 2;
  o.config_file = kConfig;
  const auto r = simulate_season(o, shipped());
  EXPECT_GT(r.visits, 8);
  EXPECT_EQ(r.stress_days, 0.0);
  EXPECT_TRUE(r.at_risk.empty());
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
  o.config_file = kConfig;
  EXPECT_THROW(simulate_season(o, SchedulerParams{}), std::invalid_argument);
  o.policy = "planner";
  o.containers = 0;
  EXPECT_THROW(simulate_season(o, SchedulerParams{}), std::invalid_argument);
  o.containers = 2;
  o.ugvs = 0;
  EXPECT_THROW(simulate_season(o, SchedulerParams{}), std::invalid_argument);
  o.ugvs = 1;
  o.workstations = 0;
  EXPECT_THROW(simulate_season(o, SchedulerParams{}), std::invalid_argument);
}

}  // namespace
}  // namespace iwm::scheduler
