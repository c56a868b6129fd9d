#include "iwm/probe/history.hpp"

#include <algorithm>
#include <cmath>

namespace iwm::probe {
namespace {

std::size_t texture_index(Texture t) { return static_cast<std::size_t>(t); }

/// The modality's sigma with the between-container part taken out (what one visit scatters
/// about the container's own line), floored.
double visit_variance(double sigma_pct, double prior_sigma_pct, const HistoryParams& h) {
  return std::max(sigma_pct * sigma_pct - prior_sigma_pct * prior_sigma_pct,
                  h.min_visit_sigma_pct * h.min_visit_sigma_pct);
}

ModalityCorrection correction(const OffsetState& s, double prior_sigma_pct, double anchor_sigma_pct,
                              const HistoryParams& h, double time_s) {
  ModalityCorrection c;
  c.active = h.enabled;
  c.offset_pct = s.offset_pct;
  // Learned against the probe, the offset is still wrong by the probe's own persistent error.
  c.variance_pct2 =
      offset_variance(s, prior_sigma_pct, h, time_s) + anchor_sigma_pct * anchor_sigma_pct;
  c.prior_variance_pct2 = prior_sigma_pct * prior_sigma_pct;
  c.min_visit_sigma_pct = h.min_visit_sigma_pct;
  c.visit_scale = visit_scale(s, h);
  c.updates = s.updates;
  return c;
}

struct Ref {
  double w = 0.0, wm = 0.0;
  void add(const ModalityEstimate& e) {
    if (!e.valid || !std::isfinite(e.raw_pct) || !(e.sigma_pct > 0.0)) return;
    w += 1.0 / (e.sigma_pct * e.sigma_pct);
    wm += e.raw_pct / (e.sigma_pct * e.sigma_pct);
  }
};

/// One scalar Kalman step of `s` with the residual `z` (modality minus reference) of variance
/// `r2` (the modality's per-visit variance plus the reference's).
void learn(OffsetState& s, const ModalityEstimate& own, double prior_sigma_pct, const Ref& ref,
           const HistoryParams& h, double time_s, OffsetUpdate& u) {
  if (!own.valid || !std::isfinite(own.raw_pct)) {
    u.note = "modality not valid";
    return;
  }
  if (!(ref.w > 0.0)) {
    u.note = "no reference: the probe (the anchor) did not read ok";
    return;
  }
  u.reference_pct = ref.wm / ref.w;
  u.residual_pct = own.raw_pct - u.reference_pct;
  if (u.reference_pct < 0.0 || u.reference_pct > 100.0) {
    u.note = "reference outside 0-100 % (the inverse models hold inside)";
    return;
  }
  const double p = offset_variance(s, prior_sigma_pct, h, time_s);
  const double v_model = visit_variance(own.sigma_pct, prior_sigma_pct, h);
  // The visit's own scatter as this container has shown it (never above the full sigma).
  const double v =
      std::min(v_model * visit_scale(s, h), std::max(v_model, own.sigma_pct * own.sigma_pct));
  const double ref2 = 1.0 / ref.w;
  const double sv = p + v + ref2;
  double e = u.residual_pct - s.offset_pct;
  const double lim = h.gate_sigma * std::sqrt(sv);
  if (std::abs(e) > lim) {
    e = std::copysign(lim, e);
    u.clipped = true;
  }
  const double k = p / sv;
  const double bound = h.max_offset_sigma * prior_sigma_pct;
  s.offset_pct = std::clamp(s.offset_pct + k * e, -bound, bound);
  s.variance_pct2 = (1.0 - k) * p;
  s.scatter_ratio_sum += (e * e - p - ref2) / v_model;
  s.time_s = time_s;
  ++s.updates;
  u.updated = true;
}

}  // namespace

HistoryParams::HistoryParams() {
  // Fitted by `iwm_assessment_bench --fit --seed 1 --fit-seeds 20` (between-container standard
  // deviation of each modality's error about the truth, per texture; seeds 1..20 only).
  feel_container_sigma_pct = {11.67, 6.32, 4.95, 3.66};
  appearance_container_sigma_pct = {7.03, 8.53, 9.70, 10.35};
  anchor_sigma_pct = {1.03, 1.71, 2.07, 0.57};
}

void add_history_keys(common::Schema& schema, const std::string& prefix) {
  const HistoryParams d;
  auto list = [](const std::array<double, 4>& a) {
    return std::vector<double>(a.begin(), a.end());
  };
  schema
      .add_bool(prefix + ".enabled", d.enabled,
                "learn each container's persistent feel/appearance offset from its own visits "
                "and remove it (docs/assessment.md section 3a)")
      .add_double_list(prefix + ".feel_container_sigma_pct", list(d.feel_container_sigma_pct), "%",
                       4, 0.0, 100.0,
                       "between-container 1-sigma of the feel offset per texture (coarse, "
                       "moderately_coarse, medium, fine): the filter's prior")
      .add_double_list(prefix + ".appearance_container_sigma_pct",
                       list(d.appearance_container_sigma_pct), "%", 4, 0.0, 100.0,
                       "between-container 1-sigma of the appearance offset per texture")
      .add_double_list(prefix + ".anchor_sigma_pct", list(d.anchor_sigma_pct), "%", 4, 0.0, 100.0,
                       "1-sigma of the probe's own persistent error per texture (added to a "
                       "learned offset's variance)")
      .add_double(prefix + ".drift_pct2_per_day", d.drift_pct2_per_day, "%^2/day", 0.0, 100.0,
                  "random-walk growth of an offset's variance (the soil changes over a season)")
      .add_double(prefix + ".gate_sigma", d.gate_sigma, "sigma", 0.5, 100.0,
                  "a visit's innovation is clipped to this many sigma (outliers move it boundedly)")
      .add_double(prefix + ".max_offset_sigma", d.max_offset_sigma, "", 0.0, 100.0,
                  "|offset| is bounded by this many container sigmas")
      .add_double(prefix + ".min_visit_sigma_pct", d.min_visit_sigma_pct, "%", 0.1, 50.0,
                  "floor of a modality's per-visit sigma once its offset is removed")
      .add_bool(prefix + ".centre_on_population", d.centre_on_population,
                "remove the greenhouse-wide mean of the learned offsets (a bias all containers "
                "share is the probe's, not theirs)")
      .add_int(prefix + ".min_population", d.min_population, "", 1, 100000,
               "containers with a learned offset needed to centre on their mean")
      .add_double(prefix + ".scatter_prior_visits", d.scatter_prior_visits, "visits", 0.0, 1000.0,
                  "pseudo-visits at the model's per-visit variance the observed scatter about "
                  "the offset is shrunk towards");
}

HistoryParams history_params_from(const common::Params& p, const std::string& prefix) {
  HistoryParams h;
  h.enabled = p.get_bool(prefix + ".enabled");
  auto arr = [&](const std::string& key) {
    const auto& v = p.get_double_list(key);
    std::array<double, 4> a{};
    for (std::size_t i = 0; i < 4; ++i) a[i] = v.at(i);
    return a;
  };
  h.feel_container_sigma_pct = arr(prefix + ".feel_container_sigma_pct");
  h.appearance_container_sigma_pct = arr(prefix + ".appearance_container_sigma_pct");
  h.anchor_sigma_pct = arr(prefix + ".anchor_sigma_pct");
  h.drift_pct2_per_day = p.get_double(prefix + ".drift_pct2_per_day");
  h.gate_sigma = p.get_double(prefix + ".gate_sigma");
  h.max_offset_sigma = p.get_double(prefix + ".max_offset_sigma");
  h.min_visit_sigma_pct = p.get_double(prefix + ".min_visit_sigma_pct");
  h.centre_on_population = p.get_bool(prefix + ".centre_on_population");
  h.min_population = static_cast<int>(p.get_int(prefix + ".min_population"));
  h.scatter_prior_visits = p.get_double(prefix + ".scatter_prior_visits");
  return h;
}

double visit_scale(const OffsetState& s, const HistoryParams& h) {
  const double k0 = std::max(0.0, h.scatter_prior_visits);
  const double n = static_cast<double>(std::max(0, s.updates));
  if (!(k0 + n > 0.0) || !std::isfinite(s.scatter_ratio_sum)) return 1.0;
  return std::max(1.0, (k0 + s.scatter_ratio_sum) / (k0 + n));
}

double offset_variance(const OffsetState& s, double prior_sigma_pct, const HistoryParams& h,
                       double time_s) {
  const double prior = prior_sigma_pct * prior_sigma_pct;
  if (s.variance_pct2 < 0.0 || s.updates == 0) return prior;
  const double days = std::max(0.0, time_s - s.time_s) / 86400.0;
  // Never more uncertain than a container never seen.
  return std::min(prior, s.variance_pct2 + h.drift_pct2_per_day * days);
}

namespace {
/// The share of its offset a container has learned: 1 - P / P0 (0 for a new container).
double learned_share(const OffsetState& s, double prior_sigma_pct, const HistoryParams& h,
                     double time_s) {
  const double p0 = prior_sigma_pct * prior_sigma_pct;
  if (!(p0 > 0.0) || s.updates == 0) return 0.0;
  return std::clamp(1.0 - offset_variance(s, prior_sigma_pct, h, time_s) / p0, 0.0, 1.0);
}

void centre(ModalityCorrection& c, const OffsetState& s, double prior_sigma_pct, double mean, int n,
            const HistoryParams& h, double time_s) {
  if (!h.centre_on_population || n < h.min_population || n <= 0) return;
  const double w = learned_share(s, prior_sigma_pct, h, time_s);
  c.offset_pct -= w * mean;
  c.variance_pct2 += w * w * prior_sigma_pct * prior_sigma_pct / n;
}
}  // namespace

PopulationOffsets population_offsets(const std::vector<TexturedOffsets>& all,
                                     const HistoryParams& h, double time_s) {
  PopulationOffsets m;
  double bf = 0.0, wf = 0.0, ba = 0.0, wa = 0.0;
  for (const auto& x : all) {
    if (x.offsets == nullptr) continue;
    const std::size_t ti = texture_index(x.texture);
    if (x.offsets->feel.updates > 0) {
      bf += x.offsets->feel.offset_pct;
      wf += learned_share(x.offsets->feel, h.feel_container_sigma_pct[ti], h, time_s);
      ++m.feel_n;
    }
    if (x.offsets->appearance.updates > 0) {
      ba += x.offsets->appearance.offset_pct;
      wa += learned_share(x.offsets->appearance, h.appearance_container_sigma_pct[ti], h, time_s);
      ++m.appearance_n;
    }
  }
  m.feel_pct = wf > 1e-9 ? bf / wf : 0.0;
  m.appearance_pct = wa > 1e-9 ? ba / wa : 0.0;
  return m;
}

HistoryCorrection history_correction(const ContainerOffsets& s, Texture t, const HistoryParams& h,
                                     double time_s, const PopulationOffsets* population) {
  const double sf = h.feel_container_sigma_pct[texture_index(t)];
  const double sa = h.appearance_container_sigma_pct[texture_index(t)];
  HistoryCorrection c;
  const double an = h.anchor_sigma_pct[texture_index(t)];
  c.feel = correction(s.feel, sf, an, h, time_s);
  c.appearance = correction(s.appearance, sa, an, h, time_s);
  if (population != nullptr) {
    centre(c.feel, s.feel, sf, population->feel_pct, population->feel_n, h, time_s);
    centre(c.appearance, s.appearance, sa, population->appearance_pct, population->appearance_n, h,
           time_s);
  }
  return c;
}

OffsetsUpdate update_offsets(ContainerOffsets& s, const VisitFeatures& f, const AssessmentParams& p,
                             const HistoryParams& h, double time_s) {
  OffsetsUpdate u;
  if (!h.enabled) {
    u.feel.note = u.appearance.note = "history disabled";
    return u;
  }
  const std::size_t ti = texture_index(f.texture);
  const double sf = h.feel_container_sigma_pct[ti], sa = h.appearance_container_sigma_pct[ti];
  // Both residuals from the state before this visit (the corrections assess() used).
  const HistoryCorrection c = history_correction(s, f.texture, h, time_s);
  const ModalityEstimate probe = estimate_probe(f, p);
  const ModalityEstimate feel = estimate_feel(f, p);
  const ModalityEstimate appearance = estimate_appearance(f, p);
  const ModalityEstimate feel_c = estimate_feel(f, p, &c.feel);
  const ModalityEstimate appearance_c = estimate_appearance(f, p, &c.appearance);
  // The probe is the anchor only when it reads "ok": a drifting pad would drag both offsets.
  const bool probe_ok = probe.valid && f.probe && f.probe->quality == "ok";
  // Without the anchor feel and appearance only tell their difference, not which is off: no
  // learning (the offsets are defined against the probe).
  Ref ref_feel, ref_appearance;
  if (probe_ok) {
    ref_feel.add(probe);
    ref_appearance.add(probe);
    ref_feel.add(appearance_c);
    ref_appearance.add(feel_c);
  }
  learn(s.feel, feel, sf, ref_feel, h, time_s, u.feel);
  learn(s.appearance, appearance, sa, ref_appearance, h, time_s, u.appearance);
  return u;
}

}  // namespace iwm::probe
