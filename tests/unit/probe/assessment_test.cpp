#include "iwm/probe/assessment.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "iwm/probe/commands.hpp"
#include "iwm/probe/soil_models.hpp"
#include "iwm/probe/synthetic.hpp"

namespace iwm::probe {
namespace {

const Texture kTextures[] = {Texture::Coarse, Texture::ModeratelyCoarse, Texture::Medium,
                             Texture::Fine};

VisitFeatures base(Texture t) {
  VisitFeatures f;
  f.texture = t;
  const auto h = common::typical_hydraulics(t);
  f.field_capacity = h.field_capacity;
  f.wilting_point = h.wilting_point;
  return f;
}

// Each modality alone, fed the world's noiseless truth, recovers the true available water to
// within its calibration error (the inverse coefficients are fitted on noisy simulated visits,
// so a little off). The assessment is the posterior mean on 0..100 (truncated Gaussian).
TEST(Assessment, EachModalityAloneRecoversKnownAvailableWater) {
  for (Texture t : kTextures) {
    for (double a : {0.1, 0.4, 0.6, 0.9}) {
      VisitFeatures f = base(t);
      f.probe = ProbeFeature{vwc_from_available_water(a, f.field_capacity, f.wilting_point)};
      Assessment p = assess(f);
      EXPECT_NEAR(p.modalities[0].raw_pct, 100 * a, 1e-9);
      EXPECT_NEAR(p.available_water_pct, truncated_mean(100 * a, p.sigma_pct), 1e-9);
      EXPECT_TRUE(p.modalities[0].valid);

      VisitFeatures g = base(t);
      // The arm measures soil and robot in series; the assessment subtracts the robot's part.
      g.feel = FeelFeature{1.0 / expected_stiffness_n_per_m(t, a) +
                           AssessmentParams().robot_compliance_m_per_n};
      Assessment q = assess(g);
      EXPECT_NEAR(q.modalities[1].raw_pct, 100 * a, 6.0) << common::texture_name(t) << " " << a;
      EXPECT_LT(std::abs(q.modalities[1].raw_pct - 100 * a), q.modalities[1].sigma_pct);
      EXPECT_TRUE(q.modalities[1].valid);
      EXPECT_FALSE(q.modalities[0].valid);

      VisitFeatures h = base(t);
      AppearanceFeature ap;
      ap.lightness = expected_lightness(t, a);
      h.appearance = ap;
      Assessment r = assess(h);
      EXPECT_NEAR(r.modalities[2].raw_pct, 100 * a, 5.0) << common::texture_name(t) << " " << a;
      EXPECT_LT(std::abs(r.modalities[2].raw_pct - 100 * a), r.modalities[2].sigma_pct);
      EXPECT_TRUE(r.modalities[2].valid);
    }
  }
}

double rmse(const std::vector<double>& e) {
  double s = 0.0;
  for (double x : e) s += x * x;
  return std::sqrt(s / static_cast<double>(e.size()));
}

TEST(Assessment, FusionBeatsEverySingleModalityOnSeededVisits) {
  const ProbeConfig cfg = probe_config_from(probe_schema().defaults());
  SyntheticVisitParams sp;
  sp.seed = 42;
  const auto visits = make_synthetic_visits(400, sp, cfg);
  std::vector<double> e_fused, e_mod[3];
  int band_ok = 0;
  for (const auto& v : visits) {
    const Assessment a = assess(v.features);
    e_fused.push_back(a.available_water_pct - v.true_available_water_pct);
    if (std::string(nrcs_band(v.true_available_water_pct)) == a.band) ++band_ok;
    for (int m = 0; m < 3; ++m) {
      VisitFeatures only = v.features;
      if (m != 0) only.probe.reset();
      if (m != 1) only.feel.reset();
      if (m != 2) only.appearance.reset();
      e_mod[m].push_back(assess(only).available_water_pct - v.true_available_water_pct);
    }
  }
  const double fused = rmse(e_fused);
  for (int m = 0; m < 3; ++m) EXPECT_LT(fused, rmse(e_mod[m])) << "modality " << m;
  EXPECT_LT(fused, 6.0);
  EXPECT_GT(band_ok, 300);
}

TEST(Assessment, MissingOrBadModalityLowersConfidenceAndSaysSo) {
  const Texture t = Texture::Medium;
  const double a = 0.55;
  VisitFeatures f = base(t);
  f.probe = ProbeFeature{vwc_from_available_water(a, f.field_capacity, f.wilting_point)};
  f.feel = FeelFeature{1.0 / expected_stiffness_n_per_m(t, a)};
  AppearanceFeature ap;
  ap.lightness = expected_lightness(t, a);
  f.appearance = ap;
  const Assessment all = assess(f);
  EXPECT_TRUE(all.valid);
  EXPECT_EQ(all.note, "all modalities used");

  VisitFeatures no_feel = f;
  no_feel.feel->status = "rigid_obstacle";
  const Assessment nf = assess(no_feel);
  EXPECT_LT(nf.confidence, all.confidence);
  EXPECT_FALSE(nf.modalities[1].valid);
  EXPECT_NE(nf.note.find("feel dropped"), std::string::npos) << nf.note;
  EXPECT_NE(nf.note.find("rigid_obstacle"), std::string::npos) << nf.note;

  VisitFeatures dark = no_feel;
  dark.appearance->lightness = 3.0;
  const Assessment d = assess(dark);
  EXPECT_LT(d.confidence, nf.confidence);
  EXPECT_NE(d.modalities[2].note.find("too dark"), std::string::npos);

  // A dark exposure (a gain of 0.01 on linear light) with the white patch in the same image:
  // the patch would rescale it to a normal L*, but the image itself is too dark to use.
  VisitFeatures dim = no_feel;
  const double gain = 0.01;
  dim.appearance->lightness =
      lightness_from_luminance(gain * luminance_from_lightness(expected_lightness(t, a)));
  dim.appearance->reference_lightness =
      lightness_from_luminance(gain * luminance_from_lightness(95.0));
  ASSERT_LT(dim.appearance->lightness, AssessmentParams().min_lightness);
  ASSERT_GT(normalise_lightness(dim.appearance->lightness, dim.appearance->reference_lightness,
                                95.0),
            AssessmentParams().min_lightness);
  const Assessment dm = assess(dim);
  EXPECT_FALSE(dm.modalities[2].valid);
  EXPECT_NE(dm.modalities[2].note.find("too dark"), std::string::npos) << dm.modalities[2].note;
  EXPECT_NE(dm.note.find("appearance dropped"), std::string::npos) << dm.note;
  EXPECT_LT(dm.confidence, nf.confidence);

  VisitFeatures flagged = dark;
  flagged.probe->quality = "not_inserted";
  const Assessment none = assess(flagged);
  EXPECT_FALSE(none.valid);
  EXPECT_DOUBLE_EQ(none.confidence, 0.0);
  EXPECT_NE(none.note.find("no usable modality"), std::string::npos);

  VisitFeatures drift = f;
  drift.probe->quality = "drift_suspected";
  const Assessment dr = assess(drift);
  EXPECT_TRUE(dr.modalities[0].valid);
  EXPECT_GT(dr.modalities[0].sigma_pct, all.modalities[0].sigma_pct);
  EXPECT_LT(dr.confidence, all.confidence);

  // A stone reported as "ok" with a rigid compliance is still not soil.
  VisitFeatures stone = f;
  stone.feel->compliance_m_per_n = 5e-7;
  EXPECT_FALSE(assess(stone).modalities[1].valid);
}

TEST(Assessment, InconsistentSourceIsDropped) {
  const Texture t = Texture::Fine;
  const double a = 0.3;
  VisitFeatures f = base(t);
  f.probe = ProbeFeature{vwc_from_available_water(a, f.field_capacity, f.wilting_point)};
  f.feel = FeelFeature{1.0 / expected_stiffness_n_per_m(t, a)};
  AppearanceFeature ap;
  ap.lightness = expected_lightness(t, 1.0) - 10.0;  // wet-looking (a puddle on top)
  f.appearance = ap;
  const Assessment r = assess(f);
  EXPECT_FALSE(r.modalities[2].valid);
  EXPECT_NE(r.modalities[2].note.find("inconsistent"), std::string::npos);
  EXPECT_NEAR(r.available_water_pct, 30.0, 5.0);
}

// Sources within their sigmas of each other cost no confidence: only a chi2 beyond its 95 %
// quantile does. The confidence is then the posterior mass of the stated band, and the full
// set is surer (smaller sigma) than any subset; sources that disagree, but not by enough to drop
// one, lower the confidence below that mass and the note says so.
TEST(Assessment, ConsistentSourcesDoNotCostConfidence) {
  const Texture t = Texture::Medium;
  const double a = 0.45;
  VisitFeatures f = base(t);
  const AssessmentParams p;
  // Each source about 1 of its own sigma off the truth, in different directions.
  f.probe = ProbeFeature{vwc_from_available_water(a + 0.05, f.field_capacity, f.wilting_point)};
  f.feel = FeelFeature{1.0 / expected_stiffness_n_per_m(t, a - 0.07) + p.robot_compliance_m_per_n};
  AppearanceFeature ap;
  ap.lightness = expected_lightness(t, a) + 1.6;
  ap.reference_lightness = 95.0;  // the patch at its reference: the model's own sigma
  f.appearance = ap;
  const Assessment all = assess(f, p);
  ASSERT_EQ(all.note, "all modalities used");
  EXPECT_GT(all.chi2, 2.0);  // above its dof (2): the old rule would have cut confidence
  auto band_mass = [](const Assessment& x) {
    return *std::max_element(x.band_probabilities.begin(), x.band_probabilities.end());
  };
  EXPECT_DOUBLE_EQ(all.confidence, band_mass(all));
  for (int drop = 0; drop < 3; ++drop) {
    VisitFeatures g = f;
    if (drop == 0) g.probe.reset();
    if (drop == 1) g.feel.reset();
    if (drop == 2) g.appearance.reset();
    const Assessment sub = assess(g, p);
    EXPECT_GT(sub.sigma_pct, all.sigma_pct) << drop;
    EXPECT_DOUBLE_EQ(sub.confidence, band_mass(sub)) << drop;
  }
  VisitFeatures bad = f;  // appearance 3 sigma wet of the others: kept, but they disagree
  bad.appearance->lightness = expected_lightness(t, a) - 3.0 * p.texture[2].appearance_sigma_l;
  const Assessment b = assess(bad, p);
  EXPECT_TRUE(b.modalities[2].valid) << b.modalities[2].note;
  EXPECT_LT(b.confidence, band_mass(b));
  EXPECT_LT(b.confidence, all.confidence);
  EXPECT_NE(b.note.find("sources disagree"), std::string::npos) << b.note;
}

TEST(Assessment, NoWhitePatchWidensTheAppearanceSigma) {
  VisitFeatures f = base(Texture::Coarse);
  AppearanceFeature ap;
  ap.lightness = 50.0;
  ap.reference_lightness = 95.0;  // patch seen at its reference: no correction
  f.appearance = ap;
  const ModalityEstimate with = estimate_appearance(f, AssessmentParams());
  f.appearance->reference_lightness = 0.0;
  const ModalityEstimate without = estimate_appearance(f, AssessmentParams());
  EXPECT_NEAR(without.raw_pct, with.raw_pct, 1e-9);
  EXPECT_GT(without.sigma_pct, with.sigma_pct * 1.3);
  EXPECT_NE(without.note.find("no white patch"), std::string::npos) << without.note;
  AssessmentParams exact;
  exact.exposure_sigma_log = 0.0;
  EXPECT_NEAR(estimate_appearance(f, exact).sigma_pct, with.sigma_pct, 1e-9);
}

TEST(Assessment, SourcesAgreeingOnDryAreNotInconsistent) {
  VisitFeatures f = base(Texture::Fine);  // WP 0.22
  f.probe = ProbeFeature{0.12};           // far below the wilting point
  f.feel = FeelFeature{3e-5};
  AppearanceFeature ap;
  ap.lightness = 40.0;
  f.appearance = ap;
  const Assessment a = assess(f);
  EXPECT_TRUE(a.modalities[0].valid) << a.modalities[0].note;
  EXPECT_LT(a.modalities[0].raw_pct, -50.0);
  EXPECT_DOUBLE_EQ(a.available_water_pct, 0.0);
  EXPECT_EQ(a.band, "0-25");
  EXPECT_EQ(a.note, "all modalities used");
}

TEST(Assessment, PriorCombinesAsBayesianProduct) {
  VisitFeatures f = base(Texture::Medium);
  f.probe = ProbeFeature{vwc_from_available_water(0.4, f.field_capacity, f.wilting_point)};
  f.prior = PriorFeature{60.0, 20.0};
  const Assessment a = assess(f);
  const double sp = a.modalities[0].sigma_pct;
  const double w1 = 1 / (sp * sp), w2 = 1 / 400.0;
  EXPECT_NEAR(a.sigma_pct, 1 / std::sqrt(w1 + w2), 1e-9);
  EXPECT_NEAR(a.available_water_pct,
              truncated_mean((40.0 * w1 + 60.0 * w2) / (w1 + w2), a.sigma_pct), 1e-9);
}

TEST(Assessment, BandBoundariesAndDescriptions) {
  EXPECT_STREQ(nrcs_band(0.0), "0-25");
  EXPECT_STREQ(nrcs_band(24.999), "0-25");
  EXPECT_STREQ(nrcs_band(25.0), "25-50");
  EXPECT_STREQ(nrcs_band(49.999), "25-50");
  EXPECT_STREQ(nrcs_band(50.0), "50-75");
  EXPECT_STREQ(nrcs_band(75.0), "75-100");
  EXPECT_STREQ(nrcs_band(100.0), "75-100");
  EXPECT_STREQ(nrcs_band(-3.0), "0-25");
  EXPECT_STREQ(nrcs_band(130.0), "75-100");
  for (Texture t : kTextures) {
    for (int b = 0; b < 4; ++b) EXPECT_GT(std::string(nrcs_description(t, b)).size(), 40u);
  }
  EXPECT_NE(std::string(nrcs_description(Texture::Coarse, 3)).find("will not ribbon"),
            std::string::npos);
  // Clipping: a probe far above field capacity gives 100 %, band 75-100.
  VisitFeatures f = base(Texture::Coarse);
  f.probe = ProbeFeature{0.3};
  const Assessment a = assess(f);
  EXPECT_DOUBLE_EQ(a.available_water_pct, 100.0);
  EXPECT_EQ(a.band, "75-100");
  EXPECT_NE(a.modalities[0].note.find("wetter than field capacity"), std::string::npos);
  VisitFeatures bad = base(Texture::Coarse);
  bad.field_capacity = bad.wilting_point;
  EXPECT_THROW(assess(bad), std::invalid_argument);
}

TEST(Assessment, ParamsRoundTripThroughConfig) {
  common::Schema s("scheduler");
  add_assessment_keys(s);
  const AssessmentParams d;
  const AssessmentParams p = assessment_params_from(s.defaults());
  EXPECT_DOUBLE_EQ(p.probe_sigma_vwc, d.probe_sigma_vwc);
  EXPECT_DOUBLE_EQ(p.texture[2].stiffness_dry_n_per_m, d.texture[2].stiffness_dry_n_per_m);
  const auto bad =
      s.load_string("scheduler:\n  assessment:\n    texture:\n      fine: [100, 200, 40, 10, 0.2, 2]\n");
  EXPECT_THROW(assessment_params_from(bad), common::ConfigError);
  const auto no_sigma =
      s.load_string("scheduler:\n  assessment:\n    texture:\n      fine: [900, 200, 40, 10, 0, 2]\n");
  EXPECT_THROW(assessment_params_from(no_sigma), common::ConfigError);
}

int run_assess(const AssessArgs& a, std::string& out, std::string& err) {
  std::ostringstream o, e;
  const int rc = assess_command(a, AssessmentParams(), o, e);
  out = o.str();
  err = e.str();
  return rc;
}

TEST(Assessment, BandProbabilitiesAreThePosteriorMassPerBand) {
  const auto p = band_probabilities(40.0, 5.0);
  EXPECT_NEAR(p[0] + p[1] + p[2] + p[3], 1.0, 1e-12);
  EXPECT_NEAR(p[0], 0.00135, 1e-4);  // Phi(-3) for N(40, 5)
  EXPECT_GT(p[1], 0.95);
  EXPECT_NEAR(p[2], 0.0228, 1e-3);
  // Truncation to 0..100: all mass inside, the mean moves inwards.
  EXPECT_NEAR(band_probabilities(-30.0, 5.0)[0], 1.0, 1e-9);
  EXPECT_GT(truncated_mean(0.0, 10.0), 7.0);  // sigma sqrt(2/pi) = 7.98 for a half-normal
  EXPECT_LT(truncated_mean(0.0, 10.0), 8.5);
  EXPECT_NEAR(truncated_mean(50.0, 5.0), 50.0, 1e-9);
  EXPECT_NEAR(truncated_mean(100.0, 10.0), 100.0 - 7.98, 0.05);
  EXPECT_DOUBLE_EQ(truncated_mean(130.0, 0.0), 100.0);
}

TEST(Assessment, WhitePatchUndoesAGainOnLinearLight) {
  for (double gain : {0.6, 0.85, 1.1}) {
    for (double l : {25.0, 40.0, 60.0}) {
      const double seen = lightness_from_luminance(gain * luminance_from_lightness(l));
      const double white = lightness_from_luminance(gain * luminance_from_lightness(95.0));
      EXPECT_NEAR(normalise_lightness(seen, white, 95.0), l, 1e-9) << gain << " " << l;
    }
  }
  EXPECT_NEAR(lightness_from_luminance(luminance_from_lightness(5.0)), 5.0, 1e-9);  // linear part
  // A saturated patch says nothing about the gain: not used, and the note says so.
  VisitFeatures f = base(Texture::Medium);
  AppearanceFeature ap;
  ap.lightness = 40.0;
  ap.reference_lightness = 100.0;
  f.appearance = ap;
  const ModalityEstimate e = estimate_appearance(f, AssessmentParams());
  EXPECT_TRUE(e.valid);
  EXPECT_NE(e.note.find("saturated"), std::string::npos) << e.note;
  ap.reference_lightness = 0.0;
  f.appearance = ap;
  EXPECT_DOUBLE_EQ(estimate_appearance(f, AssessmentParams()).raw_pct, e.raw_pct);
}

TEST(Assessment, ProbeSigmaGrowsWithVwc) {
  VisitFeatures f = base(Texture::Fine);
  f.probe = ProbeFeature{0.20, "ok", 0.0};
  const double s_dry = estimate_probe(f, AssessmentParams()).sigma_pct;
  f.probe = ProbeFeature{0.40, "ok", 0.0};
  const double s_wet = estimate_probe(f, AssessmentParams()).sigma_pct;
  EXPECT_GT(s_wet, s_dry * 1.2);
}

TEST(AssessCommand, JsonHasTheIssueFields) {
  AssessArgs a;
  // Medium soil at about 62 % of its available water by all three modalities (clear of the
  // 50 % band edge).
  a.vwc = 0.221;
  a.texture = "medium";
  a.compliance = 3.1e-4;
  a.lightness = 37.6;
  a.json = true;
  std::string out, err;
  ASSERT_EQ(run_assess(a, out, err), 0) << err;
  const auto j = nlohmann::json::parse(out);
  EXPECT_TRUE(j["available_water_pct"].is_number());
  EXPECT_GE(j["confidence"].get<double>(), 0.0);
  EXPECT_LE(j["confidence"].get<double>(), 1.0);
  EXPECT_EQ(j["band"], "50-75");
  double total = 0.0;
  for (const char* b : {"0-25", "25-50", "50-75", "75-100"}) {
    total += j["band_probabilities"][b].get<double>();
  }
  EXPECT_NEAR(total, 1.0, 1e-9);
  EXPECT_GT(j["band_probabilities"]["50-75"].get<double>(), 0.5);
  ASSERT_EQ(j["modalities"].size(), 4u);
  EXPECT_EQ(j["modalities"][0]["modality"], "probe");
}

TEST(AssessCommand, BadInputExitsNonZeroNamingTheInput) {
  std::string out, err;
  AssessArgs a;
  a.vwc = 0.2;
  a.texture = "loam";
  EXPECT_NE(run_assess(a, out, err), 0);
  EXPECT_NE(err.find("--texture"), std::string::npos);
  a.texture = "fine";
  a.vwc = 0.95;
  EXPECT_NE(run_assess(a, out, err), 0);
  EXPECT_NE(err.find("--vwc"), std::string::npos);
  a.vwc = 0.3;
  a.compliance = -1.0;
  EXPECT_NE(run_assess(a, out, err), 0);
  EXPECT_NE(err.find("--compliance"), std::string::npos);
  a.compliance.reset();
  a.lightness = 120.0;
  EXPECT_NE(run_assess(a, out, err), 0);
  EXPECT_NE(err.find("--lightness"), std::string::npos);
  a.lightness = std::nan("");
  EXPECT_NE(run_assess(a, out, err), 0);
  EXPECT_NE(err.find("--lightness"), std::string::npos);
  a.lightness = 40.0;
  auto fails_naming = [&](AssessArgs b, const char* name) {
    std::string o, e;
    EXPECT_EQ(run_assess(b, o, e), 2) << name;
    EXPECT_NE(e.find(name), std::string::npos) << e;
    EXPECT_TRUE(o.empty()) << o;
  };
  AssessArgs b = a;
  b.probe_quality = "great";
  fails_naming(b, "--probe-quality");
  b = a;
  b.feel_status = "soft";
  fails_naming(b, "--feel-status");
  b = a;
  b.reference_lightness = 0.5;
  fails_naming(b, "--reference-lightness");
  b = a;
  b.lightness.reset();
  b.reference_lightness = 90.0;
  fails_naming(b, "--reference-lightness");
  b = a;
  b.prior_sigma_pct = 10.0;
  fails_naming(b, "--prior-sigma");
  b = a;
  b.prior_pct = 140.0;
  fails_naming(b, "--prior");
  b = a;
  b.field_capacity = 0.1;
  b.wilting_point = 0.2;
  fails_naming(b, "--wilting-point");
  b = a;
  b.vwc = -0.01;
  fails_naming(b, "--vwc");
  EXPECT_TRUE(out.empty());
}

}  // namespace
}  // namespace iwm::probe
