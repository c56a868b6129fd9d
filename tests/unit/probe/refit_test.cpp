// The greenhouse-wide refit of a texture's feel and appearance lines from probe-anchored visits.
#include "iwm/probe/refit.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

namespace iwm::probe {
namespace {

constexpr std::array<int, 4> kMany{10, 10, 10, 10};  // containers per texture

/// A visit of a medium soil whose true stiffness is `k_factor` x the calibrated line's and whose
/// normalised L* is `l_shift` above it, with per-visit scatter; the probe reads the truth.
VisitFeatures visit(double a, double k_factor, double l_shift, std::mt19937& rng,
                    double scatter = 1.0) {
  std::normal_distribution<double> g(0.0, 1.0);
  const AssessmentParams p;
  const TextureModel& m = p.texture[static_cast<std::size_t>(Texture::Medium)];
  VisitFeatures f;
  f.texture = Texture::Medium;
  const auto h = common::typical_hydraulics(Texture::Medium);
  f.field_capacity = h.field_capacity;
  f.wilting_point = h.wilting_point;
  f.probe = ProbeFeature{f.wilting_point + a * (f.field_capacity - f.wilting_point)};
  const double beta = std::log(m.stiffness_dry_n_per_m / m.stiffness_fc_n_per_m);
  const double k = k_factor * m.stiffness_dry_n_per_m * std::exp(-beta * a + scatter * 0.08 * g(rng));
  f.feel = FeelFeature{1.0 / k + p.robot_compliance_m_per_n};
  AppearanceFeature ap;
  ap.lightness = m.lightness_dry - m.lightness_drop_fc * a + l_shift + scatter * 0.8 * g(rng);
  ap.reference_lightness = p.reference_white_l;
  f.appearance = ap;
  return f;
}

TEST(Refit, LearnsAGreenhouseWideShiftOfBothLines) {
  const AssessmentParams base;
  const RefitParams rp;
  TextureRefits r;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.1, 1.0);
  for (int i = 0; i < 60; ++i) {
    const auto up = update_refits(r, visit(u(rng), 2.0, -4.0, rng), base, rp, 100.0 * i);
    EXPECT_TRUE(up.feel);
    EXPECT_TRUE(up.appearance);
  }
  const auto fitted = refitted_params(base, r, rp, kMany);
  const TextureModel m0 = base.texture[static_cast<std::size_t>(Texture::Medium)];
  const TextureModel m1 = fitted.texture[static_cast<std::size_t>(Texture::Medium)];
  EXPECT_NEAR(m1.stiffness_dry_n_per_m / m0.stiffness_dry_n_per_m, 2.0, 0.2);
  EXPECT_NEAR(m1.stiffness_fc_n_per_m / m0.stiffness_fc_n_per_m, 2.0, 0.2);
  EXPECT_NEAR(m1.lightness_dry, m0.lightness_dry - 4.0, 0.8);
  EXPECT_NEAR(m1.lightness_drop_fc, m0.lightness_drop_fc, 1.0);
  // From too few containers of its own the texture takes the greenhouse-wide shift instead
  // (learned here from the same visits: the same factor 2 and 4 L*).
  const TextureModel shifted = refitted_params(base, r, rp, {10, 10, 3, 10}).texture[2];
  EXPECT_NEAR(shifted.stiffness_dry_n_per_m / m0.stiffness_dry_n_per_m, 2.0, 0.25);
  EXPECT_NEAR(shifted.lightness_dry, m0.lightness_dry - 4.0, 1.0);
  EXPECT_DOUBLE_EQ(shifted.lightness_drop_fc, m0.lightness_drop_fc);
  // From too few containers in all, nothing is applied.
  EXPECT_EQ(refitted_params(base, r, rp, {0, 0, 3, 0}).texture[2].stiffness_dry_n_per_m,
            m0.stiffness_dry_n_per_m);
  // The other textures are untouched.
  EXPECT_EQ(fitted.texture[0].stiffness_dry_n_per_m, base.texture[0].stiffness_dry_n_per_m);
  // A feel estimate of a new visit now reads the truth.
  VisitFeatures f = visit(0.5, 2.0, -4.0, rng, 0.0);
  f.appearance.reset();
  f.probe.reset();
  EXPECT_NEAR(assess(f, fitted).modalities[1].raw_pct, 50.0, 3.0);
  EXPECT_GT(std::abs(assess(f, base).modalities[1].raw_pct - 50.0), 15.0);
}

TEST(Refit, NeedsTheAnchorAndSkipsOutliersAndSaturatedAnchors) {
  const AssessmentParams base;
  RefitParams rp;
  TextureRefits r;
  std::mt19937 rng(4);
  VisitFeatures no_probe = visit(0.5, 1.0, 0.0, rng);
  no_probe.probe->quality = "not_inserted";
  EXPECT_FALSE(update_refits(r, no_probe, base, rp, 0.0).feel);
  VisitFeatures wet = visit(1.3, 1.0, 0.0, rng);  // beyond field capacity: appearance saturates
  EXPECT_FALSE(update_refits(r, wet, base, rp, 0.0).appearance);
  // Once the line is known, a contact 20 x stiffer (a root, not this soil) is not learned.
  std::uniform_real_distribution<double> ua(0.1, 1.0);
  for (int i = 0; i < 20; ++i) update_refits(r, visit(ua(rng), 1.0, 0.0, rng), base, rp, i);
  VisitFeatures stone = visit(0.5, 20.0, 0.0, rng);
  const auto u = update_refits(r, stone, base, rp, 0.0);
  EXPECT_FALSE(u.feel);
  EXPECT_NE(u.note.find("too far"), std::string::npos) << u.note;
  rp.enabled = false;
  EXPECT_FALSE(update_refits(r, visit(0.5, 1.0, 0.0, rng), base, rp, 0.0).feel);
  EXPECT_EQ(refitted_params(base, r, rp, kMany).texture[2].stiffness_dry_n_per_m,
            base.texture[2].stiffness_dry_n_per_m);
}

TEST(Refit, ScatterBeyondTheCalibratedSigmaRaisesTheSigmaNeverLowersIt) {
  const AssessmentParams base;
  const RefitParams rp;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.1, 1.0);
  TextureRefits noisy, quiet;
  for (int i = 0; i < 80; ++i) {
    update_refits(noisy, visit(u(rng), 1.0, 0.0, rng, 4.0), base, rp, i);
    update_refits(quiet, visit(u(rng), 1.0, 0.0, rng, 0.1), base, rp, i);
  }
  const TextureModel m0 = base.texture[2];
  const TextureModel mn = refitted_params(base, noisy, rp, kMany).texture[2];
  const TextureModel mq = refitted_params(base, quiet, rp, kMany).texture[2];
  // 4 x 0.08 = 0.32 in ln k and 4 x 0.8 = 3.2 in L* scatter about the line (less the part the
  // probe's assumed error explains).
  EXPECT_GT(mn.feel_sigma_log, 0.25);
  EXPECT_GT(mn.appearance_sigma_l, 2.5);
  EXPECT_DOUBLE_EQ(mq.feel_sigma_log, m0.feel_sigma_log);
  EXPECT_DOUBLE_EQ(mq.appearance_sigma_l, m0.appearance_sigma_l);
}

}  // namespace
}  // namespace iwm::probe
