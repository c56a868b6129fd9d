#pragma once
// The greenhouse-wide feel and appearance models, refitted online from probe-anchored visits.
// The calibration (docs/calibration.md) fits each texture's lines once; a soil or a light the
// calibration did not see (another substrate, a brighter lamp, a stiffer mix) moves them for
// every container of that texture at once, which the per-container offsets (history.hpp) are
// not for: they are bounded, and centred on the greenhouse mean. Here each texture's line
//   feel:       ln k = alpha + beta a      (k = 1 / (soil compliance - robot compliance))
//   appearance: L*   = alpha + beta a      (L* normalised by the white patch)
// is a Bayesian linear regression on the probe's available water fraction a (the anchor), with
// the calibrated line as the prior mean. Its residuals also say how far visits scatter about the
// line, and the sigma used never falls below the calibrated one (the published confidence
// follows the errors actually made). Pure: no DDS. docs/assessment.md section 3b.

#include <array>
#include <string>

#include "iwm/common/config.hpp"
#include "iwm/probe/assessment.hpp"

namespace iwm::probe {

/// One texture's line in information form: J = Sigma^-1 and h = J mu over (alpha, beta).
struct LineBelief {
  double j00 = 0.0, j01 = 0.0, j11 = 0.0;  ///< 0: not initialised (the prior is used)
  double h0 = 0.0, h1 = 0.0;
  int updates = 0;
  double residual2_sum = 0.0;  ///< sum of squared residuals about the line at update time
  double anchor2_sum = 0.0;    ///< the part of it the anchor's error explains
  double time_s = 0.0;
};

struct TextureRefits {
  std::array<LineBelief, 4> feel;        ///< Texture order
  std::array<LineBelief, 4> appearance;
  /// The greenhouse-wide shift of every texture's line (intercept only: j00, h0 used), learned
  /// from the visits of all textures: a stiffer mix or another lamp moves every texture alike,
  /// and all containers together learn it long before each texture has enough of its own.
  LineBelief feel_shift;
  LineBelief appearance_shift;
};

struct RefitParams {
  bool enabled = true;
  /// Prior 1-sigma of the calibrated line's intercept and slope: how far a greenhouse may lie
  /// from the calibration. Feel in ln k (0.7: a factor 2 in stiffness), appearance in L*.
  double feel_intercept_sigma = 0.7;
  double feel_slope_sigma = 1.0;
  double appearance_intercept_sigma = 6.0;
  double appearance_slope_sigma = 5.0;
  /// Visits of one container are not independent (its persistent offset): each visit counts as
  /// 1/this of an independent one.
  double visits_per_independent = 3.0;
  double gate_sigma = 4.0;        ///< a visit this far from the line is not learned from
  double max_anchor_frac = 1.05;  ///< anchors wetter than this (appearance saturates) are skipped
  int min_updates_for_sigma = 8;  ///< residual scatter is trusted from this many visits on
  /// A texture's line is refitted only from visits of at least this many containers: each
  /// container's probe has its own persistent error (salinity, temperature), which a few
  /// containers would carry into the whole texture's line.
  int min_containers = 4;
};
void add_refit_keys(common::Schema& schema, const std::string& prefix = "assessment.refit");
RefitParams refit_params_from(const common::Params& p,
                              const std::string& prefix = "assessment.refit");

/// `base` with each texture's feel and appearance lines replaced by the refitted ones (when
/// enabled, learned from at least one visit and from `containers[t]` >= min_containers
/// containers of that texture) and their sigmas raised to the scatter seen; a texture without
/// a line of its own yet takes the greenhouse-wide shift (once min_containers containers of
/// all textures together have anchored visits).
AssessmentParams refitted_params(const AssessmentParams& base, const TextureRefits& r,
                                 const RefitParams& rp, const std::array<int, 4>& containers);

/// What one visit taught (for the record).
struct RefitUpdate {
  bool feel = false, appearance = false;
  std::string note;
};

/// Learns from one visit of a container of texture f.texture: needs an "ok" probe reading (the
/// anchor) and the modality's own measurement; `base` gives the prior line and sigmas.
/// `anchor_persistent_sigma_pct`: the probe's between-container error for this texture (pp,
/// HistoryParams::anchor_sigma_pct), which adds to each visit's anchor variance.
RefitUpdate update_refits(TextureRefits& r, const VisitFeatures& f, const AssessmentParams& base,
                          const RefitParams& rp, double time_s,
                          double anchor_persistent_sigma_pct = 0.0);

}  // namespace iwm::probe
