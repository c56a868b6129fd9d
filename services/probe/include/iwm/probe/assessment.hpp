#pragma once
// The feel-and-appearance assessment of one visit: probe VWC, arm compliance (feel) and soil
// lightness (appearance), each turned by an inverse model into a Gaussian likelihood over
// available water (% of the available water capacity), multiplied with the container's prior
// (its water balance) and clipped to 0..100. docs/assessment.md documents the models and their
// sources. Pure: no DDS. Library target iwm_assessment.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "iwm/common/config.hpp"
#include "iwm/common/greenhouse.hpp"

namespace iwm::probe {

using common::Texture;

struct ProbeFeature {
  double vwc = 0.0;            ///< m3/m3
  std::string quality = "ok";  ///< ProbeReading.quality
  double vwc_std = 0.0;        ///< spread over the window, m3/m3 (adds to the sigma)
};

struct FeelFeature {
  double compliance_m_per_n = 0.0;  ///< the arm's final compliance estimate, m/N (soil + robot)
  std::string status = "ok";        ///< SampleResult.status; anything but "ok" drops it
};

struct AppearanceFeature {
  double lightness = 0.0;             ///< CIELAB L* of the soil region, 0-100
  double chroma = 0.0;                ///< C*ab (reported, not used by the model)
  double reference_lightness = 0.0;   ///< L* of the white patch, 0 when none was seen
  std::size_t soil_pixels = 1000000;  ///< pixels the lightness is the median of
};

struct PriorFeature {
  double available_water_pct = 50.0;  ///< the water balance's estimate, %
  double sigma_pct = 20.0;            ///< its 1-sigma, %
};

/// Features of one visit.
struct VisitFeatures {
  Texture texture = Texture::Medium;
  double field_capacity = 0.30;  ///< theta_FC, m3/m3
  double wilting_point = 0.15;   ///< theta_WP, m3/m3
  std::optional<ProbeFeature> probe;
  std::optional<FeelFeature> feel;
  std::optional<AppearanceFeature> appearance;
  std::optional<PriorFeature> prior;
};

/// One modality's own estimate. modality: "probe", "feel", "appearance", "prior".
struct ModalityEstimate {
  std::string modality;
  bool valid = false;
  double available_water_pct = 0.0;  ///< clipped to 0..100 for display; the fusion uses raw
  double raw_pct = 0.0;              ///< unclipped inverse-model value, %
  double sigma_pct = 0.0;
  std::string note;  ///< why invalid / what was adjusted
};

struct Assessment {
  bool valid = false;                 ///< false when no modality and no prior was usable
  double available_water_pct = 50.0;  ///< posterior mean (Gaussian truncated to 0..100), %
  double sigma_pct = 0.0;             ///< 1-sigma of the untruncated posterior, %
  std::string band;                   ///< the most probable band: "0-25" .. "75-100"
  std::array<double, 4> band_probabilities{};  ///< posterior mass of each band (sum 1)
  std::string band_description;       ///< NRCS chart text for the texture and band
  double confidence = 0.0;            ///< 0-1 (see docs/assessment.md)
  double chi2 = 0.0;                  ///< sum of squared normalised residuals of the used sources
  std::vector<ModalityEstimate> modalities;  ///< probe, feel, appearance, prior (in that order)
  std::string note;                          ///< summary of dropped modalities
};

/// A container's learned persistent offset of one modality (iwm/probe/history.hpp learns it
/// from the container's own visits): the modality's estimate minus the truth, in pp of AWC.
/// Applied: raw' = raw - offset_pct and sigma'^2 = min(sigma^2, (sigma^2 - q) visit_scale +
/// min(variance_pct2, q)) with q = min(prior_variance_pct2, sigma^2 - min_visit_sigma_pct^2)
/// (>= 0): the persistent part of the fitted sigma (the between-container variance) is replaced
/// by what is still unknown about this container's offset. On a container's first visit
/// offset 0, variance_pct2 = prior_variance_pct2 and visit_scale 1, so nothing changes.
struct ModalityCorrection {
  bool active = false;
  double offset_pct = 0.0;
  double variance_pct2 = 0.0;        ///< of the offset estimate, pp^2
  double prior_variance_pct2 = 0.0;  ///< between-container variance the fitted sigma contains
  double min_visit_sigma_pct = 1.0;  ///< floor of the per-visit sigma left
  /// >= 1: the per-visit variance (sigma^2 - q) as this container's visits scatter about
  /// their offset, relative to the model's (the sigma' never exceeds the uncorrected sigma).
  double visit_scale = 1.0;
  int updates = 0;                   ///< visits the offset was learned from
};

/// The corrections of one visit (probe: none; it is the anchor, docs/assessment.md section 3a).
struct HistoryCorrection {
  ModalityCorrection feel;
  ModalityCorrection appearance;
};

/// Inverse-model coefficients of one texture and the scatter about them (as calibrated on
/// simulated visits of other seeds than the evaluation's; not the world's truth).
struct TextureModel {
  double stiffness_dry_n_per_m;  ///< contact stiffness at the wilting point, N/m
  double stiffness_fc_n_per_m;   ///< at field capacity, N/m
  double lightness_dry;          ///< L* at the wilting point (reference illumination)
  double lightness_drop_fc;      ///< L* lost from WP to FC
  double feel_sigma_log;         ///< 1-sigma of ln(stiffness) about the model
  double appearance_sigma_l;     ///< 1-sigma of L* about the model
};

struct AssessmentParams {
  std::array<TextureModel, 4> texture{};      ///< indexed by Texture
  double probe_sigma_vwc = 0.0001;            ///< absolute probe error, m3/m3 (1 sigma)
  double probe_sigma_rel = 0.0366;            ///< relative probe error (sigma / VWC)
  double drift_sigma_factor = 2.0;            ///< probe sigma multiplier when drift_suspected
  double robot_compliance_m_per_n = 1e-5;     ///< subtracted from the arm's estimate
  double min_soil_compliance_m_per_n = 2e-6;  ///< below: rigid (a stone), not soil
  double reference_white_l = 95.0;            ///< L* the white patch has under reference light
  /// 1-sigma of ln(camera gain on linear light) left when no white patch normalises the image:
  /// adds (L* + 16)/3 times it in quadrature to the appearance sigma (dL* = (L*+16)/3 d ln g).
  double exposure_sigma_log = 0.152;
  double min_lightness = 8.0;                 ///< darker: image too dark to use
  std::size_t min_soil_pixels = 200;
  double outlier_sigma = 3.5;  ///< a source this far from the others is dropped
  double min_sigma_pct = 1.0;  ///< floor of any likelihood's sigma
  AssessmentParams();
};

/// Adds `<prefix>.*` keys (default prefix "assessment") to a schema, defaults = AssessmentParams.
void add_assessment_keys(common::Schema& schema, const std::string& prefix = "assessment");
AssessmentParams assessment_params_from(const common::Params& p,
                                        const std::string& prefix = "assessment");

/// "0-25", "25-50", "50-75", "75-100"; [0,25) [25,50) [50,75) [75,100]. Clamps outside.
const char* nrcs_band(double available_water_pct);
/// Index 0..3 of the band.
int nrcs_band_index(double available_water_pct);
/// Posterior mass of each band for N(mu, sigma) truncated to 0..100 (sigma <= 0: all in the
/// band of mu).
std::array<double, 4> band_probabilities(double mu_pct, double sigma_pct);
/// Mean of N(mu, sigma) truncated to 0..100, %.
double truncated_mean(double mu_pct, double sigma_pct);
/// CIELAB L* corrected for exposure by the white patch in linear luminance:
/// Y = Y(L) * Y(white_ref) / Y(white_measured), back to L*. Exact for a gain on linear light.
/// Saturated patches (white_measured >= 99.5) cannot be used; the caller checks.
double normalise_lightness(double l, double white_measured, double white_ref);
/// CIE 1976 L* (0-100) <-> relative luminance Y (reference white = 1).
double luminance_from_lightness(double l);
double lightness_from_luminance(double y);
/// The NRCS feel-and-appearance chart text for a texture and band index 0..3.
const char* nrcs_description(Texture t, int band_index);

/// Per-modality inverse models (exposed for tests and the bench).
ModalityEstimate estimate_probe(const VisitFeatures& f, const AssessmentParams& p);
/// `c` (optional): the container's learned offset, applied as ModalityCorrection says.
ModalityEstimate estimate_feel(const VisitFeatures& f, const AssessmentParams& p,
                               const ModalityCorrection* c = nullptr);
ModalityEstimate estimate_appearance(const VisitFeatures& f, const AssessmentParams& p,
                                     const ModalityCorrection* c = nullptr);
ModalityEstimate estimate_prior(const VisitFeatures& f, const AssessmentParams& p);

/// The fused assessment. Throws std::invalid_argument naming the field for non-finite inputs
/// or field_capacity <= wilting_point. `history` (optional): the container's learned
/// per-modality offsets (none: exactly the assessment without history).
Assessment assess(const VisitFeatures& f, const AssessmentParams& p = AssessmentParams(),
                  const HistoryCorrection* history = nullptr);

}  // namespace iwm::probe
