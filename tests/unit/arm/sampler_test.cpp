#include "iwm/arm/sampler.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <tuple>

#include "iwm/arm/sim_backend.hpp"
#include "iwm/arm/simulate.hpp"

namespace iwm::arm {
namespace {

SimOutcome run(const Scenario& s, const SamplerConfig& c = {}, const SimArmParams& a = {}) {
  return run_scenario(s, c, a);
}

Scenario stiffness(double k, double err = 0.0, unsigned seed = 1) {
  Scenario s;
  s.soil_stiffness_n_per_m = k;
  s.surface_error_m = err;
  s.seed = seed;
  return s;
}

// A caller that needs only the result (simulate-season) stops at the retract: the result is the
// one the whole run gives, in fewer steps; the way home changes none of it.
TEST(RunScenario, StoppingAtTheRetractGivesTheWholeRunsResult) {
  for (const char* preset : {"moist", "dry", "rock"}) {
    Scenario s = scenario_preset(preset);
    const SimOutcome whole = run(s);
    s.stop_at_retract = true;
    const SimOutcome part = run(s);
    const SampleResult &a = whole.result, &b = part.result;
    ASSERT_FALSE(a.status.empty()) << preset;
    EXPECT_EQ(a.status, b.status) << preset;
    EXPECT_EQ(a.reason, b.reason) << preset;
    EXPECT_DOUBLE_EQ(a.final_force_n, b.final_force_n) << preset;
    EXPECT_DOUBLE_EQ(a.peak_force_n, b.peak_force_n) << preset;
    EXPECT_DOUBLE_EQ(a.insertion_depth_m, b.insertion_depth_m) << preset;
    EXPECT_DOUBLE_EQ(a.kappa_total_m_per_n, b.kappa_total_m_per_n) << preset;
    EXPECT_DOUBLE_EQ(a.soil_compliance_m_per_n, b.soil_compliance_m_per_n) << preset;
    EXPECT_DOUBLE_EQ(a.settling_time_s, b.settling_time_s) << preset;
    EXPECT_DOUBLE_EQ(whole.true_compliance_m_per_n, part.true_compliance_m_per_n) << preset;
    EXPECT_LT(part.steps, whole.steps) << preset;
  }
}

// One gain set (the defaults) over three decades of stiffness.
class StiffnessSweep : public ::testing::TestWithParam<double> {};

TEST_P(StiffnessSweep, ReachesTheSetForceAndEstimatesTheCompliance) {
  const double k = GetParam();
  const SimOutcome o = run(stiffness(k));
  const SampleResult& r = o.result;
  ASSERT_EQ(r.status, "ok") << r.reason;
  const double Fr = 10.0;
  EXPECT_LE(r.steady_state_error_n, 0.02 * Fr);
  EXPECT_NEAR(r.final_force_n, Fr, 0.02 * Fr);
  EXPECT_NEAR(o.true_final_force_n, Fr, 0.05 * Fr);  // the estimate's residual bias is small
  EXPECT_NEAR(r.soil_compliance_m_per_n, o.true_compliance_m_per_n,
              0.10 * o.true_compliance_m_per_n);
  EXPECT_NEAR(o.true_compliance_m_per_n, 1.0 / k + 1e-5, 1e-3 / k);
  EXPECT_LE(o.true_peak_force_n, 1.2 * Fr);
  EXPECT_GE(r.settling_time_s, 0.0);
  // Settling <= 2 s everywhere, 200 N/m included (5 cm of travel at the stone-safe guard speed).
  EXPECT_LE(r.settling_time_s, 2.0);
  EXPECT_NEAR(r.surface_offset_m, 0.0, 0.002);
  // The trace covers the descent and the hold with the documented fields.
  ASSERT_FALSE(r.trace.empty());
  EXPECT_EQ(r.trace.front().kappa, 0.0);
  EXPECT_GE(r.trace.back().t, 2.0);
}

INSTANTIATE_TEST_SUITE_P(OneGainSet, StiffnessSweep,
                         ::testing::Values(200.0, 500.0, 2000.0, 20000.0, 200000.0));

// Surface estimate off by +-2 cm: the force limit is never exceeded and the first-contact
// detection keeps the soil's compliance apart from the offset.
class SurfaceError : public ::testing::TestWithParam<std::tuple<double, double, double>> {};

TEST_P(SurfaceError, SafeAndSeparatesOffsetFromCompliance) {
  const auto [k, err, stone] = GetParam();
  Scenario s = stiffness(k, err, 3);
  s.stone_depth_m = stone;
  const SamplerConfig c;
  const SimOutcome o = run(s, c);
  const SampleResult& r = o.result;
  EXPECT_TRUE(r.status == "ok" || r.status == "rigid_obstacle") << r.status << ": " << r.reason;
  EXPECT_LT(o.true_peak_force_n, c.force_limit_n);
  EXPECT_LE(o.true_peak_force_n, 1.2 * s.force_n);
  EXPECT_LE(r.peak_force_n, 1.2 * s.force_n);
  EXPECT_NEAR(r.surface_offset_m, -err, 0.002 + 0.002 * (stone > 0 ? 1 : 0));
  if (stone <= 0.0) {
    EXPECT_NEAR(r.soil_compliance_m_per_n, o.true_compliance_m_per_n,
                0.10 * o.true_compliance_m_per_n);
    // The paper's kappa absorbs the offset.
    EXPECT_NEAR(r.kappa_total_m_per_n, o.true_compliance_m_per_n + err / s.force_n,
                0.1 * o.true_compliance_m_per_n + 0.001 / s.force_n);
  }
}

INSTANTIATE_TEST_SUITE_P(PlusMinusTwoCentimetres, SurfaceError,
                         ::testing::Combine(::testing::Values(200.0, 2000.0, 200000.0),
                                            ::testing::Values(-0.02, 0.02),
                                            ::testing::Values(0.0, 0.004)));

class Stone : public ::testing::TestWithParam<double> {};

TEST_P(Stone, EndsAtTheSetForceWithoutPushingOn) {
  Scenario s = scenario_preset("rock");
  s.stone_depth_m = GetParam();
  const SimOutcome o = run(s);
  const SampleResult& r = o.result;
  EXPECT_TRUE(r.status == "rigid_obstacle" || r.status == "ok") << r.reason;
  EXPECT_LE(r.peak_force_n, 1.2 * s.force_n);
  EXPECT_LE(o.true_peak_force_n, 1.2 * s.force_n);
  EXPECT_LE(r.steady_state_error_n, 0.02 * s.force_n);
  // Never deeper than the stone plus the robot's own deflection at F_r.
  EXPECT_LT(r.insertion_depth_m, s.stone_depth_m + 0.0015);
}

INSTANTIATE_TEST_SUITE_P(Depths, Stone, ::testing::Values(0.002, 0.005, 0.008));

TEST(Stone, PeakBoundedOverSoilsDepthsAndSurfaceErrors) {
  // 72 combinations: a stone anywhere from 0.5 mm to 2 cm under soils of 200-20,000 N/m, with
  // the surface estimate off by +-2 cm. The guard alone must keep the peak below 1.2 F_r.
  double worst = 0.0;
  for (double k : {200.0, 1000.0, 5000.0, 20000.0}) {
    for (double depth : {0.0005, 0.001, 0.002, 0.004, 0.008, 0.02}) {
      for (double err : {-0.02, 0.0, 0.02}) {
        Scenario s = stiffness(k, err, 5);
        s.stone_depth_m = depth;
        s.hold_s = 0.5;
        const SimOutcome o = run(s);
        worst = std::max({worst, o.true_peak_force_n, o.result.peak_force_n});
        EXPECT_LE(o.true_peak_force_n, 1.2 * s.force_n) << k << " " << depth << " " << err;
        EXPECT_LE(o.result.steady_state_error_n, 0.02 * s.force_n) << k << " " << depth;
      }
    }
  }
  RecordProperty("worst_peak_n", std::to_string(worst));
}

// The guard scales with F_r: the same stone bound at the smallest, a small and the largest set
// force (F_r = 10 N is the grid above), stones from 0.25 mm to 2.5 cm, surface error +-2 cm.
TEST(Stone, PeakBoundedAtThreeFiveAndTwentyNewtons) {
  int runs = 0;
  unsigned seed = 20;
  for (double force : {3.0, 5.0, 20.0}) {
    for (double k : {200.0, 1000.0, 5000.0, 20000.0}) {
      for (double depth : {0.00025, 0.0015, 0.006, 0.025}) {
        for (double err : {-0.02, 0.02}) {
          Scenario s = stiffness(k, err, ++seed);
          s.stone_depth_m = depth;
          s.force_n = force;
          s.hold_s = 0.5;
          const SimOutcome o = run(s);
          ++runs;
          EXPECT_LE(o.true_peak_force_n, 1.2 * force) << force << " " << k << " " << depth;
          EXPECT_LE(o.result.peak_force_n, 1.2 * force) << force << " " << k << " " << depth;
        }
      }
    }
  }
  EXPECT_EQ(runs, 96);
}

// The detector is noise-aware (least-squares stiffness with its standard error, a minimum
// travel): no false stone on normal soils at 5 N and 10 N, while a real stone is still caught.
TEST(Stone, NoFalseDetectionOnSoilsAtFiveAndTenNewtonsAcrossSeeds) {
  int runs = 0;
  for (double force : {5.0, 10.0}) {
    for (double k : {800.0, 2000.0, 5000.0, 20000.0}) {
      for (SoilModel model : {SoilModel::Linear, SoilModel::DepthHardening, SoilModel::Plastic}) {
        for (unsigned seed = 1; seed <= 8; ++seed) {
          Scenario s = stiffness(k, 0.0, seed);
          s.model = model;
          s.force_n = force;
          s.hold_s = 1.0;
          const SimOutcome o = run(s);
          ++runs;
          EXPECT_EQ(o.result.status, "ok") << o.result.reason << " F_r=" << force << " k=" << k
                                           << " model=" << to_string(model) << " seed=" << seed;
          EXPECT_FALSE(o.result.rigid_obstacle);
        }
      }
    }
  }
  EXPECT_EQ(runs, 192);
}

TEST(Stone, CaughtAtFiveAndTenNewtonsAcrossSeeds) {
  for (double force : {5.0, 10.0}) {
    for (unsigned seed = 1; seed <= 6; ++seed) {
      Scenario s = scenario_preset("rock");  // 1,000 N/m soil
      s.force_n = force;
      s.stone_depth_m = 0.5 * force / 1000.0;  // half way to the set-force depth
      s.seed = seed;
      s.surface_error_m = 0.004 * (static_cast<int>(seed % 3) - 1);
      s.hold_s = 0.5;
      const SimOutcome o = run(s);
      EXPECT_EQ(o.result.status, "rigid_obstacle") << "F_r=" << force << " seed=" << seed;
      EXPECT_LE(o.true_peak_force_n, 1.2 * force) << "F_r=" << force << " seed=" << seed;
      EXPECT_LE(o.result.peak_force_n, 1.2 * force) << "F_r=" << force << " seed=" << seed;
      EXPECT_LT(o.result.insertion_depth_m, s.stone_depth_m + 0.0015);
    }
  }
}

TEST(Stone, DetectedAsRigidObstacleInTheRockScenario) {
  const SimOutcome o = run(scenario_preset("rock"));
  EXPECT_EQ(o.result.status, "rigid_obstacle");
  EXPECT_TRUE(o.result.rigid_obstacle);
  // The soil above the stone keeps its own compliance (1/1000 + robot).
  EXPECT_NEAR(o.result.soil_compliance_m_per_n, 1.01e-3, 0.25e-3);
}

class SoilModels : public ::testing::TestWithParam<SoilModel> {};

TEST_P(SoilModels, ReachTheSetForce) {
  Scenario s = stiffness(2000.0);
  s.model = GetParam();
  const SimOutcome o = run(s);
  EXPECT_EQ(o.result.status, "ok") << o.result.reason;
  EXPECT_LE(o.result.steady_state_error_n, 0.02 * s.force_n);
  EXPECT_LE(o.true_peak_force_n, 1.2 * s.force_n);
  EXPECT_NEAR(o.result.soil_compliance_m_per_n, o.true_compliance_m_per_n,
              0.10 * o.true_compliance_m_per_n);
}

INSTANTIATE_TEST_SUITE_P(All, SoilModels,
                         ::testing::Values(SoilModel::Linear, SoilModel::DepthHardening,
                                           SoilModel::Plastic));

TEST(Sampler, ForceLimitAbortsAndRetracts) {
  SamplerConfig c;
  c.force_limit_n = 11.0;
  c.max_set_force_n = 10.5;
  c.guard_force_ratio = 3.0;  // a deliberately unsafe guard so the limit has to act
  c.guard_stop_time_s = 0.001;
  Scenario s = scenario_preset("rock");
  s.stone_depth_m = 0.002;
  const SimOutcome o = run(s, c);
  EXPECT_EQ(o.result.status, "force_limit") << o.result.reason;
}

TEST(Sampler, WatchdogStopsOnStaleForce) {
  SoilSpec soil;
  soil.surface_z = 0.15;
  SimArm sim(SimArmParams{}, soil);
  const Eigen::Vector3d home(0.0, 0.43, 0.35);
  sim.reset_to(home);
  Sampler sampler(SamplerConfig{});
  sampler.set_home(home);
  sampler.hold_at(home);
  SampleRequest req;
  req.request_id = "w";
  req.target = {0.0, 0.48, 0.15};
  std::string why;
  ASSERT_TRUE(sampler.start(req, sim.measure(), &why)) << why;
  ArmMeasurement m = sim.measure();
  for (int i = 0; i < 20000 && sampler.phase() != Phase::Descend; ++i) {
    m = sim.exchange(sampler.step(m), 1e-3);
  }
  ASSERT_EQ(sampler.phase(), Phase::Descend);
  sim.set_force_stale(true);
  for (int i = 0; i < 200 && sampler.result().status.empty(); ++i) {
    m = sim.exchange(sampler.step(m), 1e-3);
  }
  EXPECT_EQ(sampler.result().status, "watchdog");
  EXPECT_EQ(sampler.phase(), Phase::Retract);
}

TEST(Sampler, CancelRetractsWithStatusCancelled) {
  SoilSpec soil;
  soil.surface_z = 0.15;
  SimArm sim(SimArmParams{}, soil);
  const Eigen::Vector3d home(0.0, 0.43, 0.35);
  sim.reset_to(home);
  Sampler sampler(SamplerConfig{});
  sampler.set_home(home);
  sampler.hold_at(home);
  SampleRequest req;
  req.request_id = "c";
  req.target = {0.0, 0.48, 0.15};
  ASSERT_TRUE(sampler.start(req, sim.measure(), nullptr));
  ArmMeasurement m = sim.measure();
  for (int i = 0; i < 500; ++i) m = sim.exchange(sampler.step(m), 1e-3);
  sampler.cancel();
  for (int i = 0; i < 60000 && sampler.phase() != Phase::Done; ++i) {
    m = sim.exchange(sampler.step(m), 1e-3);
  }
  EXPECT_EQ(sampler.phase(), Phase::Done);
  EXPECT_EQ(sampler.result().status, "cancelled");
  EXPECT_LT((sim.motor_position() - home).norm(), 1e-3);
}

// From an observation pose above the canopy the probe goes sideways at that height, then
// straight down the column above the target (the one the soil-surface service checked), and
// back up the same way (issue 13).
TEST(Sampler, ApproachGoesOverTheCanopyThenStraightDownAndBack) {
  SoilSpec soil;
  soil.surface_z = 0.14;
  SimArm sim(SimArmParams{}, soil);
  const Eigen::Vector3d home(0.0, 0.36, 0.41);  // the 25 cm probe's tip at the observation pose
  sim.reset_to(home);
  SamplerConfig cfg;
  Sampler sampler(cfg);
  sampler.set_home(home);
  sampler.hold_at(home);
  SampleRequest req;
  req.request_id = "over";
  req.target = {0.04, 0.50, 0.14};
  req.force_n = 10.0;
  req.max_depth_m = 0.06;
  req.hold_s = 0.2;
  ASSERT_TRUE(sampler.start(req, sim.measure(), nullptr));
  ArmMeasurement m = sim.measure();
  double worst_low_sideways = 0.0;  // how far below the start height the tip went off the column
  bool descended = false;
  for (int i = 0; i < 120000 && sampler.phase() != Phase::Done; ++i) {
    m = sim.exchange(sampler.step(m), 1e-3);
    const Eigen::Vector3d x = sim.motor_position();
    const double off_column = std::hypot(x.x() - req.target.x(), x.y() - req.target.y());
    if (off_column > 0.002) worst_low_sideways = std::max(worst_low_sideways, home.z() - x.z());
    if (sampler.phase() == Phase::Hold) descended = true;
  }
  EXPECT_EQ(sampler.phase(), Phase::Done);
  EXPECT_EQ(sampler.result().status, "ok") << sampler.result().reason;
  EXPECT_TRUE(descended);
  EXPECT_LT(worst_low_sideways, 0.005) << "the tip moved sideways below the canopy's height";
  EXPECT_LT((sim.motor_position() - home).norm(), 1e-3);
}

TEST(Sampler, RefusesBadRequestsWithAReason) {
  Sampler s(SamplerConfig{});
  SampleRequest ok;
  ok.request_id = "r";
  ok.target = {0.0, 0.48, 0.15};
  EXPECT_FALSE(s.validate(ok).has_value());

  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto expect_refused = [&](SampleRequest r, const std::string& word) {
    const auto why = s.validate(r);
    ASSERT_TRUE(why.has_value()) << word;
    EXPECT_NE(why->find(word), std::string::npos) << *why;
    std::string reason;
    Sampler fresh(SamplerConfig{});
    EXPECT_FALSE(fresh.start(r, ArmMeasurement{}, &reason));
    EXPECT_EQ(reason, *why);
  };
  SampleRequest r = ok;
  r.target.x() = nan;
  expect_refused(r, "not finite");
  r = ok;
  r.force_n = nan;
  expect_refused(r, "not finite");
  r = ok;
  r.force_n = 30.0;
  expect_refused(r, "force_n");
  r = ok;
  r.force_n = 0.0;
  expect_refused(r, "force_n");
  r = ok;
  r.target = {2.0, 0.48, 0.15};
  expect_refused(r, "workspace");
  r = ok;
  r.target = {0.0, 0.48, 0.75};  // the safe point above would leave the box
  expect_refused(r, "workspace");
  r = ok;
  r.max_depth_m = 0.5;
  expect_refused(r, "max_depth_m");
  // The flange's yaw (the soil surface's camera side): within [-pi, pi], finite.
  r = ok;
  r.approach_yaw_rad = 4.0;
  expect_refused(r, "approach_yaw_rad");
  r = ok;
  r.approach_yaw_rad = nan;
  expect_refused(r, "approach_yaw_rad");
  r = ok;
  r.approach_yaw_rad = -M_PI;
  EXPECT_FALSE(s.validate(r).has_value());
  r = ok;
  r.hold_s = -1.0;
  expect_refused(r, "hold_s");
  r = ok;
  r.surface_normal = {1.0, 0.0, 0.2};
  expect_refused(r, "surface_normal");
  r = ok;
  r.request_id.clear();
  expect_refused(r, "request_id");
}

TEST(Sampler, NoContactWithinMaxDepthEndsInWorkspaceStatus) {
  Scenario s = stiffness(2000.0, 0.05);  // estimate 5 cm above the soil
  s.max_depth_m = 0.03;
  const SimOutcome o = run(s);
  EXPECT_EQ(o.result.status, "workspace");
  EXPECT_NE(o.result.reason.find("no contact"), std::string::npos) << o.result.reason;
}

TEST(SimArm, WetterSoilIsSofter) {
  const double dry = soil_stiffness_from_moisture(0.10, 0.10, 0.35);
  const double mid = soil_stiffness_from_moisture(0.22, 0.10, 0.35);
  const double wet = soil_stiffness_from_moisture(0.35, 0.10, 0.35);
  EXPECT_NEAR(dry, 20000.0, 1e-6);
  EXPECT_NEAR(wet, 800.0, 1e-6);
  EXPECT_GT(dry, mid);
  EXPECT_GT(mid, wet);
}

TEST(SimArm, PlasticSoilDoesNotSpringBack) {
  SoilSpec soil;
  soil.model = SoilModel::Plastic;
  soil.stiffness_n_per_m = 1000.0;
  soil.surface_z = 0.1;
  SimArmParams p;
  p.force_noise_n = 0.0;
  SimArm sim(p, soil);
  sim.reset_to({0.0, 0.5, 0.1});
  for (int i = 0; i < 3000; ++i) sim.exchange({0.0, 0.5, 0.09}, 1e-3);
  EXPECT_NEAR(sim.true_force_z(), 10.0, 0.2);
  for (int i = 0; i < 3000; ++i) sim.exchange({0.0, 0.5, 0.095}, 1e-3);
  EXPECT_LT(sim.true_force_z(), 0.01);  // backed off half way: the crater stays
  soil.model = SoilModel::Linear;
  SimArm elastic(p, soil);
  elastic.reset_to({0.0, 0.5, 0.1});
  for (int i = 0; i < 3000; ++i) elastic.exchange({0.0, 0.5, 0.095}, 1e-3);
  EXPECT_NEAR(elastic.true_force_z(), 5.0, 0.2);
}

}  // namespace
}  // namespace iwm::arm
