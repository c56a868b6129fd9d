#include "iwm/sim/world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "iwm/sim/config.hpp"

namespace {

using iwm::common::ContainerSpec;
using iwm::common::Greenhouse;
using iwm::common::Texture;
using iwm::sim::World;
using iwm::sim::WorldParams;

Greenhouse one_container(double planted_day = 0.0, Texture tex = Texture::Medium) {
  Greenhouse gh;
  gh.layout.slots["s1"] = {2.0, 3.0};
  ContainerSpec c;
  c.id = "c1";
  c.slot = "s1";
  c.texture = tex;
  c.planted_day = planted_day;
  gh.containers.push_back(c);
  return gh;
}

WorldParams steady() {
  WorldParams p;
  p.eto_variation = 0.0;
  p.initial_depletion_raw_min = 0.0;
  p.initial_depletion_raw_max = 0.0;
  return p;
}

TEST(CropCoefficient, FollowsTheFao56SweetPepperCurve) {
  iwm::sim::CropParams c;
  EXPECT_DOUBLE_EQ(iwm::sim::crop_coefficient(c, -5.0), 0.60);
  EXPECT_DOUBLE_EQ(iwm::sim::crop_coefficient(c, 10.0), 0.60);
  EXPECT_NEAR(iwm::sim::crop_coefficient(c, 25.0 + 17.5), 0.825, 1e-12);
  EXPECT_DOUBLE_EQ(iwm::sim::crop_coefficient(c, 70.0), 1.05);
  EXPECT_NEAR(iwm::sim::crop_coefficient(c, 110.0), 0.975, 1e-12);
  EXPECT_DOUBLE_EQ(iwm::sim::crop_coefficient(c, 200.0), 0.90);
}

TEST(WaterStress, IsFao56Eq84) {
  EXPECT_DOUBLE_EQ(iwm::sim::water_stress_coefficient(5.0, 20.0, 10.0), 1.0);
  EXPECT_DOUBLE_EQ(iwm::sim::water_stress_coefficient(10.0, 20.0, 10.0), 1.0);
  EXPECT_DOUBLE_EQ(iwm::sim::water_stress_coefficient(15.0, 20.0, 10.0), 0.5);
  EXPECT_DOUBLE_EQ(iwm::sim::water_stress_coefficient(20.0, 20.0, 10.0), 0.0);
}

TEST(World, Et0FollowsTheDiurnalHalfSineAndIntegratesToTheDailyTotal) {
  World w(one_container(), steady(), 1);
  const double h = 3600.0;
  EXPECT_NEAR(w.eto_between(0.0, 86400.0), 4.0, 1e-12);
  EXPECT_DOUBLE_EQ(w.eto_between(0.0, 6.0 * h), 0.0);
  EXPECT_DOUBLE_EQ(w.eto_between(20.0 * h, 24.0 * h), 0.0);
  EXPECT_NEAR(w.eto_between(6.0 * h, 13.0 * h), 2.0, 1e-12);  // symmetric about solar noon
  EXPECT_GT(w.eto_between(12.0 * h, 14.0 * h), w.eto_between(7.0 * h, 9.0 * h));
  EXPECT_NEAR(w.eto_between(0.0, 3.0 * 86400.0), 12.0, 1e-9);
}

TEST(World, EtcIntegratesToKcTimesEt0PerDayWhateverTheStep) {
  for (double dt : {37.0, 600.0, 86400.0}) {
    World w(one_container(0.0), steady(), 1);
    ASSERT_DOUBLE_EQ(w.truth("c1").depletion_mm, 0.0);
    double t = 0.0;
    while (t < 86400.0) {
      const double s = std::min(dt, 86400.0 - t);
      w.step(s);
      t += s;
    }
    const auto tr = w.truth("c1");
    EXPECT_NEAR(tr.et_actual_mm, 0.60 * 4.0, 1e-9) << "dt " << dt;
    EXPECT_NEAR(tr.depletion_mm, 0.60 * 4.0, 1e-9) << "dt " << dt;
  }
  World mid(one_container(-70.0), steady(), 1);  // mid-season: Kc_mid
  mid.step(86400.0);
  EXPECT_NEAR(mid.truth("c1").et_actual_mm, 1.05 * 4.0, 1e-9);
}

TEST(World, StressReducesEtBeyondRaw) {
  World w(one_container(-70.0), steady(), 1);
  w.step(20.0 * 86400.0);
  const auto t = w.truth("c1");
  EXPECT_GT(t.depletion_mm, t.raw_mm);
  EXPECT_LT(t.depletion_mm, t.taw_mm);  // Ks -> 0 as D_r -> TAW: never reaches it
  EXPECT_LT(t.ks, 1.0);
  EXPECT_LT(t.et_actual_mm, 20.0 * 1.05 * 4.0);
  EXPECT_GT(w.totals().stress_days, 0.0);
  EXPECT_GT(w.totals().stress_day_count, 0);
  EXPECT_GE(t.vwc, t.wilting_point);
}

TEST(World, NoStressWhenIrrigatedToFieldCapacity) {
  Greenhouse gh = iwm::common::make_greenhouse(6, 3);
  World w(gh, WorldParams{}, 3);
  const auto r = iwm::sim::run_world(w, 30.0, "refill");
  EXPECT_EQ(r.totals.stress_days, 0.0);
  EXPECT_EQ(r.totals.stress_day_count, 0);
  EXPECT_NEAR(r.totals.drained_l, 0.0, 1e-9);  // refilled exactly to FC: nothing drains
  EXPECT_GT(r.totals.water_applied_l, 0.0);
  // Water balance: what went in left as ET (plus the change of storage).
  double storage_l = 0.0;
  for (const auto& t : w.truths())
    storage_l += gh.find(t.container_id)->litres_for_mm(t.depletion_mm);
  World fresh(gh, WorldParams{}, 3);
  double storage0_l = 0.0;
  for (const auto& t : fresh.truths()) {
    storage0_l += gh.find(t.container_id)->litres_for_mm(t.depletion_mm);
  }
  EXPECT_NEAR(r.totals.water_applied_l - r.totals.drained_l,
              r.totals.et_actual_l + storage0_l - storage_l, 1e-9);

  World dry(gh, WorldParams{}, 3);
  EXPECT_GT(iwm::sim::run_world(dry, 30.0, "none").totals.stress_days, 1.0);
}

TEST(World, DrainsOnlyAboveFieldCapacityAndConvertsLitresToMm) {
  World w(one_container(), steady(), 1);
  const auto& spec = *w.greenhouse().find("c1");
  w.step(3.0 * 86400.0);  // 7.2 mm depleted
  const double d0 = w.truth("c1").depletion_mm;
  ASSERT_NEAR(d0, 7.2, 1e-9);
  const auto a = w.apply_irrigation("c1", spec.litres_for_mm(5.0));
  EXPECT_DOUBLE_EQ(a.drained_l, 0.0);
  EXPECT_NEAR(a.depletion_after_mm, d0 - 5.0, 1e-9);
  EXPECT_NEAR(w.truth("c1").vwc, spec.field_capacity - (d0 - 5.0) / (1000.0 * spec.root_depth_m),
              1e-12);
  const auto b = w.apply_irrigation("c1", spec.litres_for_mm(10.0));
  EXPECT_NEAR(b.drained_l, spec.litres_for_mm(10.0 - (d0 - 5.0)), 1e-12);
  EXPECT_DOUBLE_EQ(w.truth("c1").depletion_mm, 0.0);
  EXPECT_DOUBLE_EQ(w.truth("c1").vwc, spec.field_capacity);
  EXPECT_NEAR(w.totals().water_applied_l, spec.litres_for_mm(15.0), 1e-12);
  EXPECT_NEAR(w.totals().drained_l, b.drained_l, 1e-12);
  EXPECT_NEAR(spec.litres_for_mm(1.0), spec.soil_area_m2(), 1e-15);  // 1 mm on 1 m2 = 1 l
}

TEST(World, RefusesBadInput) {
  World w(one_container(), steady(), 1);
  EXPECT_THROW(w.apply_irrigation("nope", 0.1), std::out_of_range);
  EXPECT_THROW(w.apply_irrigation("c1", -0.1), std::invalid_argument);
  EXPECT_THROW(w.apply_irrigation("c1", std::nan("")), std::invalid_argument);
  EXPECT_THROW(w.step(-1.0), std::invalid_argument);
  EXPECT_THROW(w.truth("nope"), std::out_of_range);
  WorldParams bad;
  bad.sunrise_h = 21.0;
  EXPECT_THROW(World(one_container(), bad, 1), std::invalid_argument);
}

TEST(World, ReproducibleBySeed) {
  Greenhouse gh = iwm::common::make_greenhouse(8, 5);
  WorldParams p;
  p.stone_probability = 0.5;
  World a(gh, p, 42), b(gh, p, 42), c(gh, p, 43);
  for (int i = 0; i < 200; ++i) {
    a.step(1234.0);
    b.step(1234.0);
    c.step(1234.0);
    if (i % 50 == 0) {
      a.apply_irrigation(gh.containers[0].id, 0.2);
      b.apply_irrigation(gh.containers[0].id, 0.2);
      c.apply_irrigation(gh.containers[0].id, 0.2);
    }
  }
  bool any_difference = false;
  for (const auto& id : a.containers()) {
    const auto ta = a.truth(id), tb = b.truth(id), tc = c.truth(id);
    EXPECT_EQ(ta.depletion_mm, tb.depletion_mm);
    EXPECT_EQ(ta.soil_surface_height_m, tb.soil_surface_height_m);
    EXPECT_EQ(ta.stone_depth_m, tb.stone_depth_m);
    EXPECT_EQ(ta.seed, tb.seed);
    any_difference |= ta.depletion_mm != tc.depletion_mm || ta.seed != tc.seed;
  }
  EXPECT_TRUE(any_difference);
  EXPECT_EQ(a.eto_of_day(3), b.eto_of_day(3));
}

TEST(World, DailyEt0VariesAroundTheMean) {
  WorldParams p;
  p.eto_variation = 0.2;
  World w(one_container(), p, 9);
  double sum = 0.0;
  bool varies = false;
  for (long d = 0; d < 400; ++d) {
    sum += w.eto_of_day(d);
    varies |= w.eto_of_day(d) != w.eto_of_day(0);
    EXPECT_GT(w.eto_of_day(d), 0.0);
  }
  EXPECT_TRUE(varies);
  EXPECT_NEAR(sum / 400.0, 4.0, 0.15);
}

TEST(SoilStiffness, FallsMonotonicallyWithMoisture) {
  const iwm::sim::StiffnessParams s{10000.0, 800.0};
  double prev = 1e300;
  for (double vwc = 0.10; vwc <= 0.35; vwc += 0.01) {
    const double k = iwm::sim::soil_stiffness(s, vwc, 0.30, 0.15);
    EXPECT_LE(k, prev);
    prev = k;
  }
  EXPECT_DOUBLE_EQ(iwm::sim::soil_stiffness(s, 0.15, 0.30, 0.15), 10000.0);
  EXPECT_NEAR(iwm::sim::soil_stiffness(s, 0.30, 0.30, 0.15), 800.0, 1e-9);
  EXPECT_NEAR(iwm::sim::soil_stiffness(s, 0.225, 0.30, 0.15), std::sqrt(10000.0 * 800.0), 1e-6);

  for (auto model :
       {WorldParams::StiffnessModel::ProbeSoilModels, WorldParams::StiffnessModel::Table}) {
    WorldParams p = steady();
    p.stiffness_model = model;
    World w(one_container(-70.0, Texture::Fine), p, 1);
    const double wet = w.truth("c1").soil_stiffness_n_per_m;
    double prev_k = wet;
    for (int day = 0; day < 12; ++day) {
      w.step(86400.0);
      const double k = w.truth("c1").soil_stiffness_n_per_m;
      EXPECT_GT(k, prev_k) << "day " << day;
      prev_k = k;
    }
    w.apply_irrigation("c1", 1.0);
    EXPECT_DOUBLE_EQ(w.truth("c1").soil_stiffness_n_per_m, wet);
    if (w.stiffness_model() == WorldParams::StiffnessModel::Table) {
      EXPECT_NEAR(wet, 1500.0, 1e-9);  // the fine texture's wet value
    }
    EXPECT_GE(wet, 200.0);
    EXPECT_LE(prev_k, 200000.0);
  }
}

TEST(World, SoilSurfaceSettlesAndStaysBounded) {
  WorldParams p = steady();
  p.surface_jitter_m = 0.0;
  World w(one_container(), p, 1);
  const double h0 = w.truth("c1").soil_surface_height_m;
  EXPECT_NEAR(h0, 0.18 - 0.02, 1e-12);
  w.step(86400.0);
  const double h1 = w.truth("c1").soil_surface_height_m;
  EXPECT_LT(h1, h0);
  w.apply_irrigation("c1", 0.1);
  EXPECT_LT(w.truth("c1").soil_surface_height_m, h1);
  for (int i = 0; i < 2000; ++i) {
    w.apply_irrigation("c1", 0.01);
    w.step(3600.0);
  }
  const double h = w.truth("c1").soil_surface_height_m;
  EXPECT_GE(h, h0 - p.max_settling_m - 1e-12);
  EXPECT_LT(h, h0 - 0.9 * p.max_settling_m);
}

TEST(World, StonesAndWorkstationFlag) {
  WorldParams p = steady();
  p.stones["c1"] = 0.05;
  World w(one_container(), p, 1);
  EXPECT_DOUBLE_EQ(w.truth("c1").stone_depth_m, 0.05);
  EXPECT_FALSE(w.truth("c1").at_workstation);
  w.set_at_workstation("c1", true);
  EXPECT_TRUE(w.truth("c1").at_workstation);
  EXPECT_EQ(w.truth("c1").texture, "medium");
  World none(one_container(), steady(), 1);
  EXPECT_LE(none.truth("c1").stone_depth_m, 0.0);
}

TEST(SimConfig, ShippedSectionEqualsTheSchemaDefaults) {
  const auto& schema = iwm::sim::sim_schema();
  const auto file = schema.load_file(std::string(IWM_TEST_CONFIG_DIR) + "/sections/sim.yaml");
  const auto def = schema.defaults();
  for (const auto& spec : schema.specs()) {
    switch (spec.type) {
      case iwm::common::ParamType::Double:
        EXPECT_EQ(file.get_double(spec.key), def.get_double(spec.key)) << spec.key;
        break;
      case iwm::common::ParamType::Int:
        EXPECT_EQ(file.get_int(spec.key), def.get_int(spec.key)) << spec.key;
        break;
      case iwm::common::ParamType::DoubleList:
        EXPECT_EQ(file.get_double_list(spec.key), def.get_double_list(spec.key)) << spec.key;
        break;
      default:
        break;
    }
  }
  const auto wp = iwm::sim::world_params_from(file);
  EXPECT_DOUBLE_EQ(wp.eto_mm_per_day, 4.0);
  EXPECT_DOUBLE_EQ(wp.stiffness.at(Texture::Fine).dry_n_per_m, 30000.0);
}

TEST(SimConfig, RejectsBadValuesNamingTheKey) {
  const auto& schema = iwm::sim::sim_schema();
  try {
    schema.load_string("sim:\n  weather:\n    eto_mm_per_day: -1\n");
    FAIL() << "negative ET0 accepted";
  } catch (const iwm::common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("eto_mm_per_day"), std::string::npos) << e.what();
  }
  const auto p = schema.load_string("sim:\n  stones:\n    c3: abc\n");
  try {
    iwm::sim::world_params_from(p);
    FAIL() << "non-numeric stone depth accepted";
  } catch (const iwm::common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("stones.c3"), std::string::npos) << e.what();
  }
}

TEST(DemoGreenhouse, HasFourContainersInFourSlotsWithMixedTextures) {
  const auto gh =
      iwm::common::load_greenhouse(std::string(IWM_TEST_CONFIG_DIR) + "/sections/greenhouse.yaml");
  ASSERT_EQ(gh.containers.size(), 4u);
  std::set<std::string> slots, textures;
  for (const auto& c : gh.containers) {
    slots.insert(c.slot);
    textures.insert(iwm::common::texture_name(c.texture));
    EXPECT_EQ(gh.layout.slots.count(c.slot), 1u) << c.slot;
  }
  EXPECT_EQ(slots.size(), 4u);
  EXPECT_GE(textures.size(), 3u);
  World w(gh, WorldParams{}, 1);
  EXPECT_EQ(w.containers().size(), 4u);
}

}  // namespace
