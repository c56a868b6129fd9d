// Calibration from stored visits against reference samples, the calibration file overlay, and
// the scheduler's intake of irrigation reports (once per command id, finite, as commanded).
#include "iwm/scheduler/calibration.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "iwm/probe/history.hpp"
#include "iwm/scheduler/report.hpp"
#include "iwm/scheduler/scheduler.hpp"
#include "temp_db.hpp"

namespace iwm::scheduler {
namespace {

using common::Texture;

/// A world the calibration does not know: per texture, the probe's resistance is a power law of
/// VWC, the stiffness log-linear in available water and the normalised L* linear in it, each
/// with scatter; the test checks that the fit finds these coefficients again.
struct Truth {
  double r_ref = 2000.0, n = 1.8;            // R = r_ref (theta / 0.25)^-n
  double k_wp = 15000.0, k_fc = 1000.0;      // N/m
  double l_dry = 50.0, dl = 12.0;            // L* (normalised)
};

std::string temp_dir() {
  const auto d = std::filesystem::path(testing::temp_db("calib-dir")).parent_path() / "calib";
  std::filesystem::create_directories(d);
  return d.string();
}

/// Stores `n` visits per container of `gh` with measurements generated from `truth`, and
/// returns the references.
std::vector<ReferenceSample> fill(Store& store, const common::Greenhouse& gh, const Truth& truth,
                                  int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.05, 1.0);
  std::normal_distribution<double> z(0.0, 1.0);
  const probe::AdcFrontEnd fe;
  std::vector<ReferenceSample> refs;
  store.register_containers(gh, WaterState{});
  int k = 0;
  for (const auto& c : gh.containers) {
    for (int i = 0; i < n; ++i, ++k) {
      const double t = 1000.0 * k;
      const double a = u(rng);
      const double vwc = c.wilting_point + a * (c.field_capacity - c.wilting_point);
      const std::string vid = "v" + std::to_string(k);
      store.begin_visit({vid, c.id, t, -1, "running", ""});
      const double r = truth.r_ref * std::pow(vwc / 0.25, -truth.n) * std::exp(0.02 * z(rng));
      store.add_measurement(vid, "probe", vid + "/probe", "ok", t,
                            nlohmann::json{{"raw", fe.counts(r)}}.dump());
      const double k_soil = truth.k_wp * std::exp(-std::log(truth.k_wp / truth.k_fc) * a) *
                            std::exp(0.1 * z(rng));
      store.add_measurement(vid, "sample", vid + "/sample", "ok", t,
                            nlohmann::json{{"soil_compliance_m_per_n", 1.0 / k_soil + 1e-5}}.dump());
      // The camera saw the white patch at 90 instead of 95: L* is measured under that light.
      const double l_norm = truth.l_dry - truth.dl * a + 0.8 * z(rng);
      const double y = probe::luminance_from_lightness(l_norm) *
                       probe::luminance_from_lightness(90.0) / probe::luminance_from_lightness(95.0);
      store.add_measurement(vid, "soil_surface", vid + "/surface", "ok", t,
                            nlohmann::json{{"soil_lightness", probe::lightness_from_luminance(y)},
                                           {"reference_lightness", 90.0},
                                           {"soil_pixels", 5000}}.dump());
      store.add_assessment({vid, c.id, t, 50.0, "50-75", 0.5, "{}"});
      refs.push_back({c.id, t + 30.0, vwc});
    }
  }
  return refs;
}

common::Greenhouse medium_greenhouse(int n) {
  common::Greenhouse gh = common::make_greenhouse(4 * n, 1);
  common::Greenhouse out;
  out.layout = gh.layout;
  for (const auto& c : gh.containers) {
    if (c.texture == Texture::Medium) out.containers.push_back(c);
  }
  return out;
}

TEST(Calibration, RecoversTheModelsOfTheVisitsItIsGiven) {
  Store store(":memory:");
  const auto gh = medium_greenhouse(6);
  const Truth truth;
  const auto refs = fill(store, gh, truth, 10, 3);
  const auto visits = gather_visits(store, gh, refs, 60.0);
  ASSERT_EQ(visits.size(), 60u);
  probe::ReaderParams reader;
  reader.temperature_c = 22.0;
  const auto r = fit_calibration(visits, probe::AssessmentParams{}, probe::HistoryParams{}, reader);
  ASSERT_EQ(r.textures.size(), 1u);
  const auto& tf = r.textures[0];
  EXPECT_EQ(tf.texture, Texture::Medium);
  ASSERT_TRUE(tf.probe_fitted && tf.feel_fitted && tf.appearance_fitted);
  const auto& m = r.assessment.texture[static_cast<std::size_t>(Texture::Medium)];
  EXPECT_NEAR(m.stiffness_dry_n_per_m / truth.k_wp, 1.0, 0.15);
  EXPECT_NEAR(m.stiffness_fc_n_per_m / truth.k_fc, 1.0, 0.15);
  EXPECT_NEAR(m.feel_sigma_log, 0.1, 0.03);
  EXPECT_NEAR(m.lightness_dry, truth.l_dry, 0.8);  // the white patch takes the light out
  EXPECT_NEAR(m.lightness_drop_fc, truth.dl, 1.0);
  EXPECT_NEAR(m.appearance_sigma_l, 0.8, 0.25);
  // The probe's curve from the binned points reproduces the references within their scatter.
  EXPECT_LT(tf.probe.rmse_pct, 4.0);
  EXPECT_NEAR(tf.probe.bias_pct, 0.0, 1.5);
  // 16 bins, plus the fitted curve's points at 0.8 WP and 1.15 FC (the reader's range).
  EXPECT_LE(tf.probe_points.size(), 18u);
  EXPECT_GE(tf.probe_points.size(), 17u);
  const auto h = gh.containers.front();
  EXPECT_NEAR(tf.probe_points.back().vwc, 0.8 * h.wilting_point, 0.02);
  EXPECT_NEAR(tf.probe_points.front().vwc, 1.15 * h.field_capacity, 0.03);
  EXPECT_TRUE(r.probe_sigma_fitted);
  EXPECT_DOUBLE_EQ(r.calibration_temperature_c, 22.0);
  // The other textures keep the current models.
  EXPECT_EQ(r.assessment.texture[0].stiffness_dry_n_per_m,
            probe::AssessmentParams{}.texture[0].stiffness_dry_n_per_m);
}

TEST(Calibration, TooFewVisitsKeepTheCurrentModel) {
  Store store(":memory:");
  const auto gh = medium_greenhouse(1);
  const auto refs = fill(store, gh, Truth{}, 3, 4);
  const auto visits = gather_visits(store, gh, refs, 60.0);
  const auto r = fit_calibration(visits, probe::AssessmentParams{}, probe::HistoryParams{},
                                 probe::ReaderParams{});
  ASSERT_EQ(r.textures.size(), 1u);
  EXPECT_FALSE(r.textures[0].probe_fitted || r.textures[0].feel_fitted ||
               r.textures[0].appearance_fitted);
  EXPECT_NE(calibration_report(r).find("not fitted"), std::string::npos);
}

TEST(Calibration, ReferencesFarFromAVisitAreNotPaired) {
  Store store(":memory:");
  const auto gh = medium_greenhouse(1);
  auto refs = fill(store, gh, Truth{}, 4, 5);
  for (auto& r : refs) r.time_s += 7200.0;
  EXPECT_TRUE(gather_visits(store, gh, refs, 3600.0).empty());
}

TEST(Calibration, ReadReferencesNamesTheLineOfABadRow) {
  const std::string path = temp_dir() + "/refs.csv";
  std::ofstream(path) << "container_id,time_s,vwc\nc1,10,0.2\n# comment\n\nc2,20,abc\n";
  try {
    read_references(path);
    FAIL() << "a bad VWC was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("refs.csv:5"), std::string::npos) << e.what();
  }
  std::ofstream(path) << "c1,10,0.95\n";
  EXPECT_THROW(read_references(path), std::runtime_error);  // VWC out of 0..0.7
  std::ofstream(path) << "container_id,time_s,vwc\nc1,10,0.2\nc2,20.5,0.31\n";
  const auto refs = read_references(path);
  ASSERT_EQ(refs.size(), 2u);
  EXPECT_EQ(refs[1].container_id, "c2");
  EXPECT_DOUBLE_EQ(refs[1].vwc, 0.31);
}

// The file `calibrate` writes is what the scheduler and the probe load through
// `calibration_file`: its values replace the config's and are checked like them.
TEST(Calibration, TheWrittenFileIsLoadedByTheSchedulerAndTheProbe) {
  Store store(":memory:");
  const auto gh = medium_greenhouse(6);
  const auto refs = fill(store, gh, Truth{}, 10, 6);
  const auto r = fit_calibration(gather_visits(store, gh, refs, 60.0), probe::AssessmentParams{},
                                 probe::HistoryParams{}, probe::ReaderParams{});
  const std::string dir = temp_dir();
  std::ofstream(dir + "/cal.yaml") << calibration_yaml(r, "unit test");
  std::ofstream(dir + "/iwm.yaml") << "scheduler:\n  calibration_file: cal.yaml\n"
                                      "probe:\n  calibration_file: cal.yaml\n";
  const auto sp = scheduler_schema().load_file(dir + "/iwm.yaml");
  const auto a = probe::assessment_params_from(sp, "assessment");
  const auto& fitted = r.assessment.texture[static_cast<std::size_t>(Texture::Medium)];
  EXPECT_NEAR(a.texture[static_cast<std::size_t>(Texture::Medium)].stiffness_dry_n_per_m,
              fitted.stiffness_dry_n_per_m, 1e-3 * fitted.stiffness_dry_n_per_m);
  const auto pc = probe::probe_config_from(probe::probe_schema().load_file(dir + "/iwm.yaml"));
  EXPECT_EQ(pc.calibration_points.at(Texture::Medium).size(), r.textures[0].probe_points.size());
  EXPECT_DOUBLE_EQ(pc.reader.calibration_temperature_c, r.calibration_temperature_c);

  // A calibration file that is missing or carries a bad value is refused, naming it.
  std::ofstream(dir + "/iwm.yaml") << "scheduler:\n  calibration_file: nowhere.yaml\n";
  try {
    scheduler_schema().load_file(dir + "/iwm.yaml");
    FAIL() << "a missing calibration file was accepted";
  } catch (const common::ConfigError& e) {
    EXPECT_EQ(e.key(), "scheduler.calibration_file");
    EXPECT_NE(std::string(e.what()).find("nowhere.yaml"), std::string::npos) << e.what();
  }
  std::ofstream(dir + "/bad.yaml") << "scheduler:\n  assessment:\n    probe_sigma_rel: lots\n";
  std::ofstream(dir + "/iwm.yaml") << "scheduler:\n  calibration_file: bad.yaml\n";
  try {
    scheduler_schema().load_file(dir + "/iwm.yaml");
    FAIL() << "a malformed calibration value was accepted";
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("probe_sigma_rel"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
  }
}

// ------------------------------------------------------------- irrigation reports

struct IntakeRig {
  std::string db = testing::temp_db("intake.db");
  common::Greenhouse gh = common::make_greenhouse(2, 3);
  std::string id = gh.containers.at(0).id;
};

TEST(IrrigationIntake, EachCommandIsAssimilatedOnceEvenAcrossARestart) {
  IntakeRig rig;
  double after_first = 0.0;
  {
    Store store(rig.db);
    Scheduler s(rig.gh, SchedulerParams{}, store);
    const double before = s.belief(rig.id).state().depletion_mm;
    store.upsert_irrigation({"v1/irrigate", "v1", rig.id, 0.2, "commanded", "", 10.0});
    using I = Scheduler::IrrigationIntake;
    EXPECT_EQ(s.record_irrigation({"v1/irrigate", "v1", rig.id, 0.2, "applied", "", 11.0}), I::Applied);
    after_first = s.belief(rig.id).state().depletion_mm;
    EXPECT_LT(after_first, before);
    // The same report again (a republished, transient-local sample): on record once.
    EXPECT_EQ(s.record_irrigation({"v1/irrigate", "v1", rig.id, 0.2, "applied", "", 12.0}), I::Duplicate);
    EXPECT_DOUBLE_EQ(s.belief(rig.id).state().depletion_mm, after_first);
  }
  Store store(rig.db);
  Scheduler s(rig.gh, SchedulerParams{}, store);
  EXPECT_DOUBLE_EQ(s.belief(rig.id).state().depletion_mm, after_first);
  EXPECT_EQ(s.record_irrigation({"v1/irrigate", "v1", rig.id, 0.2, "applied", "", 13.0}),
            Scheduler::IrrigationIntake::Duplicate);
  EXPECT_DOUBLE_EQ(s.belief(rig.id).state().depletion_mm, after_first);
}

TEST(IrrigationIntake, NonFiniteExcessiveOrUnknownReportsAreRefusedAndCounted) {
  IntakeRig rig;
  Store store(rig.db);
  Scheduler s(rig.gh, SchedulerParams{}, store);
  const double before = s.belief(rig.id).state().depletion_mm;
  store.upsert_irrigation({"v2/irrigate", "v2", rig.id, 0.1, "commanded", "", 10.0});
  using I = Scheduler::IrrigationIntake;
  EXPECT_EQ(s.record_irrigation({"v2/irrigate", "v2", rig.id, std::nan(""), "applied", "", 11.0}), I::BadVolume);
  EXPECT_EQ(s.record_irrigation({"v2/irrigate", "v2", rig.id, -0.1, "applied", "", 11.0}), I::BadVolume);
  EXPECT_EQ(s.record_irrigation({"v2/irrigate", "v2", rig.id, 5.0, "applied", "", 11.0}), I::BadVolume);
  EXPECT_EQ(s.record_irrigation({"v9/irrigate", "v9", rig.id, 0.1, "applied", "", 11.0}), I::UnknownCommand);
  const std::string other = rig.gh.containers.at(1).id;
  EXPECT_EQ(s.record_irrigation({"v2/irrigate", "v2", other, 0.1, "applied", "", 11.0}), I::UnknownCommand);
  EXPECT_EQ(s.rejected_irrigation_reports(), 5);
  EXPECT_DOUBLE_EQ(s.belief(rig.id).state().depletion_mm, before);
  EXPECT_TRUE(std::isfinite(s.belief(rig.id).state().depletion_mm));
  // A failed report is on record without water; the valid report after it still counts.
  EXPECT_EQ(s.record_irrigation({"v2/irrigate", "v2", rig.id, 0.0, "failed", "pump", 12.0}), I::Recorded);
  EXPECT_DOUBLE_EQ(store.irrigation("v2/irrigate")->volume_l, 0.1);  // what was commanded
  EXPECT_EQ(s.record_irrigation({"v2/irrigate", "v2", rig.id, 0.1, "applied", "", 13.0}), I::Applied);
  EXPECT_LT(s.belief(rig.id).state().depletion_mm, before);
}

// ------------------------------------------------------------- drain gauge readings

TEST(DrainageIntake, OncePerAppliedIrrigationEvenBeforeItsReportAndAcrossARestart) {
  IntakeRig rig;
  using D = Scheduler::DrainageIntake;
  {
    Store store(rig.db);
    Scheduler s(rig.gh, SchedulerParams{}, store);
    store.upsert_irrigation({"v1/irrigate", "v1", rig.id, 0.3, "commanded", "", 10.0});
    // The gauge's reading came before the UGV's report: it waits for it.
    EXPECT_EQ(s.record_drainage({"v1/irrigate", rig.id, 0.05, 0.003, false, 10.5}), D::Waiting);
    EXPECT_FALSE(store.drainage("v1/irrigate").has_value());
    EXPECT_EQ(s.record_irrigation({"v1/irrigate", "v1", rig.id, 0.3, "applied", "", 11.0}),
              Scheduler::IrrigationIntake::Applied);
    const auto d = store.drainage("v1/irrigate");
    ASSERT_TRUE(d.has_value());
    EXPECT_TRUE(d->overflowed);
    // Overflowed: the pot is at field capacity.
    EXPECT_NEAR(s.belief(rig.id).state().depletion_mm, 0.0, 1e-9);
    EXPECT_EQ(s.record_drainage({"v1/irrigate", rig.id, 0.05, 0.003, false, 12.0}), D::Duplicate);
  }
  Store store(rig.db);
  Scheduler s(rig.gh, SchedulerParams{}, store);
  EXPECT_EQ(s.record_drainage({"v1/irrigate", rig.id, 0.07, 0.003, false, 13.0}), D::Duplicate);
  EXPECT_EQ(s.rejected_drainage_reports(), 0);
}

TEST(DrainageIntake, NonFiniteImpossibleOrUnknownReadingsAreRefusedAndCounted) {
  IntakeRig rig;
  Store store(rig.db);
  Scheduler s(rig.gh, SchedulerParams{}, store);
  store.upsert_irrigation({"v2/irrigate", "v2", rig.id, 0.1, "commanded", "", 10.0});
  s.record_irrigation({"v2/irrigate", "v2", rig.id, 0.1, "applied", "", 11.0});
  const double before = s.belief(rig.id).state().depletion_mm;
  using D = Scheduler::DrainageIntake;
  EXPECT_EQ(s.record_drainage({"v2/irrigate", rig.id, std::nan(""), 0.003, false, 12.0}), D::BadValue);
  EXPECT_EQ(s.record_drainage({"v2/irrigate", rig.id, -0.01, 0.003, false, 12.0}), D::BadValue);
  EXPECT_EQ(s.record_drainage({"v2/irrigate", rig.id, 0.5, 0.003, false, 12.0}), D::BadValue);  // > applied
  EXPECT_EQ(s.record_drainage({"v2/irrigate", rig.id, 0.01, std::nan(""), false, 12.0}), D::BadValue);
  EXPECT_EQ(s.record_drainage({"v9/irrigate", rig.id, 0.01, 0.003, false, 12.0}), D::UnknownCommand);
  EXPECT_EQ(s.record_drainage({"v2/irrigate", rig.gh.containers.at(1).id, 0.01, 0.003, false, 12.0}),
            D::UnknownCommand);
  EXPECT_EQ(s.rejected_drainage_reports(), 6);
  EXPECT_DOUBLE_EQ(s.belief(rig.id).state().depletion_mm, before);
  EXPECT_FALSE(store.drainage("v2/irrigate").has_value());
  // No drainage: the pot was not filled, which is a reading too.
  EXPECT_EQ(s.record_drainage({"v2/irrigate", rig.id, 0.0, 0.003, false, 12.0}), D::Applied);
  EXPECT_FALSE(store.drainage("v2/irrigate")->overflowed);
  // Switched off: on record, not used.
  SchedulerParams off;
  off.drainage.enabled = false;
  Store store2(":memory:");
  Scheduler s2(rig.gh, off, store2);
  store2.upsert_irrigation({"v3/irrigate", "v3", rig.id, 0.3, "commanded", "", 10.0});
  s2.record_irrigation({"v3/irrigate", "v3", rig.id, 0.3, "applied", "", 11.0});
  const double d2 = s2.belief(rig.id).state().depletion_mm;
  EXPECT_EQ(s2.record_drainage({"v3/irrigate", rig.id, 0.05, 0.003, false, 12.0}), D::Disabled);
  EXPECT_DOUBLE_EQ(s2.belief(rig.id).state().depletion_mm, d2);
}

// What the overflows showed the sensors scatter by is on record with each drainage, so a
// restarted scheduler assumes no less scatter than the one before it had learned.
TEST(DrainageIntake, TheScatterLearnedFromOverflowsSurvivesARestart) {
  IntakeRig rig;
  const std::array<double, 5> feel_err{-4.0, 2.0, 6.0, -1.0, 3.0};  // sample variance 14.7
  {
    Store store(rig.db);
    for (int k = 0; k < 5; ++k) {
      const std::string cmd = "v" + std::to_string(k) + "/irrigate";
      store.upsert_irrigation({cmd, "v" + std::to_string(k), rig.id, 0.3, "applied", "", 10.0 * k});
      DrainageRow d{cmd, rig.id, 0.05, 0.003, true, 10.0 * k + 1.0};
      ASSERT_TRUE(store.add_drainage(d));
      d.anchor_sigma_pct = 1.0;  // anchors' own variance 1 pp^2
      d.error_pct = {std::nan(""), feel_err[static_cast<std::size_t>(k)], 0.5};
      store.set_drainage_anchor(d);
    }
    const auto a = store.drainage_anchors();
    ASSERT_EQ(a.size(), 5u);
    EXPECT_TRUE(std::isnan(a[0].error_pct[0]));
    EXPECT_DOUBLE_EQ(a[2].error_pct[1], 6.0);
  }
  Store store(rig.db);
  Scheduler s(rig.gh, SchedulerParams{}, store);
  EXPECT_DOUBLE_EQ(s.learned_visit_var_pct2()[0], 0.0);       // probe: never scored
  EXPECT_NEAR(s.learned_visit_var_pct2()[1], 14.7 - 1.0, 1e-9);  // feel
  EXPECT_DOUBLE_EQ(s.learned_visit_var_pct2()[2], 0.0);       // appearance: none beyond the anchors'
  SchedulerParams no_learning;
  no_learning.drainage.learn_scatter = false;
  Scheduler quiet(rig.gh, no_learning, store);
  EXPECT_DOUBLE_EQ(quiet.learned_visit_var_pct2()[1], 0.0);
}

// Each container's per-visit scatter learned from the filter's innovations is on record, so
// a restarted scheduler weighs its sensors as the one before it had learned to.
TEST(InnovationScatter, WhatAContainersInnovationsShowedSurvivesARestart) {
  IntakeRig rig;
  {
    Store store(rig.db);
    store.save_innovation_scatter({rig.id, 2, 12, 0.5, 0.5 * 30.0, 100.0});  // appearance: 30 pp^2
    store.save_innovation_scatter({rig.id, 1, 3, 0.5, 0.5 * 50.0, 100.0});   // feel: too few visits
    store.save_innovation_scatter({"nobody", 2, 50, 1.0, 99.0, 100.0});     // not in the greenhouse
  }
  Store store(rig.db);
  Scheduler s(rig.gh, SchedulerParams{}, store);
  const auto v = s.learned_visit_var_pct2(rig.id);
  EXPECT_DOUBLE_EQ(v[2], 30.0);
  EXPECT_DOUBLE_EQ(v[1], 0.0);
  EXPECT_DOUBLE_EQ(v[0], 0.0);
  EXPECT_DOUBLE_EQ(s.learned_visit_var_pct2(rig.gh.containers.at(1).id)[2], 0.0);
  SchedulerParams off;
  off.filter.learn_scatter = false;
  Scheduler quiet(rig.gh, off, store);
  EXPECT_DOUBLE_EQ(quiet.learned_visit_var_pct2(rig.id)[2], 0.0);
}

// The process noise learned from the visits is on record (meta), so a restarted scheduler
// forecasts as surely as the one before it had learned to; a damaged record falls back to the
// configured prior, and the store's own meta keys cannot be overwritten.
TEST(ProcessNoise, WhatTheVisitsTaughtSurvivesARestart) {
  IntakeRig rig;
  ProcessNoiseLearner taught(SchedulerParams{}.process_noise, 3.0);
  for (int i = 1; i <= 40; ++i) taught.add(i % 3 + 1.0, 0.2 * (i % 3 + 1.0), 1.0);
  ASSERT_NEAR(taught.value(), 0.2, 1e-6);
  {
    Store store(rig.db);
    store.set_meta("process_noise", taught.to_json());
    EXPECT_THROW(store.set_meta("schema_version", "99"), StoreError);
    EXPECT_THROW(store.set_meta("instance", "x"), StoreError);
  }
  {
    Store store(rig.db);
    Scheduler s(rig.gh, SchedulerParams{}, store);
    EXPECT_NEAR(s.process_noise().value(), 0.2, 1e-6);
    EXPECT_NEAR(s.belief(rig.id).process_noise(), 0.2, 1e-6);
    store.set_meta("process_noise", "{\"broken\": true}");
  }
  Store store(rig.db);
  Scheduler s(rig.gh, SchedulerParams{}, store);
  EXPECT_DOUBLE_EQ(s.process_noise().value(), SchedulerParams{}.water.process_noise_mm2_per_day);
  EXPECT_EQ(s.process_noise().samples(), 0);
}

// ------------------------------------------------------------- report with the truth

TEST(Report, ShowsTheWorldsTruthBesideEachAssessmentInSimulation) {
  Store store(":memory:");
  const auto gh = medium_greenhouse(1);
  Scheduler s(gh, SchedulerParams{}, store);
  const std::string id = gh.containers.at(0).id;
  s.begin_visit("v1", id, 1000.0);
  store.add_assessment({"v1", id, 1000.0, 60.0, "50-75", 0.8, "{}"});
  s.end_visit("v1", id, 1100.0, "completed", "");
  const std::string dir = temp_dir();
  std::ofstream(dir + "/truth.csv") << "container_id,time_s,available_water_pct,vwc\n"
                                    << id << ",400,57.5,0.2\n" << id << ",990,55.0,0.2\n";
  const auto truth = read_truth_csv(dir + "/truth.csv");
  ASSERT_EQ(truth.size(), 2u);
  const std::string md = markdown_report(s, store, "t", "", truth);
  EXPECT_NE(md.find("true available water"), std::string::npos) << md;
  EXPECT_NE(md.find("55.0 %"), std::string::npos) << md;
  EXPECT_NE(md.find("+5.0 pp"), std::string::npos) << md;
  EXPECT_NE(md.find("RMSE 5.0 pp"), std::string::npos) << md;
  EXPECT_EQ(markdown_report(s, store, "t").find("true available water"), std::string::npos);
  std::ofstream(dir + "/truth.csv") << "c,1,x\n";
  EXPECT_THROW(read_truth_csv(dir + "/truth.csv"), std::runtime_error);
}

}  // namespace
}  // namespace iwm::scheduler
