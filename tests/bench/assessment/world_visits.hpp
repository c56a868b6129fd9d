#pragma once
// Visits of the simulated world for the assessment's evaluation: a greenhouse of containers of
// every texture runs a season in iwm_sim_core (FAO-56 balance, its weather, its soil stiffness
// truth); each container is visited once a day and every visit is measured through the
// graph's own sensor models where they are pure functions: the probe's SimProbeBackend +
// ProbeReader + calibration, the arm's sampler against its simulated arm and soil
// (arm::run_scenario), and the scheduler's water balance as the prior. The camera's soil
// colour is reproduced from iwm/probe/soil_models.hpp with an exposure gain on linear light
// and the white patch (docs/assessment.md section 5 says why).

#include <cstdint>
#include <string>
#include <vector>

#include "iwm/probe/assessment.hpp"
#include "iwm/probe/history.hpp"
#include "iwm/probe/probe.hpp"

namespace iwm::probe::eval {

struct WorldEvalParams {
  std::uint32_t seed = 1;        ///< world (weather, initial state) and sensor noise
  int containers_per_texture = 6;
  double days = 84.0;            ///< one visit per container and day
  double stone_probability = 0.0;
  // Variation the simulated world does not have (its stiffness is the model exactly):
  double stiffness_container_sigma_log = 0.15;  ///< per container, persistent
  double stiffness_spot_sigma_log = 0.08;       ///< per visit (where the tip lands)
  double lightness_container_sigma = 1.5;       ///< per container (organic matter), L*
  double lightness_noise = 0.5;                 ///< per image, L*
  double exposure_sigma_log = 0.15;             ///< camera gain on linear light, per image
  double patch_noise = 0.3;                     ///< L* of the white patch, per image
  double soil_temperature_mean_c = 22.0;        ///< the probe reader assumes 22 degC
  double soil_temperature_sigma_c = 2.0;
  bool run_arm = true;  ///< false: no feel (fast; fitting of probe/appearance only)
};

/// One visit with everything the variants of the bench need.
struct WorldVisit {
  std::uint32_t world_seed = 0;  ///< containers of different seeds are different containers
  std::string container_id;
  Texture texture = Texture::Medium;
  double day = 0.0;
  double true_available_water_pct = 0.0;  ///< the world's 100 (1 - D_r / TAW)
  double true_vwc = 0.0;
  double soil_temperature_c = 22.0;
  /// probe, feel and appearance (with the white patch) as measured; prior empty.
  VisitFeatures features;
  double lightness_no_patch = 0.0;  ///< the same image's L* (the patch is not used)
  /// The scheduler's water-balance belief predicted to the visit (before its update).
  PriorFeature prior;
  /// The same with the belief updated by the history-corrected assessment (a scheduler with
  /// assessment.history enabled): the per-container offsets learned causally, visit by visit.
  PriorFeature prior_history;
  /// The container's persistent feel / appearance offsets the bench drew, in pp of AWC of the
  /// shipped inverse models (for the report's check of what the history learned; never given
  /// to the assessment).
  double true_feel_offset_pct = 0.0;
  double true_appearance_offset_pct = 0.0;
};

/// Runs the season. The water-balance prior is updated with the assessment of `params`
/// (all modalities + prior), as the scheduler does; irrigation is decided from the truth with
/// random thresholds so the visits cover 0-100 % (this evaluates the assessment, not the
/// irrigation policy).
std::vector<WorldVisit> make_world_visits(const WorldEvalParams& wp, const ProbeConfig& probe,
                                          const AssessmentParams& params,
                                          const HistoryParams& history = HistoryParams());

/// Reads the probe again for a visit with pads already used `pad_uses` times (drift), the soil
/// `temperature_offset_c` warmer than in the visit.
ProbeFeature reread_probe(const WorldVisit& v, const ProbeConfig& probe, std::uint64_t pad_uses,
                          std::uint32_t seed, double temperature_offset_c = 0.0);

/// Least-squares calibration of the inverse models and their scatter from visits with known
/// truth (the fit seed range): per texture ln k = ln k_WP - beta a and L* = L_dry - dL a
/// (0 <= a <= 1), the residual sigmas, the probe's absolute/relative sigma and the camera's
/// exposure sigma (from the same images without the white patch).
AssessmentParams fit_params(const std::vector<WorldVisit>& visits, AssessmentParams start);

/// The between-container standard deviation of feel's and appearance's error about the truth
/// per texture (pp of AWC, the history filter's prior): per container the mean error, their
/// variance less the mean within-container variance / visits. Fit seeds only.
HistoryParams fit_history(const std::vector<WorldVisit>& visits, const AssessmentParams& params,
                          HistoryParams start);
std::string history_yaml(const HistoryParams& h);

/// YAML of the fitted assessment keys (to paste under `probe:` and into the defaults).
std::string params_yaml(const AssessmentParams& p);

}  // namespace iwm::probe::eval
