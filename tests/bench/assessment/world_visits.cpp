#include "world_visits.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <sstream>

#include "iwm/arm/params.hpp"
#include "iwm/arm/simulate.hpp"
#include "iwm/probe/soil_models.hpp"
#include "iwm/scheduler/water_balance.hpp"
#include "iwm/sim/world.hpp"

namespace iwm::probe::eval {
namespace {

constexpr double kDay = 86400.0;
constexpr double kWhiteL = 95.0;  // L* of the white patch under the reference illumination

common::Greenhouse make_greenhouse(int per_texture) {
  common::Greenhouse gh;
  const Texture textures[] = {Texture::Coarse, Texture::ModeratelyCoarse, Texture::Medium,
                              Texture::Fine};
  int n = 0;
  for (int i = 0; i < per_texture; ++i) {
    for (Texture t : textures) {
      common::ContainerSpec c;
      c.id = "c" + std::to_string(++n);
      c.slot = "s" + std::to_string(n);
      c.texture = t;
      const auto h = common::typical_hydraulics(t);
      c.field_capacity = h.field_capacity;
      c.wilting_point = h.wilting_point;
      c.planted_day = -10.0 * (i % 4);  // a few growth stages
      gh.layout.slots[c.slot] = Eigen::Vector2d(0.5 * n, 2.0);
      gh.containers.push_back(c);
    }
  }
  return gh;
}

ProbeReader make_reader(SimProbeBackend& backend, const ProbeConfig& cfg, std::uint64_t uses) {
  ReaderParams rp = cfg.reader;
  rp.pad_uses_at_start = uses;
  return ProbeReader(backend, fit_calibrations(cfg), rp);
}

ProbeFeature to_feature(const ProbeReading& r) {
  return ProbeFeature{r.vwc, quality_name(r.quality), r.vwc_std};
}

}  // namespace

std::vector<WorldVisit> make_world_visits(const WorldEvalParams& wp, const ProbeConfig& cfg,
                                          const AssessmentParams& params,
                                          const HistoryParams& history) {
  const common::Greenhouse gh = make_greenhouse(wp.containers_per_texture);
  sim::WorldParams world_params;
  world_params.stone_probability = wp.stone_probability;
  sim::World world(gh, world_params, wp.seed);

  std::mt19937 rng(wp.seed * 2654435761u + 17u);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);

  SimProbeParams sim = cfg.sim;
  sim.seed = wp.seed * 7919u + 1u;
  SimProbeBackend backend(cfg.reader.front_end, sim);
  ProbeReader reader = make_reader(backend, cfg, 0);

  const arm::ArmConfig arm_cfg = arm::default_arm_config();

  // Per container: persistent soil variation, the scheduler's belief, irrigation thresholds.
  struct Box {
    double k_var;
    double l_var;
    std::unique_ptr<scheduler::WaterBalance> belief;
    // A second scheduler whose assessment removes the learned offsets (history enabled).
    std::unique_ptr<scheduler::WaterBalance> belief_history;
    ContainerOffsets offsets;
  };
  std::map<std::string, Box> boxes;
  for (const auto& c : gh.containers) {
    scheduler::WaterState init;
    init.depletion_mm = 0.5 * c.raw_mm();
    init.variance_mm2 = std::pow(0.8 * c.raw_mm(), 2);
    init.time_s = 0.0;
    Box b{wp.stiffness_container_sigma_log * gauss(rng), wp.lightness_container_sigma * gauss(rng),
          std::make_unique<scheduler::WaterBalance>(c, scheduler::WaterBalanceParams{}, init),
          std::make_unique<scheduler::WaterBalance>(c, scheduler::WaterBalanceParams{}, init),
          ContainerOffsets{}};
    boxes.emplace(c.id, std::move(b));
  }

