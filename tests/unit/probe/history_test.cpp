#include "iwm/probe/history.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace iwm::probe {
namespace {

// A container whose feel and appearance read `feel_bias` / `appearance_bias` pp of AWC off the
// truth, every visit, plus per-visit noise; the probe reads the truth with its own noise.
struct Container {
  Texture texture = Texture::Medium;
  double feel_bias = 0.0;
  double appearance_bias = 0.0;
  double noise_pct = 3.0;              // per-visit scatter of each modality, pp
  double feel_noise_pct = -1.0;        // < 0: noise_pct
  double appearance_noise_pct = -1.0;  // < 0: noise_pct
  std::mt19937 rng{7};

  VisitFeatures visit(double truth_pct, const AssessmentParams& p = AssessmentParams()) {
    std::normal_distribution<double> g(0.0, 1.0);
    VisitFeatures f;
    f.texture = texture;
    const auto h = common::typical_hydraulics(texture);
    f.field_capacity = h.field_capacity;
    f.wilting_point = h.wilting_point;
    const TextureModel& m = p.texture[static_cast<std::size_t>(texture)];
    const double probe_pct = truth_pct + noise_pct * g(rng);
    f.probe =
        ProbeFeature{f.wilting_point + (f.field_capacity - f.wilting_point) * probe_pct / 100.0};
    // Feel: the compliance whose inverse model gives truth + bias + noise.
    const double feel_pct =
        truth_pct + feel_bias + (feel_noise_pct < 0 ? noise_pct : feel_noise_pct) * g(rng);
    const double beta = std::log(m.stiffness_dry_n_per_m / m.stiffness_fc_n_per_m);
    const double k = m.stiffness_dry_n_per_m * std::exp(-beta * feel_pct / 100.0);
    f.feel = FeelFeature{1.0 / k + p.robot_compliance_m_per_n};
    // Appearance: L* under the reference light, the white patch at its reference L*.
    const double app_pct = truth_pct + appearance_bias +
                           (appearance_noise_pct < 0 ? noise_pct : appearance_noise_pct) * g(rng);
    AppearanceFeature ap;
    ap.lightness = m.lightness_dry - m.lightness_drop_fc * app_pct / 100.0;
    ap.reference_lightness = p.reference_white_l;
    f.appearance = ap;
    return f;
  }
};

double truth_of(int visit) { return 15.0 + 70.0 * (0.5 + 0.5 * std::sin(0.37 * visit)); }
constexpr double kDay = 86400.0;

TEST(History, FirstVisitIsExactlyTheAssessmentWithoutHistory) {
  const AssessmentParams p;
  const HistoryParams h;
  Container c;
  c.feel_bias = 12.0;
  const VisitFeatures f = c.visit(40.0);
  ContainerOffsets s;
  const HistoryCorrection hc = history_correction(s, f.texture, h, 0.0);
  EXPECT_TRUE(hc.feel.active);
  const Assessment a = assess(f, p), b = assess(f, p, &hc);
  EXPECT_DOUBLE_EQ(a.available_water_pct, b.available_water_pct);
  EXPECT_DOUBLE_EQ(a.sigma_pct, b.sigma_pct);
  EXPECT_EQ(a.band, b.band);
  EXPECT_EQ(a.note, b.note);
  ASSERT_EQ(a.modalities.size(), b.modalities.size());
  for (std::size_t i = 0; i < a.modalities.size(); ++i) {
    EXPECT_DOUBLE_EQ(a.modalities[i].raw_pct, b.modalities[i].raw_pct);
    EXPECT_DOUBLE_EQ(a.modalities[i].sigma_pct, b.modalities[i].sigma_pct);
    EXPECT_EQ(a.modalities[i].note, b.modalities[i].note);
  }
}

TEST(History, ASyntheticFeelBiasIsLearnedWithin30Visits) {
  const AssessmentParams p;
  const HistoryParams h;
  for (double bias : {10.0, -10.0}) {
    Container c;
    c.feel_bias = bias;
    ContainerOffsets s;
    for (int i = 0; i < 30; ++i) update_offsets(s, c.visit(truth_of(i)), p, h, i * kDay);
    EXPECT_NEAR(s.feel.offset_pct, bias, 2.5) << bias;
    EXPECT_NEAR(s.appearance.offset_pct, 0.0, 2.5) << bias;
    EXPECT_EQ(s.feel.updates, 30);
    const double prior2 = std::pow(h.feel_container_sigma_pct[2], 2);
    EXPECT_LT(s.feel.variance_pct2, 0.1 * prior2);  // it knows it has learned it
  }
}

TEST(History, AnAppearanceBiasIsLearnedAndTheFeelStaysAtZero) {
  const AssessmentParams p;
  const HistoryParams h;
  Container c;
  c.texture = Texture::Fine;
  c.appearance_bias = -15.0;
  ContainerOffsets s;
  for (int i = 0; i < 30; ++i) update_offsets(s, c.visit(truth_of(i)), p, h, i * kDay);
  EXPECT_NEAR(s.appearance.offset_pct, -15.0, 2.5);
  EXPECT_NEAR(s.feel.offset_pct, 0.0, 2.5);
}

TEST(History, AnUnbiasedContainerDoesNotDrift) {
  const AssessmentParams p;
  const HistoryParams h;
  Container c;
  ContainerOffsets s;
  double worst = 0.0;
  for (int i = 0; i < 200; ++i) {
    update_offsets(s, c.visit(truth_of(i)), p, h, i * kDay);
    if (i >= 20) {
      worst = std::max({worst, std::abs(s.feel.offset_pct), std::abs(s.appearance.offset_pct)});
    }
  }
  EXPECT_LT(worst, 2.5);
  EXPECT_LT(std::abs(s.feel.offset_pct), 1.5);
  EXPECT_LT(std::abs(s.appearance.offset_pct), 1.5);
}

TEST(History, OutliersMoveTheOffsetBoundedlyAndItStaysWithinItsBound) {
  const AssessmentParams p;
  const HistoryParams h;
  Container c;
  ContainerOffsets s;
  for (int i = 0; i < 40; ++i) update_offsets(s, c.visit(truth_of(i)), p, h, i * kDay);
  const double before = s.feel.offset_pct;
  // One visit where the feel reads 80 pp wet (a root, a void): clipped to gate_sigma.
  Container wild;
  wild.feel_bias = 80.0;
  wild.noise_pct = 0.0;
  const OffsetsUpdate u = update_offsets(s, wild.visit(30.0), p, h, 40 * kDay);
  EXPECT_TRUE(u.feel.updated);
  EXPECT_TRUE(u.feel.clipped);
  EXPECT_LT(std::abs(s.feel.offset_pct - before), 2.0);
  // A stream of absurd readings cannot push it past max_offset_sigma container sigmas.
  for (int i = 0; i < 300; ++i) update_offsets(s, wild.visit(30.0), p, h, (41 + i) * kDay);
  const double bound = h.max_offset_sigma * h.feel_container_sigma_pct[2];
  EXPECT_LE(s.feel.offset_pct, bound + 1e-9);
  EXPECT_GT(s.feel.offset_pct, 0.5 * bound);  // a persistent change is followed, boundedly
}

TEST(History, TheCorrectionMakesTheFusedAssessmentOfABiasedContainerCloser) {
  const AssessmentParams p;
  const HistoryParams h;
  Container c;
  c.texture = Texture::Coarse;
  c.feel_bias = 14.0;  // both wet: the fusion cannot average them away
  c.appearance_bias = 10.0;
  ContainerOffsets s;
  double se_with = 0.0, se_without = 0.0;
  int n = 0;
  for (int i = 0; i < 60; ++i) {
    const double truth = truth_of(i);
    const VisitFeatures f = c.visit(truth);
    const HistoryCorrection hc = history_correction(s, f.texture, h, i * kDay);
    const Assessment with = assess(f, p, &hc), without = assess(f, p);
    if (i >= 20) {
      se_with += std::pow(with.available_water_pct - truth, 2);
      se_without += std::pow(without.available_water_pct - truth, 2);
      ++n;
      // Learned: the corrected modalities are more certain and say so in their note.
      EXPECT_LT(with.modalities[1].sigma_pct, without.modalities[1].sigma_pct);
      EXPECT_NE(with.modalities[1].note.find("container offset"), std::string::npos);
    }
    update_offsets(s, f, p, h, i * kDay);
  }
  EXPECT_LT(std::sqrt(se_with / n), 0.7 * std::sqrt(se_without / n));
}

// A bias every container shares is the anchor's (the probe reads 8 pp wet everywhere: the
// soil warmer than the reader assumes): centred on the greenhouse mean it is not removed from
// feel and appearance. One container's own offset still is.
TEST(History, CentringLeavesABiasAllContainersShareAndKeepsAContainersOwn) {
  const AssessmentParams p;
  const HistoryParams h;
  constexpr int kN = 12;
  std::vector<Container> cs(kN);
  std::vector<ContainerOffsets> st(kN);
  for (int k = 0; k < kN; ++k) {
    cs[k].rng.seed(100 + k);
    // Relative to a probe 8 pp wet, an unbiased feel reads 8 pp dry.
    cs[k].feel_bias = -8.0 + (k == 0 ? 12.0 : 0.0);
    cs[k].appearance_bias = -8.0;
  }
  for (int i = 0; i < 40; ++i) {
    for (int k = 0; k < kN; ++k)
      update_offsets(st[k], cs[k].visit(truth_of(i + k)), p, h, i * kDay);
  }
  std::vector<TexturedOffsets> all;
  for (const auto& o : st) all.push_back({Texture::Medium, &o});
  const PopulationOffsets pop = population_offsets(all, h, 40 * kDay);
  EXPECT_EQ(pop.feel_n, kN);
  EXPECT_NEAR(pop.appearance_pct, -8.0, 1.5);
  // Uncentred, each container learned the anchor's bias; centred it is gone.
  const HistoryCorrection raw = history_correction(st[5], Texture::Medium, h, 40 * kDay);
  const HistoryCorrection cen = history_correction(st[5], Texture::Medium, h, 40 * kDay, &pop);
  EXPECT_NEAR(raw.appearance.offset_pct, -8.0, 2.5);
  EXPECT_NEAR(cen.appearance.offset_pct, 0.0, 1.5);
  EXPECT_NEAR(cen.feel.offset_pct, 0.0, 2.0);
  EXPECT_GT(cen.feel.variance_pct2, raw.feel.variance_pct2);  // the mean is not known exactly
  // Container 0's own +12 pp is kept (less its 1/12 share of the mean).
  const HistoryCorrection own = history_correction(st[0], Texture::Medium, h, 40 * kDay, &pop);
  EXPECT_NEAR(own.feel.offset_pct, 12.0 * (1.0 - 1.0 / kN), 2.5);
  // Too few containers: no centring.
  HistoryParams few = h;
  few.min_population = kN + 1;
  EXPECT_DOUBLE_EQ(history_correction(st[5], Texture::Medium, few, 40 * kDay, &pop).feel.offset_pct,
                   raw.feel.offset_pct);
  // A container never visited gets no correction from the population either.
  const ContainerOffsets fresh;
  EXPECT_DOUBLE_EQ(history_correction(fresh, Texture::Medium, h, 40 * kDay, &pop).feel.offset_pct,
                   0.0);
}

// A world where nothing is persistent (all of the fitted sigma scatters visit to visit): the
// container shows it, and its corrected modalities are not trusted more than uncorrected.
TEST(History, AContainerThatScattersAsMuchAsTheFullSigmaIsNotTrustedMore) {
  const AssessmentParams p;
  const HistoryParams h;
  Container c;
  const VisitFeatures probe_f = c.visit(50.0);
  const double sigma_feel = estimate_feel(probe_f, p).sigma_pct;
  const double sigma_app = estimate_appearance(probe_f, p).sigma_pct;
  c.feel_noise_pct = sigma_feel;
  c.appearance_noise_pct = sigma_app;
  ContainerOffsets s;
  for (int i = 0; i < 80; ++i) update_offsets(s, c.visit(truth_of(i)), p, h, i * kDay);
  EXPECT_GT(visit_scale(s.feel, h), 2.0);
  EXPECT_GT(visit_scale(s.appearance, h), 2.0);
  const HistoryCorrection hc = history_correction(s, Texture::Medium, h, 80 * kDay);
  const VisitFeatures f = c.visit(50.0);
  EXPECT_GT(estimate_feel(f, p, &hc.feel).sigma_pct, 0.8 * sigma_feel);
  EXPECT_GT(estimate_appearance(f, p, &hc.appearance).sigma_pct, 0.8 * sigma_app);
  EXPECT_LE(estimate_feel(f, p, &hc.feel).sigma_pct, sigma_feel + 1e-9);
  // The model's container (3 pp a visit, below the medium model's per-visit 2.8-3.2 pp plus
  // the reference) keeps a scale near 1.
  Container m;
  m.noise_pct = 2.5;
  ContainerOffsets t;
  for (int i = 0; i < 80; ++i) update_offsets(t, m.visit(truth_of(i)), p, h, i * kDay);
  EXPECT_LT(visit_scale(t.feel, h), 1.5);
  EXPECT_LT(visit_scale(t.appearance, h), 1.5);
}

TEST(History, NoReferenceNoLearning) {
  const AssessmentParams p;
  const HistoryParams h;
  Container c;
  c.feel_bias = 10.0;
  VisitFeatures f = c.visit(50.0);
  f.appearance.reset();
  f.probe->quality = "drift_suspected";  // a drifting probe is not an anchor
  ContainerOffsets s;
  const OffsetsUpdate u = update_offsets(s, f, p, h, 0.0);
  EXPECT_FALSE(u.feel.updated);
  EXPECT_FALSE(u.appearance.updated);
  EXPECT_EQ(s.feel.updates, 0);
  EXPECT_DOUBLE_EQ(s.feel.offset_pct, 0.0);
  // A stone: feel invalid, so its offset is not touched; appearance still learns.
  VisitFeatures g = c.visit(50.0);
  g.feel->status = "rigid_obstacle";
  const OffsetsUpdate v = update_offsets(s, g, p, h, kDay);
  EXPECT_FALSE(v.feel.updated);
  EXPECT_TRUE(v.appearance.updated);
}

TEST(History, DisabledChangesNothing) {
  const AssessmentParams p;
  HistoryParams h;
  h.enabled = false;
  Container c;
  c.feel_bias = 10.0;
  ContainerOffsets s;
  s.feel = OffsetState{8.0, 1.0, 20, 0.0};
  const VisitFeatures f = c.visit(50.0);
  const HistoryCorrection hc = history_correction(s, f.texture, h, kDay);
  EXPECT_FALSE(hc.feel.active);
  EXPECT_DOUBLE_EQ(assess(f, p, &hc).available_water_pct, assess(f, p).available_water_pct);
  update_offsets(s, f, p, h, kDay);
  EXPECT_DOUBLE_EQ(s.feel.offset_pct, 8.0);
  EXPECT_EQ(s.feel.updates, 20);
}

TEST(History, VarianceGrowsWithTimeButNeverBeyondThePrior) {
  HistoryParams h;
  h.drift_pct2_per_day = 0.5;
  const OffsetState s{3.0, 2.0, 10, 0.0};
  EXPECT_DOUBLE_EQ(offset_variance(s, 5.0, h, 0.0), 2.0);
  EXPECT_DOUBLE_EQ(offset_variance(s, 5.0, h, 4 * kDay), 4.0);
  EXPECT_DOUBLE_EQ(offset_variance(s, 5.0, h, 400 * kDay), 25.0);
  EXPECT_DOUBLE_EQ(offset_variance(OffsetState{}, 5.0, h, 0.0), 25.0);
}

TEST(History, ConfigKeysRoundTrip) {
  common::Schema schema("test");
  add_history_keys(schema);
  const HistoryParams d, h = history_params_from(schema.defaults());
  EXPECT_EQ(h.enabled, d.enabled);
  EXPECT_EQ(h.feel_container_sigma_pct, d.feel_container_sigma_pct);
  EXPECT_EQ(h.appearance_container_sigma_pct, d.appearance_container_sigma_pct);
  EXPECT_DOUBLE_EQ(h.drift_pct2_per_day, d.drift_pct2_per_day);
  EXPECT_DOUBLE_EQ(h.gate_sigma, d.gate_sigma);
  EXPECT_DOUBLE_EQ(h.max_offset_sigma, d.max_offset_sigma);
  EXPECT_DOUBLE_EQ(h.min_visit_sigma_pct, d.min_visit_sigma_pct);
  EXPECT_EQ(h.centre_on_population, d.centre_on_population);
  EXPECT_EQ(h.min_population, d.min_population);
  EXPECT_DOUBLE_EQ(h.scatter_prior_visits, d.scatter_prior_visits);
}

}  // namespace
}  // namespace iwm::probe
