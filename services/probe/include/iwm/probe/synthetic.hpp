#pragma once
// Seeded synthetic visits for tests and the assessment benchmark: a true available water per
// visit, the probe read through the full simulated chain (SimProbeBackend + ProbeReader +
// calibration), and compliance / lightness from the forward soil models with the scatter a
// real visit has (per-container soil variation, arm estimate error, exposure). Pure.

#include <cstdint>
#include <vector>

#include "iwm/probe/assessment.hpp"
#include "iwm/probe/probe.hpp"

namespace iwm::probe {

struct SyntheticVisitParams {
  std::uint32_t seed = 1;
  double soil_temperature_mean_c = 22.0;  ///< the sim thermistor reads it (probe sim.thermistor)
  double soil_temperature_sigma_c = 2.0;
  double stiffness_container_sigma_log = 0.15;  ///< soil-to-soil variation of ln k
  double compliance_estimate_sigma_log = 0.10;  ///< the arm's estimate error of ln c
  double lightness_container_sigma = 1.5;       ///< soil-to-soil variation of L* (organic matter)
  double exposure_sigma = 0.08;  ///< relative camera exposure error (gain on linear light)
  double lightness_noise = 0.5;                 ///< per-image L* noise
  bool reference_patch = true;                  ///< the white patch is seen (normalises exposure)
  std::uint64_t pad_uses_at_start = 0;          ///< pads already used (corrosion drift)
  bool age_pads = false;                        ///< false: every visit sees pads of that age
  double drift_per_use = -1.0;                  ///< < 0: the probe config's sim.drift_per_use
  double p_missing_probe = 0.0;                 ///< probability a modality is absent
  double p_missing_feel = 0.0;
  double p_missing_appearance = 0.0;
  double p_stone = 0.0;          ///< the arm hits a stone: status rigid_obstacle
  double prior_sigma_pct = 0.0;  ///< > 0: a water-balance prior with this error
  double aw_min = 0.0;           ///< true available water range, fraction
  double aw_max = 1.0;
};

struct SyntheticVisit {
  Texture texture;
  double true_available_water_pct;
  VisitFeatures features;
};

/// `n` visits, textures cycling coarse .. fine, hydraulics from common::typical_hydraulics.
std::vector<SyntheticVisit> make_synthetic_visits(int n, const SyntheticVisitParams& sp,
                                                  const ProbeConfig& probe_config);

}  // namespace iwm::probe
