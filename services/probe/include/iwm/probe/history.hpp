#pragma once
// A container's persistent per-modality offset, learned from its OWN visits (never from ground
// truth): feel and appearance differ from container to container (compaction, organic matter:
// a persistent offset of several pp of AWC that the per-texture inverse models cannot know).
// Per container and modality a scalar Kalman filter on a random walk tracks
//   b = (the modality's estimate) - (available water),
// observed on each visit through the residual of the modality's own estimate against a
// reference made of the other measurements: the probe (the anchor, reading "ok") and the other
// modality with its own learned offset removed. The water-balance prior is not in the
// reference: it was assimilated from earlier fused assessments that contained this modality's
// biased estimate, and would pull the learned offset towards 0. The filter starts at 0 with
// the between-container variance fitted on the fit seeds (so it shrinks towards 0 while few
// visits are known), grows by `drift_pct2_per_day` (soil changes over a season), clips
// innovations to `gate_sigma` (an outlier moves it by a bounded step) and bounds |b| by
// `max_offset_sigma` prior sigmas. docs/assessment.md section 3a. Pure: no DDS.

#include <array>
#include <string>
#include <vector>

#include "iwm/common/config.hpp"
#include "iwm/probe/assessment.hpp"

namespace iwm::probe {

/// One modality's learned offset in one container.
struct OffsetState {
  double offset_pct = 0.0;      ///< modality estimate minus truth, pp of AWC
  double variance_pct2 = -1.0;  ///< of offset_pct at time_s; < 0: never updated (the prior)
  int updates = 0;              ///< visits it was learned from
  double time_s = 0.0;          ///< of the last update (the random walk grows from here)
  /// Sum over the updates of (e^2 - P - sigma_ref^2) / v_model: how the visits scatter about
  /// the offset (e: innovation) against the model's per-visit variance v_model (1 each when
  /// the model holds). Makes visit_scale.
  double scatter_ratio_sum = 0.0;
};

/// The learned offsets of one container.
struct ContainerOffsets {
  OffsetState feel;
  OffsetState appearance;
};

struct HistoryParams {
  bool enabled = true;
  /// 1-sigma of the persistent per-container offset (between-container), per texture (Texture
  /// order), pp of AWC: the filter's prior. Fitted by `iwm_assessment_bench --fit`.
  std::array<double, 4> feel_container_sigma_pct{};
  std::array<double, 4> appearance_container_sigma_pct{};
  /// 1-sigma of the anchor's (the probe's) own persistent error per texture, pp (its
  /// calibration bias: what an offset learned against it is still wrong by; added to the
  /// offset's variance). Fitted likewise.
  std::array<double, 4> anchor_sigma_pct{};
  double drift_pct2_per_day = 0.02;  ///< random-walk growth of the offset variance, pp^2/day
  double gate_sigma = 3.0;           ///< innovations beyond this many sigma are clipped to it
  double max_offset_sigma = 3.0;     ///< |offset| <= this x the texture's container sigma
  double min_visit_sigma_pct = 1.0;  ///< floor of a modality's per-visit sigma once corrected
  /// Remove from each container's offset the greenhouse-wide mean of the learned offsets
  /// (PopulationOffsets): a bias every container shares is a bias of the anchor (the probe: soil
  /// warmer than the reader assumes, pad drift not yet flagged), not of the containers, and
  /// is left to the fusion instead of being learned into feel and appearance.
  bool centre_on_population = true;
  int min_population = 4;  ///< containers with a learned offset needed to centre
  /// Pseudo-visits at the model's per-visit variance that the observed scatter is shrunk
  /// towards: visit_scale = max(1, (k0 + scatter_ratio_sum) / (k0 + updates)).
  double scatter_prior_visits = 10.0;
  HistoryParams();
};

/// Adds `<prefix>.*` keys (default "assessment.history"), defaults = HistoryParams.
void add_history_keys(common::Schema& schema, const std::string& prefix = "assessment.history");
HistoryParams history_params_from(const common::Params& p,
                                  const std::string& prefix = "assessment.history");

/// How much more a container's visits scatter about its offset than the model says (>= 1).
double visit_scale(const OffsetState& s, const HistoryParams& h);

/// The offset variance of `s` propagated to `time_s` (the prior variance when never updated).
double offset_variance(const OffsetState& s, double prior_sigma_pct, const HistoryParams& h,
                       double time_s);

/// The greenhouse-wide mean of the learned offsets, per modality: m = sum(b_c) / sum(w_c) over
/// the containers with at least one update, w_c = 1 - P_c / P0_c the share of its offset a
/// container has learned (b_c ~ w_c (o_c - anchor bias)); n: those containers.
struct PopulationOffsets {
  double feel_pct = 0.0;
  int feel_n = 0;
  double appearance_pct = 0.0;
  int appearance_n = 0;
};
struct TexturedOffsets {
  Texture texture;
  const ContainerOffsets* offsets;
};
PopulationOffsets population_offsets(const std::vector<TexturedOffsets>& all,
                                     const HistoryParams& h, double time_s);

/// What assess() subtracts on a visit at `time_s` of a container of texture `t` (inactive when
/// disabled). Uses the state as it is: call before update_offsets() with the same visit.
/// `population` (with centre_on_population and >= min_population containers): the offset
/// becomes b_c - w_c m and its variance grows by w_c^2 P0 / n (the greenhouse mean of the
/// true offsets is then not corrected).
HistoryCorrection history_correction(const ContainerOffsets& s, Texture t, const HistoryParams& h,
                                     double time_s, const PopulationOffsets* population = nullptr);

/// Why a modality's offset was or was not updated by a visit.
struct OffsetUpdate {
  bool updated = false;
  double residual_pct = 0.0;   ///< modality estimate minus reference
  double reference_pct = 0.0;  ///< the other measurements' fused estimate
  bool clipped = false;        ///< the innovation was beyond gate_sigma
  std::string note;            ///< why not updated
};
struct OffsetsUpdate {
  OffsetUpdate feel;
  OffsetUpdate appearance;
};

/// Learns from one visit's measurements (`f`; its prior is ignored): for feel and appearance
/// each, when the modality is valid and the probe reads "ok" (the anchor; the other modality,
/// corrected by its offset before this visit, joins the reference), with the reference's mean
/// within 0..100 (the inverse models hold there; appearance saturates beyond field capacity).
OffsetsUpdate update_offsets(ContainerOffsets& s, const VisitFeatures& f, const AssessmentParams& p,
                             const HistoryParams& h, double time_s);

}  // namespace iwm::probe