  std::vector<WorldVisit> out;
  const int days = static_cast<int>(wp.days);
  unsigned arm_seed = wp.seed * 1000u;
  for (int day = 0; day < days; ++day) {
    // Visits of the day at random hours 8-18, in time order.
    std::vector<std::pair<double, std::size_t>> order;
    for (std::size_t i = 0; i < gh.containers.size(); ++i) {
      order.emplace_back(day * kDay + (8.0 + 10.0 * uni(rng)) * 3600.0, i);
    }
    std::sort(order.begin(), order.end());
    for (const auto& [t, i] : order) {
      const common::ContainerSpec& spec = gh.containers[i];
      Box& box = boxes.at(spec.id);
      world.advance_to(t);
      const sim::ContainerTruth truth = world.truth(spec.id);
      WorldVisit v;
      v.world_seed = wp.seed;
      v.container_id = spec.id;
      v.texture = spec.texture;
      v.day = t / kDay;
      v.true_available_water_pct = truth.available_water_pct;
      v.true_vwc = truth.vwc;
      VisitFeatures& f = v.features;
      f.texture = spec.texture;
      f.field_capacity = spec.field_capacity;
      f.wilting_point = spec.wilting_point;
      const double a =
          available_water_frac(truth.vwc, spec.field_capacity, spec.wilting_point);

      // Probe: the graph's sim chain (SimTruth.vwc through the resistive model).
      v.soil_temperature_c = wp.soil_temperature_mean_c + wp.soil_temperature_sigma_c * gauss(rng);
      backend.set_truth(spec.id, {spec.texture, truth.vwc, v.soil_temperature_c});
      reader.set_pad_uses(0);
      f.probe = to_feature(reader.read(spec.id, spec.texture, 0.003, 1.0));

      // Feel: the arm's sampler on its simulated arm, soil stiffness = SimTruth's (the same
      // soil_models truth) times the soil-to-soil variation the world lacks.
      const double spot = wp.stiffness_spot_sigma_log * gauss(rng);
      if (wp.run_arm) {
        arm::Scenario sc;
        sc.soil_stiffness_n_per_m = truth.soil_stiffness_n_per_m * std::exp(box.k_var + spot);
        sc.stone_depth_m = truth.stone_depth_m;
        sc.force_n = 10.0;
        sc.hold_s = 2.0;
        sc.max_depth_m = 0.06;
        sc.seed = ++arm_seed;
        const arm::SimOutcome o = arm::run_scenario(sc, arm_cfg.sampler, arm_cfg.sim);
        f.feel = FeelFeature{o.result.soil_compliance_m_per_n, o.result.status};
      }

      // Appearance: L* of the soil (soil_models) under a camera gain on linear light; the
      // white patch seen through the same gain.
      const double l_true = expected_lightness(spec.texture, a) + box.l_var;
      const double gain = std::exp(wp.exposure_sigma_log * gauss(rng));
      const double l_noise = wp.lightness_noise * gauss(rng);
      const double w_noise = wp.patch_noise * gauss(rng);
      AppearanceFeature ap;
      ap.lightness = std::clamp(
          lightness_from_luminance(std::min(1.0, gain * luminance_from_lightness(l_true))) +
              l_noise,
          0.0, 100.0);
      ap.chroma = expected_chroma(spec.texture, a);
      ap.reference_lightness = std::clamp(
          lightness_from_luminance(std::min(1.0, gain * luminance_from_lightness(kWhiteL))) +
              w_noise,
          0.0, 100.0);
      ap.soil_pixels = 5000;
      f.appearance = ap;
      v.lightness_no_patch = ap.lightness;

      // Prior: the scheduler's belief predicted to now; then updated with the fused posterior.
      box.belief->predict(t);
      v.prior = PriorFeature{box.belief->available_water_pct(),
                             std::max(1.0, 100.0 * box.belief->sigma_mm() / spec.taw_mm())};
      VisitFeatures with_prior = f;
      with_prior.prior = v.prior;
      const Assessment post = assess(with_prior, params);
      if (post.valid) box.belief->set_estimate(post.available_water_pct, post.sigma_pct);
      // The same with history: the correction from the visits before, then learn from this one.
      box.belief_history->predict(t);
      v.prior_history =
          PriorFeature{box.belief_history->available_water_pct(),
                       std::max(1.0, 100.0 * box.belief_history->sigma_mm() / spec.taw_mm())};
      {
        std::vector<TexturedOffsets> all;
        for (const auto& c : gh.containers) all.push_back({c.texture, &boxes.at(c.id).offsets});
        const PopulationOffsets pop = population_offsets(all, history, t);
        const HistoryCorrection hc =
            history_correction(box.offsets, spec.texture, history, t, &pop);
        VisitFeatures fh = f;
        fh.prior = v.prior_history;
        const Assessment post_h = assess(fh, params, &hc);
        if (post_h.valid) {
          box.belief_history->set_estimate(post_h.available_water_pct, post_h.sigma_pct);
        }
        update_offsets(box.offsets, f, params, history, t);
      }
      {
        const TextureModel& m = params.texture[static_cast<std::size_t>(spec.texture)];
        v.true_feel_offset_pct =
            -100.0 * box.k_var / std::log(m.stiffness_dry_n_per_m / m.stiffness_fc_n_per_m);
        v.true_appearance_offset_pct = -100.0 * box.l_var / m.lightness_drop_fc;
      }

      // Irrigation from the truth with random thresholds (coverage of 0-100 %).
      if (truth.available_water_pct < 45.0 * uni(rng)) {
        const double target = 0.7 + 0.35 * uni(rng);
        const double mm = std::max(0.0, target * spec.taw_mm() - (spec.taw_mm() - truth.depletion_mm));
        const double litres = spec.litres_for_mm(mm);
        world.apply_irrigation(spec.id, litres);
        box.belief->irrigate_mm(mm);
        box.belief_history->irrigate_mm(mm);
      }
      out.push_back(std::move(v));
    }
  }
  return out;
}

