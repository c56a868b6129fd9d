#include "iwm/probe/synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "iwm/probe/soil_models.hpp"

namespace iwm::probe {

std::vector<SyntheticVisit> make_synthetic_visits(int n, const SyntheticVisitParams& sp,
                                                  const ProbeConfig& cfg) {
  std::mt19937 rng(sp.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  SimProbeParams sim = cfg.sim;
  sim.seed = sp.seed * 7919u + 1u;
  if (sp.drift_per_use >= 0.0) sim.drift_per_use = sp.drift_per_use;
  SimProbeBackend backend(cfg.reader.front_end, sim);
  ReaderParams rp = cfg.reader;
  rp.pad_uses_at_start = sp.pad_uses_at_start;
  ProbeReader reader(backend, fit_calibrations(cfg), rp);

  const Texture textures[] = {Texture::Coarse, Texture::ModeratelyCoarse, Texture::Medium,
                              Texture::Fine};
  std::vector<SyntheticVisit> out;
  out.reserve(static_cast<std::size_t>(std::max(0, n)));
  for (int i = 0; i < n; ++i) {
    SyntheticVisit v;
    v.texture = textures[i % 4];
    const auto hyd = common::typical_hydraulics(v.texture);
    const double a = sp.aw_min + (sp.aw_max - sp.aw_min) * uni(rng);
    v.true_available_water_pct = 100.0 * a;
    VisitFeatures& f = v.features;
    f.texture = v.texture;
    f.field_capacity = hyd.field_capacity;
    f.wilting_point = hyd.wilting_point;
    const double vwc = vwc_from_available_water(a, hyd.field_capacity, hyd.wilting_point);

    // Draw every random number every time so the modalities stay independent of the missing /
    // stone switches (a visit differs only in what was dropped).
    const double temp = sp.soil_temperature_mean_c + sp.soil_temperature_sigma_c * gauss(rng);
    const double k_var = sp.stiffness_container_sigma_log * gauss(rng);
    const double c_err = sp.compliance_estimate_sigma_log * gauss(rng);
    const double l_var = sp.lightness_container_sigma * gauss(rng);
    const double gain = 1.0 + sp.exposure_sigma * gauss(rng);
    const double l_noise = sp.lightness_noise * gauss(rng);
    const double prior_err = sp.prior_sigma_pct * gauss(rng);
    const bool miss_probe = uni(rng) < sp.p_missing_probe;
    const bool miss_feel = uni(rng) < sp.p_missing_feel;
    const bool miss_app = uni(rng) < sp.p_missing_appearance;
    const bool stone = uni(rng) < sp.p_stone;

    backend.set_truth("bench", {v.texture, vwc, temp});
    if (!sp.age_pads) reader.set_pad_uses(sp.pad_uses_at_start);
    const ProbeReading r = reader.read("bench", v.texture, 0.03, 1.0);
    if (!miss_probe) f.probe = ProbeFeature{r.vwc, quality_name(r.quality), r.vwc_std};

    if (!miss_feel) {
      const double k = expected_stiffness_n_per_m(v.texture, a) * std::exp(k_var);
      FeelFeature fe;
      fe.compliance_m_per_n = stone ? 1.0 / 2.0e5 : std::exp(c_err) / k;
      fe.status = stone ? "rigid_obstacle" : "ok";
      f.feel = fe;
    }
    if (!miss_app) {
      AppearanceFeature ap;
      // The exposure error is a gain on linear light (L* is not linear in it).
      const double l_true = expected_lightness(v.texture, a) + l_var;
      auto exposed = [&](double l) {
        return lightness_from_luminance(std::min(1.0, gain * luminance_from_lightness(l)));
      };
      ap.lightness = std::clamp(exposed(l_true) + l_noise, 0.0, 100.0);
      ap.chroma = expected_chroma(v.texture, a);
      ap.reference_lightness = sp.reference_patch ? exposed(95.0) : 0.0;
      ap.soil_pixels = 5000;
      f.appearance = ap;
    }
    if (sp.prior_sigma_pct > 0.0) {
      f.prior = PriorFeature{100.0 * a + prior_err, sp.prior_sigma_pct};
    }
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace iwm::probe
