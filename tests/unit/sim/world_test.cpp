#include "iwm/sim/world.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "iwm/sim/config.hpp"
#include "iwm/sim/soil_physics.hpp"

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

// The configured-ETo weather (no climate), constant, every plant alike, the FAO-56 calendar's
// Kc: exact numbers.
WorldParams steady() {
  WorldParams p;
  p.plant.enabled = false;
  p.climate.enabled = false;
  p.et_factor_sigma = 0.0;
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

TEST(PlantGrowth, LeafAreaIsALogisticOfAgeScaledByVigourAndHeightFollowsIt) {
  iwm::sim::PlantGrowthParams p;
  EXPECT_DOUBLE_EQ(iwm::sim::leaf_area_m2(p, -3.0, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(iwm::sim::leaf_area_m2(p, 0.0, 1.0), 0.0);
  double last = 0.0;
  for (double age = 5.0; age <= 120.0; age += 5.0) {
    const double a = iwm::sim::leaf_area_m2(p, age, 1.0);
    EXPECT_GT(a, last) << age;
    EXPECT_LT(a, p.leaf_area_max_m2);
    last = a;
  }
  EXPECT_NEAR(iwm::sim::leaf_area_m2(p, p.half_growth_age_days, 1.0), 0.5 * p.leaf_area_max_m2,
              0.01 * p.leaf_area_max_m2);
  EXPECT_NEAR(iwm::sim::leaf_area_m2(p, 40.0, 1.4), 1.4 * iwm::sim::leaf_area_m2(p, 40.0, 1.0),
              1e-12);
  const double a = iwm::sim::leaf_area_m2(p, 200.0, 1.0);
  EXPECT_NEAR(iwm::sim::plant_height_m(p, a, 1.0), p.height_max_m, 0.01);
  EXPECT_LT(iwm::sim::plant_height_m(p, 0.25 * a, 1.0), 0.55 * p.height_max_m);
  EXPECT_DOUBLE_EQ(iwm::sim::plant_height_m(p, 0.0, 1.0), 0.0);
}

TEST(PlantGrowth, KcRisesFromTheSubstratesToTheFullCanopysWithLeafArea) {
  iwm::sim::PlantGrowthParams p;
  EXPECT_DOUBLE_EQ(iwm::sim::canopy_crop_coefficient(p, 0.0), p.kc_soil);
  EXPECT_NEAR(iwm::sim::canopy_crop_coefficient(p, 50.0), p.kc_full, 1e-9);
  EXPECT_NEAR(iwm::sim::canopy_crop_coefficient(p, 1.0),
              p.kc_full * (1.0 - std::exp(-0.7)) + p.kc_soil * std::exp(-0.7), 1e-12);
  EXPECT_LT(iwm::sim::canopy_crop_coefficient(p, 1.0), iwm::sim::canopy_crop_coefficient(p, 2.0));
}

TEST(World, PlantsGrowEachAtItsOwnVigourAndTheirLeafAreaDrivesTheEt) {
  Greenhouse gh = one_container(-30.0);
  for (int i = 2; i <= 8; ++i) {
    ContainerSpec c = gh.containers[0];
    c.id = "c" + std::to_string(i);
    gh.containers.push_back(c);
  }
  WorldParams p = steady();
  p.plant.enabled = true;
  World w(gh, p, 7);
  std::set<double> areas;
  for (const auto& c : gh.containers) {
    const auto t = w.truth(c.id);
    EXPECT_GT(t.leaf_area_m2, 0.0);
    EXPECT_NEAR(t.leaf_area_index, t.leaf_area_m2 / c.soil_area_m2(), 1e-12);
    EXPECT_GT(t.plant_height_m, 0.0);
    EXPECT_NEAR(t.kc, iwm::sim::canopy_crop_coefficient(p.plant, t.leaf_area_index), 1e-12);
    areas.insert(t.leaf_area_m2);
  }
  EXPECT_EQ(areas.size(), gh.containers.size());  // plants of the same age differ
  const auto before = w.truth("c1");
  w.step(86400.0);
  const auto after = w.truth("c1");
  EXPECT_GT(after.leaf_area_m2, before.leaf_area_m2);
  EXPECT_GT(after.kc, before.kc);
  // The day's ET lies between the Kc it started and ended with (constant ET0, no stress).
  EXPECT_GT(after.et_actual_mm, before.kc * 4.0 - 1e-9);
  EXPECT_LT(after.et_actual_mm, after.kc * 4.0 + 1e-9);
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

TEST(World, WithItsClimateEvaporatesThePenmanMonteithOfIt) {
  WorldParams p = steady();
  p.climate.enabled = true;
  World w(one_container(0.0), p, 4);
  const double day0 = w.climate().eto_between(0.0, 86400.0);
  EXPECT_DOUBLE_EQ(w.eto_between(0.0, 86400.0), day0);
  EXPECT_DOUBLE_EQ(w.eto_of_day(0), day0);
  EXPECT_GT(day0, 1.0);
  // Each plant its own share: two containers of one world drink differently.
  WorldParams q = p;
  q.et_factor_sigma = 0.2;
  Greenhouse gh = one_container(0.0);
  auto second = gh.containers[0];
  second.id = "c2";
  gh.containers.push_back(second);
  World two(gh, q, 4);
  two.step(86400.0);
  EXPECT_NE(two.truth("c1").depletion_mm, two.truth("c2").depletion_mm);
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

TEST(World, TheLowestAvailableWaterIsTheTruthsLowest) {
  const Greenhouse gh = iwm::common::make_greenhouse(9, 4);
  World w(gh, WorldParams{}, 4);
  for (int day = 0; day < 3; ++day) {
    double lowest = 100.0;
    for (const auto& t : w.truths()) lowest = std::min(lowest, t.available_water_pct);
    EXPECT_DOUBLE_EQ(w.min_available_water_pct(), lowest) << "day " << day;
    w.step(86400.0);
  }
  EXPECT_LT(w.min_available_water_pct(), 100.0);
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
  p.climate.enabled = false;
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

TEST(SoilPhysics, StiffnessRisesAsTheSoilDriesAndReturnsWhenWatered) {
  for (Texture tex : {Texture::Coarse, Texture::ModeratelyCoarse, Texture::Medium, Texture::Fine}) {
    World w(one_container(-70.0, tex), steady(), 1);
    const double wet = w.truth("c1").soil_stiffness_n_per_m;
    double prev_k = wet;
    for (int day = 0; day < 12; ++day) {
      w.step(86400.0);
      const double k = w.truth("c1").soil_stiffness_n_per_m;
      EXPECT_GE(k, prev_k) << "day " << day;
      prev_k = k;
    }
    EXPECT_GT(prev_k, 2.0 * wet) << iwm::common::texture_name(tex);
    w.apply_irrigation("c1", 5.0);  // far beyond field capacity: back to the wet state
    EXPECT_NEAR(w.truth("c1").soil_stiffness_n_per_m, wet, 1e-9 * wet);
    EXPECT_GE(wet, 200.0);
    EXPECT_LE(prev_k, 200000.0);
  }
}

TEST(SoilPhysics, ClaysSwingMoreInStiffnessThanSands) {
  using iwm::sim::SoilState;
  const iwm::sim::PhysicsParams ph;
  auto swing = [&](Texture t) {
    const auto h = iwm::common::typical_hydraulics(t);
    iwm::sim::SoilProperties s;
    s.texture = t;
    s.bulk_density_g_cm3 = iwm::sim::texture_constants(t).bulk_density_ref_g_cm3;
    const double dry = iwm::sim::soil_stiffness(s, ph, {h.wilting_point, h.field_capacity, h.wilting_point, 22.0});
    const double wet = iwm::sim::soil_stiffness(s, ph, {h.field_capacity, h.field_capacity, h.wilting_point, 22.0});
    return dry / wet;
  };
  EXPECT_GT(swing(Texture::Fine), swing(Texture::Medium));
  EXPECT_GT(swing(Texture::Medium), swing(Texture::Coarse));
  EXPECT_GT(swing(Texture::Coarse), 2.0);
}

double luminance(const std::array<double, 3>& rho) {
  return 0.2126 * rho[0] + 0.7152 * rho[1] + 0.0722 * rho[2];
}

TEST(SoilPhysics, SoilDarkensWithWaterAndSaturatesNearFieldCapacity) {
  const iwm::sim::PhysicsParams ph;
  for (Texture t : {Texture::Coarse, Texture::ModeratelyCoarse, Texture::Medium, Texture::Fine}) {
    const auto h = iwm::common::typical_hydraulics(t);
    iwm::sim::SoilProperties s;
    s.texture = t;
    s.organic_matter_pct = iwm::sim::texture_constants(t).organic_matter_ref_pct;
    double prev = 2.0;
    for (double a = 0.0; a <= 1.0001; a += 0.1) {
      const double vwc = h.wilting_point + a * (h.field_capacity - h.wilting_point);
      const auto rho = iwm::sim::soil_reflectance(s, ph, {vwc, h.field_capacity, h.wilting_point, 22.0});
      const double y = luminance(rho);
      EXPECT_LT(y, prev) << iwm::common::texture_name(t) << " a=" << a;
      EXPECT_GT(y, 0.02);
      prev = y;
    }
    // Wetter than field capacity changes less than drying to the wilting point does.
    const auto wp = iwm::sim::soil_reflectance(s, ph, {h.wilting_point, h.field_capacity, h.wilting_point, 22.0});
    const auto fc = iwm::sim::soil_reflectance(s, ph, {h.field_capacity, h.field_capacity, h.wilting_point, 22.0});
    const auto over = iwm::sim::soil_reflectance(s, ph, {1.2 * h.field_capacity, h.field_capacity, h.wilting_point, 22.0});
    EXPECT_LT(luminance(fc) - luminance(over), 0.6 * (luminance(wp) - luminance(fc)));
  }
  // More organic matter: darker; a brighter world (colour_scale): brighter.
  iwm::sim::SoilProperties s;
  const iwm::sim::SoilState st{0.2, 0.27, 0.13, 22.0};
  const double base = luminance(iwm::sim::soil_reflectance(s, ph, st));
  s.organic_matter_pct += 2.0;
  EXPECT_LT(luminance(iwm::sim::soil_reflectance(s, ph, st)), base);
  iwm::sim::PhysicsParams bright = ph;
  bright.colour_scale = 1.2;
  s.organic_matter_pct -= 2.0;
  EXPECT_NEAR(luminance(iwm::sim::soil_reflectance(s, bright, st)), 1.2 * base, 1e-9);
}

TEST(SoilPhysics, ProbeResistanceFallsWithWaterAndWarmth) {
  const iwm::sim::PhysicsParams ph;
  for (Texture t : {Texture::Coarse, Texture::ModeratelyCoarse, Texture::Medium, Texture::Fine}) {
    iwm::sim::SoilProperties s;
    s.texture = t;
    double prev = 1e300;
    for (double vwc = 0.02; vwc <= 0.45; vwc += 0.01) {
      const double r = iwm::sim::probe_resistance_ohm(s, ph, {vwc, 0.3, 0.15, 22.0});
      EXPECT_LT(r, prev);
      EXPECT_TRUE(std::isfinite(r));
      prev = r;
    }
    const double cool = iwm::sim::probe_resistance_ohm(s, ph, {0.2, 0.3, 0.15, 18.0});
    const double warm = iwm::sim::probe_resistance_ohm(s, ph, {0.2, 0.3, 0.15, 28.0});
    EXPECT_GT(cool / warm, 1.15);  // about 2 %/degC
    EXPECT_LT(cool / warm, 1.30);
    // At 25 degC and the mean salinity the texture's reference resistance holds at theta 0.25.
    EXPECT_NEAR(iwm::sim::probe_resistance_ohm(s, ph, {0.25, 0.3, 0.15, 25.0}),
                iwm::sim::texture_constants(t).resistance_ref_ohm, 1e-6 * iwm::sim::texture_constants(t).resistance_ref_ohm);
  }
  // A steeper exponent: the same resistance at theta 0.25, more change away from it.
  iwm::sim::SoilProperties s;
  iwm::sim::PhysicsParams steep = ph;
  steep.probe_exponent_scale = 1.15;
  const double r0 = iwm::sim::probe_resistance_ohm(s, ph, {0.1, 0.3, 0.15, 22.0});
  const double r1 = iwm::sim::probe_resistance_ohm(s, steep, {0.1, 0.3, 0.15, 22.0});
  EXPECT_GT(r1, r0 * 1.05);
}

TEST(SoilPhysics, VisitDrawsChangeOnArrivalOnly) {
  World w(one_container(-70.0), steady(), 3);
  const auto a = w.truth("c1");
  EXPECT_EQ(a.arrivals, 0);
  EXPECT_DOUBLE_EQ(w.truth("c1").light_gain, a.light_gain);
  w.set_at_workstation("c1", true);
  const auto b = w.truth("c1");
  EXPECT_EQ(b.arrivals, 1);
  w.set_at_workstation("c1", true);  // still there: the same visit
  EXPECT_EQ(w.truth("c1").arrivals, 1);
  EXPECT_DOUBLE_EQ(w.truth("c1").soil_stiffness_n_per_m, b.soil_stiffness_n_per_m);
  EXPECT_NE(b.light_gain, a.light_gain);
  EXPECT_NE(b.soil_stiffness_n_per_m, a.soil_stiffness_n_per_m);
  w.set_at_workstation("c1", false);
  w.set_at_workstation("c1", true);
  EXPECT_EQ(w.truth("c1").arrivals, 2);
  // Persistent properties stay.
  EXPECT_DOUBLE_EQ(w.truth("c1").soil.organic_matter_pct, a.soil.organic_matter_pct);
}

TEST(SoilPhysics, ContainersOfOneTextureDiffer) {
  Greenhouse gh;
  for (int i = 0; i < 8; ++i) {
    ContainerSpec c;
    c.id = "c" + std::to_string(i);
    c.slot = "s" + std::to_string(i);
    gh.layout.slots[c.slot] = {1.0 * i, 0.0};
    gh.containers.push_back(c);
  }
  World w(gh, steady(), 5);
  std::set<double> om, density, ec;
  for (const auto& t : w.truths()) {
    om.insert(t.soil.organic_matter_pct);
    density.insert(t.soil.bulk_density_g_cm3);
    ec.insert(t.soil.pore_water_ec_ds_per_m);
  }
  EXPECT_EQ(om.size(), 8u);
  EXPECT_EQ(density.size(), 8u);
  EXPECT_EQ(ec.size(), 8u);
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
  EXPECT_DOUBLE_EQ(wp.physics.light_gain, 0.9);
  EXPECT_DOUBLE_EQ(wp.physics.stiffness_scale, 1.0);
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