ProbeFeature reread_probe(const WorldVisit& v, const ProbeConfig& cfg, std::uint64_t pad_uses,
                          std::uint32_t seed, double temperature_offset_c) {
  SimProbeParams sim = cfg.sim;
  sim.seed = seed;
  SimProbeBackend backend(cfg.reader.front_end, sim);
  ProbeReader reader = make_reader(backend, cfg, pad_uses);
  backend.set_truth(v.container_id,
                    {v.texture, v.true_vwc, v.soil_temperature_c + temperature_offset_c});
  return to_feature(reader.read(v.container_id, v.texture, 0.003, 1.0));
}

namespace {
/// y = c0 + c1 x by least squares; residual std.
void line_fit(const std::vector<double>& x, const std::vector<double>& y, double& c0, double& c1,
              double& sd) {
  const double n = static_cast<double>(x.size());
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx += x[i];
    my += y[i];
  }
  mx /= n;
  my /= n;
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  c1 = sxy / sxx;
  c0 = my - c1 * mx;
  double ss = 0;
  for (std::size_t i = 0; i < x.size(); ++i) ss += std::pow(y[i] - c0 - c1 * x[i], 2);
  sd = std::sqrt(ss / std::max(1.0, n - 2.0));
}
}  // namespace

AssessmentParams fit_params(const std::vector<WorldVisit>& visits, AssessmentParams p) {
  for (int ti = 0; ti < 4; ++ti) {
    std::vector<double> fa, lnk, la, l;
    for (const auto& v : visits) {
      if (static_cast<int>(v.texture) != ti) continue;
      const double a = v.true_available_water_pct / 100.0;
      const auto& f = v.features;
      if (f.feel && f.feel->status == "ok") {
        const double c = f.feel->compliance_m_per_n - p.robot_compliance_m_per_n;
        if (c > p.min_soil_compliance_m_per_n) {
          fa.push_back(a);
          lnk.push_back(std::log(1.0 / c));
        }
      }
      if (f.appearance && f.appearance->reference_lightness < 99.5) {
        la.push_back(a);
        l.push_back(normalise_lightness(f.appearance->lightness, f.appearance->reference_lightness,
                                        p.reference_white_l));
      }
    }
    TextureModel& m = p.texture[static_cast<std::size_t>(ti)];
    double c0, c1, sd;
    if (fa.size() > 10) {
      line_fit(fa, lnk, c0, c1, sd);  // ln k = ln k_WP - beta a
      m.stiffness_dry_n_per_m = std::exp(c0);
      m.stiffness_fc_n_per_m = std::exp(c0 + c1);
      m.feel_sigma_log = sd;
    }
    if (la.size() > 10) {
      line_fit(la, l, c0, c1, sd);  // L = L_dry - dL a
      m.lightness_dry = c0;
      m.lightness_drop_fc = -c1;
      m.appearance_sigma_l = sd;
    }
  }
  // Exposure without the white patch: the same images' L* about the fitted lines has the extra
  // variance ((L + 16)/3)^2 s_g^2 (s_g: sigma of ln gain); s_g^2 by least squares.
  {
    double num = 0.0, den = 0.0;
    for (const auto& v : visits) {
      const auto& f = v.features;
      if (!f.appearance) continue;
      const TextureModel& m = p.texture[static_cast<std::size_t>(v.texture)];
      const double a = v.true_available_water_pct / 100.0;
      const double e = v.lightness_no_patch - (m.lightness_dry - m.lightness_drop_fc * a);
      const double s = (v.lightness_no_patch + 16.0) / 3.0;
      num += s * s * (e * e - m.appearance_sigma_l * m.appearance_sigma_l);
      den += s * s * s * s;
    }
    if (den > 0.0) p.exposure_sigma_log = std::sqrt(std::max(0.0, num / den));
  }
  // Probe: r^2 = s_abs^2 + s_rel^2 theta^2 (least squares in theta^2), r = vwc - truth.
  std::vector<double> th2, r2;
  for (const auto& v : visits) {
    const auto& f = v.features;
    if (!f.probe || f.probe->quality != "ok") continue;
    th2.push_back(v.true_vwc * v.true_vwc);
    r2.push_back(std::pow(f.probe->vwc - v.true_vwc, 2));
  }
  if (th2.size() > 10) {
    double c0, c1, sd;
    line_fit(th2, r2, c0, c1, sd);
    p.probe_sigma_vwc = std::sqrt(std::max(1e-8, c0));
    p.probe_sigma_rel = std::sqrt(std::max(0.0, c1));
  }
  return p;
}

HistoryParams fit_history(const std::vector<WorldVisit>& visits, const AssessmentParams& params,
                          HistoryParams h) {
  // [modality][texture]: per container sum, sum of squares, count of (estimate - truth).
  struct Acc {
    double s = 0.0, s2 = 0.0;
    int n = 0;
  };
  std::map<std::string, Acc> acc[3];  // feel, appearance, probe
  std::map<std::string, int> texture_of;
  for (const auto& v : visits) {
    const std::string key = std::to_string(v.world_seed) + "/" + v.container_id;
    texture_of[key] = static_cast<int>(v.texture);
    const ModalityEstimate e[3] = {estimate_feel(v.features, params),
                                   estimate_appearance(v.features, params),
                                   estimate_probe(v.features, params)};
    for (int m = 0; m < 3; ++m) {
      if (!e[m].valid || (m == 2 && v.features.probe->quality != "ok")) continue;
      const double r = e[m].raw_pct - v.true_available_water_pct;
      Acc& a = acc[m][key];
      a.s += r;
      a.s2 += r * r;
      ++a.n;
    }
  }
  for (int m = 0; m < 3; ++m) {
    for (int ti = 0; ti < 4; ++ti) {
      std::vector<double> means;
      double within = 0.0;  // mean of (within-container variance / n)
      for (const auto& [id, a] : acc[m]) {
        if (texture_of[id] != ti || a.n < 3) continue;
        const double mean = a.s / a.n;
        means.push_back(mean);
        within += (a.s2 - a.n * mean * mean) / (a.n - 1) / a.n;
      }
      if (means.size() < 3) continue;
      within /= static_cast<double>(means.size());
      double mm = 0.0;
      for (double x : means) mm += x;
      mm /= static_cast<double>(means.size());
      double var = 0.0, ms = 0.0;
      for (double x : means) {
        var += (x - mm) * (x - mm);
        ms += x * x;
      }
      var /= static_cast<double>(means.size() - 1);
      ms /= static_cast<double>(means.size());
      const auto t = static_cast<std::size_t>(ti);
      if (m == 2) {
        // The probe's persistent error about the truth, its texture-wide bias included.
        h.anchor_sigma_pct[t] = std::sqrt(std::max(0.0, ms - within));
      } else {
        (m == 0 ? h.feel_container_sigma_pct : h.appearance_container_sigma_pct)[t] =
            std::sqrt(std::max(0.0, var - within));
      }
    }
  }
  return h;
}

std::string history_yaml(const HistoryParams& h) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "    history:\n      feel_container_sigma_pct: [%.2f, %.2f, %.2f, %.2f]\n"
                "      appearance_container_sigma_pct: [%.2f, %.2f, %.2f, %.2f]\n"
                "      anchor_sigma_pct: [%.2f, %.2f, %.2f, %.2f]\n",
                h.feel_container_sigma_pct[0], h.feel_container_sigma_pct[1],
                h.feel_container_sigma_pct[2], h.feel_container_sigma_pct[3],
                h.appearance_container_sigma_pct[0], h.appearance_container_sigma_pct[1],
                h.appearance_container_sigma_pct[2], h.appearance_container_sigma_pct[3],
                h.anchor_sigma_pct[0], h.anchor_sigma_pct[1], h.anchor_sigma_pct[2],
                h.anchor_sigma_pct[3]);
  return buf;
}

std::string params_yaml(const AssessmentParams& p) {
  std::ostringstream os;
  const char* names[4] = {"coarse", "moderately_coarse", "medium", "fine"};
  char buf[256];
  os << "  assessment:\n    texture:\n";
  for (int i = 0; i < 4; ++i) {
    const TextureModel& m = p.texture[static_cast<std::size_t>(i)];
    std::snprintf(buf, sizeof buf, "      %s: [%.0f, %.0f, %.2f, %.2f, %.3f, %.2f]\n", names[i],
                  m.stiffness_dry_n_per_m, m.stiffness_fc_n_per_m, m.lightness_dry,
                  m.lightness_drop_fc, m.feel_sigma_log, m.appearance_sigma_l);
    os << buf;
  }
  std::snprintf(buf, sizeof buf,
                "    probe_sigma_vwc: %.4f\n    probe_sigma_rel: %.4f\n    exposure_sigma_log: %.3f\n",
                p.probe_sigma_vwc, p.probe_sigma_rel, p.exposure_sigma_log);
  os << buf;
  return os.str();
}

}  // namespace iwm::probe::eval
