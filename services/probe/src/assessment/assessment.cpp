#include "iwm/probe/assessment.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace iwm::probe {
namespace {

/// Standard deviation of a uniform distribution over 0..100 %: what "knowing nothing" is.
constexpr double kUniformSigmaPct = 100.0 / 3.4641016151377544;

int texture_index(Texture t) { return static_cast<int>(t); }

void require_finite(double v, const char* name) {
  if (!std::isfinite(v)) throw std::invalid_argument(std::string(name) + " is not finite");
}

std::string fmt(double v, int prec = 3);

ModalityEstimate make(const char* modality, double frac, double sigma_frac,
                      const AssessmentParams& p, std::string note = {},
                      const ModalityCorrection* c = nullptr) {
  ModalityEstimate e;
  e.modality = modality;
  e.valid = true;
  e.raw_pct = 100.0 * frac;
  e.sigma_pct = std::max(p.min_sigma_pct, 100.0 * sigma_frac);
  if (c != nullptr && c->active && std::isfinite(c->offset_pct) &&
      std::isfinite(c->variance_pct2) && c->variance_pct2 >= 0.0) {
    // The fitted sigma holds the between-container variance; this container's offset is now
    // known to variance_pct2 instead (ModalityCorrection). The part taken out is at most what
    // leaves the per-visit floor, and what is put back at most what was taken out.
    const double floor2 = c->min_visit_sigma_pct * c->min_visit_sigma_pct;
    const double s2 = e.sigma_pct * e.sigma_pct;
    const double persistent2 = std::clamp(std::min(c->prior_variance_pct2, s2 - floor2), 0.0, s2);
    e.raw_pct -= c->offset_pct;
    const double scale = std::isfinite(c->visit_scale) ? std::max(1.0, c->visit_scale) : 1.0;
    e.sigma_pct = std::max(p.min_sigma_pct,
                           std::sqrt(std::min(s2, (s2 - persistent2) * scale +
                                                      std::min(c->variance_pct2, persistent2))));
    if (c->updates > 0) {
      note += (note.empty() ? "" : "; ") + std::string("container offset ") +
              fmt(c->offset_pct, 2) + " +- " + fmt(std::sqrt(c->variance_pct2), 2) +
              " pp removed (learned from " + std::to_string(c->updates) + " visits)";
    }
  }
  e.available_water_pct = std::clamp(e.raw_pct, 0.0, 100.0);
  if (e.raw_pct > 100.0 + e.sigma_pct) {
    note += (note.empty() ? "" : "; ") + std::string("wetter than field capacity");
  } else if (e.raw_pct < -e.sigma_pct) {
    note += (note.empty() ? "" : "; ") + std::string("drier than the wilting point");
  }
  e.note = std::move(note);
  return e;
}

ModalityEstimate invalid(const char* modality, std::string note) {
  ModalityEstimate e;
  e.modality = modality;
  e.valid = false;
  e.note = std::move(note);
  return e;
}

std::string fmt(double v, int prec) {
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}

struct Source {
  std::size_t index;  // into Assessment::modalities
  double mu;          // unclipped, %
  double mu_clipped;  // clipped to 0..100, %
  double sigma;
};

/// Precision-weighted mean and sigma; chi2 of the sources about it. `clipped`: use the values
/// clipped to 0..100, so that two sources both saying "drier than the wilting point" (one far
/// below 0, one just below) do not count as disagreeing: the decision domain is 0..100.
void combine(const std::vector<Source>& s, bool clipped, double& mu, double& sigma, double& chi2) {
  double w = 0.0, wm = 0.0;
  for (const auto& x : s) {
    const double v = clipped ? x.mu_clipped : x.mu;
    w += 1.0 / (x.sigma * x.sigma);
    wm += v / (x.sigma * x.sigma);
  }
  mu = wm / w;
  sigma = 1.0 / std::sqrt(w);
  chi2 = 0.0;
  for (const auto& x : s) {
    const double v = clipped ? x.mu_clipped : x.mu;
    chi2 += (v - mu) * (v - mu) / (x.sigma * x.sigma);
  }
}

/// 95 % quantile of chi-square with `dof` degrees of freedom (table to 4, Wilson-Hilferty
/// beyond; at most 3 are used: 4 sources).
double chi2_quantile_95(int dof) {
  static const double kTable[5] = {0.0, 3.841, 5.991, 7.815, 9.488};
  if (dof <= 0) return 0.0;
  if (dof <= 4) return kTable[dof];
  const double k = static_cast<double>(dof), c = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - c + 1.6449 * std::sqrt(c), 3);
}

}  // namespace

AssessmentParams::AssessmentParams() {
  // Fitted by `iwm_assessment_bench --fit --seed 1 --fit-seeds 20` (40320 simulated visits of
  // world seeds 1..20; the evaluation uses seeds 2026..). Order: Texture enum.
  texture[texture_index(Texture::Coarse)] = {8030.0, 2004.0, 62.04, 20.11, 0.180, 1.55};
  texture[texture_index(Texture::ModeratelyCoarse)] = {12318.0, 1532.0, 55.05, 17.83, 0.154, 1.60};
  texture[texture_index(Texture::Medium)] = {20155.0, 1211.0, 47.93, 15.97, 0.160, 1.63};
  texture[texture_index(Texture::Fine)] = {39983.0, 792.0, 42.12, 14.10, 0.164, 1.55};
}

void add_assessment_keys(common::Schema& schema, const std::string& prefix) {
  const AssessmentParams d;
  for (Texture t : {Texture::Coarse, Texture::ModeratelyCoarse, Texture::Medium, Texture::Fine}) {
    const TextureModel& m = d.texture[texture_index(t)];
    schema.add_double_list(
        prefix + ".texture." + common::texture_name(t),
        {m.stiffness_dry_n_per_m, m.stiffness_fc_n_per_m, m.lightness_dry, m.lightness_drop_fc,
         m.feel_sigma_log, m.appearance_sigma_l},
        "N/m, N/m, L*, L*, -, L*", 6, 0.0, 1e7,
        "inverse models: [stiffness at WP, stiffness at FC, L* dry, L* drop dry->FC, "
        "sigma of ln stiffness, sigma of L*]");
  }
  schema
      .add_double(prefix + ".probe_sigma_vwc", d.probe_sigma_vwc, "m3/m3", 1e-4, 0.2,
                  "absolute probe error (1 sigma), added in quadrature to the relative one")
      .add_double(prefix + ".probe_sigma_rel", d.probe_sigma_rel, "", 0.0, 1.0,
                  "relative probe error (1 sigma / VWC): contact and temperature scatter")
      .add_double(prefix + ".drift_sigma_factor", d.drift_sigma_factor, "", 1.0, 20.0,
                  "probe sigma multiplier when the reading is drift_suspected")
      .add_double(prefix + ".robot_compliance_m_per_n", d.robot_compliance_m_per_n, "m/N", 0.0,
                  1e-2,
                  "robot compliance included in the arm's estimate, subtracted "
                  "(1 / arm.sim.robot_stiffness_n_per_m)")
      .add_double(prefix + ".min_soil_compliance_m_per_n", d.min_soil_compliance_m_per_n, "m/N",
                  0.0, 1e-2, "below this the contact is rigid (stone), not soil")
      .add_double(prefix + ".reference_white_l", d.reference_white_l, "L*", 50.0, 100.0,
                  "L* of the white patch under the reference illumination")
      .add_double(prefix + ".exposure_sigma_log", d.exposure_sigma_log, "", 0.0, 2.0,
                  "sigma of ln(camera gain) when no white patch normalises the image "
                  "(widens the appearance sigma)")
      .add_double(prefix + ".min_lightness", d.min_lightness, "L*", 0.0, 100.0,
                  "darker soil images are too dark to use")
      .add_int(prefix + ".min_soil_pixels", static_cast<std::int64_t>(d.min_soil_pixels), "px", 0,
               1e8, "fewer soil pixels: appearance unusable")
      .add_double(prefix + ".outlier_sigma", d.outlier_sigma, "sigma", 1.0, 100.0,
                  "a source this many sigmas from the others is dropped (>= 3 sources)")
      .add_double(prefix + ".min_sigma_pct", d.min_sigma_pct, "%", 0.01, 50.0,
                  "floor of any likelihood's sigma");
}

AssessmentParams assessment_params_from(const common::Params& p, const std::string& prefix) {
  AssessmentParams a;
  for (Texture t : {Texture::Coarse, Texture::ModeratelyCoarse, Texture::Medium, Texture::Fine}) {
    const std::string key = prefix + ".texture." + common::texture_name(t);
    const auto& v = p.get_double_list(key);
    if (v[0] <= v[1] || v[0] <= 0.0 || v[1] <= 0.0) {
      throw common::ConfigError(key, "stiffness at WP must exceed stiffness at FC, both > 0");
    }
    if (v[3] <= 0.0 || v[2] > 100.0) {
      throw common::ConfigError(key, "L* dry must be <= 100 and the drop > 0");
    }
    if (!(v[4] > 0.0) || !(v[5] > 0.0)) {
      throw common::ConfigError(key, "the sigmas (5th and 6th values) must be > 0");
    }
    a.texture[texture_index(t)] = {v[0], v[1], v[2], v[3], v[4], v[5]};
  }
  a.probe_sigma_vwc = p.get_double(prefix + ".probe_sigma_vwc");
  a.probe_sigma_rel = p.get_double(prefix + ".probe_sigma_rel");
  a.drift_sigma_factor = p.get_double(prefix + ".drift_sigma_factor");
  a.robot_compliance_m_per_n = p.get_double(prefix + ".robot_compliance_m_per_n");
  a.min_soil_compliance_m_per_n = p.get_double(prefix + ".min_soil_compliance_m_per_n");
  a.reference_white_l = p.get_double(prefix + ".reference_white_l");
  a.exposure_sigma_log = p.get_double(prefix + ".exposure_sigma_log");
  a.min_lightness = p.get_double(prefix + ".min_lightness");
  a.min_soil_pixels = static_cast<std::size_t>(p.get_int(prefix + ".min_soil_pixels"));
  a.outlier_sigma = p.get_double(prefix + ".outlier_sigma");
  a.min_sigma_pct = p.get_double(prefix + ".min_sigma_pct");
  return a;
}

int nrcs_band_index(double pct) {
  if (!(pct >= 25.0)) return 0;  // NaN lands in the driest band
  if (pct < 50.0) return 1;
  if (pct < 75.0) return 2;
  return 3;
}

namespace {
double phi(double x) { return 0.3989422804014327 * std::exp(-0.5 * x * x); }
double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }
/// CIE 1976: L* <-> relative luminance Y (white = 1).
double y_from_l(double l) {
  const double f = (l + 16.0) / 116.0;
  return f > 6.0 / 29.0 ? f * f * f : 3.0 * (6.0 / 29.0) * (6.0 / 29.0) * (f - 4.0 / 29.0);
}
double l_from_y(double y) {
  const double d = 6.0 / 29.0;
  const double f = y > d * d * d ? std::cbrt(y) : y / (3.0 * d * d) + 4.0 / 29.0;
  return 116.0 * f - 16.0;
}
}  // namespace

std::array<double, 4> band_probabilities(double mu, double sigma) {
  std::array<double, 4> p{};
  if (!(sigma > 0.0) || !std::isfinite(mu)) {
    p[static_cast<std::size_t>(nrcs_band_index(std::clamp(mu, 0.0, 100.0)))] = 1.0;
    return p;
  }
  const double edges[5] = {0.0, 25.0, 50.0, 75.0, 100.0};
  double total = 0.0;
  for (int i = 0; i < 4; ++i) {
    p[static_cast<std::size_t>(i)] =
        std::max(0.0, Phi((edges[i + 1] - mu) / sigma) - Phi((edges[i] - mu) / sigma));
    total += p[static_cast<std::size_t>(i)];
  }
  if (!(total > 1e-300)) {  // all mass far outside 0..100: the nearer end
    p = {};
    p[mu < 50.0 ? 0 : 3] = 1.0;
    return p;
  }
  for (auto& v : p) v /= total;
  return p;
}

double truncated_mean(double mu, double sigma) {
  if (!(sigma > 0.0)) return std::clamp(mu, 0.0, 100.0);
  const double a = (0.0 - mu) / sigma, b = (100.0 - mu) / sigma;
  const double z = Phi(b) - Phi(a);
  if (!(z > 1e-12)) return mu < 50.0 ? 0.0 : 100.0;
  return std::clamp(mu + sigma * (phi(a) - phi(b)) / z, 0.0, 100.0);
}

double luminance_from_lightness(double l) { return y_from_l(l); }
double lightness_from_luminance(double y) { return l_from_y(y); }

double normalise_lightness(double l, double white_measured, double white_ref) {
  return std::clamp(l_from_y(y_from_l(l) * y_from_l(white_ref) / y_from_l(white_measured)), 0.0,
                    100.0);
}

const char* nrcs_band(double pct) {
  static const char* kBands[4] = {"0-25", "25-50", "50-75", "75-100"};
  return kBands[nrcs_band_index(pct)];
}

const char* nrcs_description(Texture t, int band) {
  // USDA NRCS, "Estimating Soil Moisture by Feel and Appearance" (Program Aid 1619), abridged.
  static const char* kText[4][4] = {
      {"Coarse (fine sand, loamy fine sand) 0-25 %: dry, loose, will hold together if not "
       "disturbed, loose sand grains on fingers with applied pressure.",
       "Coarse 25-50 %: slightly moist, forms a very weak ball with well-defined finger marks, "
       "light coating of loose and aggregated sand grains remains on fingers.",
       "Coarse 50-75 %: moist, forms a weak ball with loose and aggregated sand grains on "
       "fingers, darkened color, moderate water staining on fingers, will not ribbon.",
       "Coarse 75-100 %: wet, forms a weak ball, loose and aggregated sand grains remain on "
       "fingers, darkened color, heavy water staining on fingers, will not ribbon."},
      {"Moderately coarse (sandy loam, fine sandy loam) 0-25 %: dry, forms a very weak ball, "
       "aggregated soil grains break away easily from the ball.",
       "Moderately coarse 25-50 %: slightly moist, forms a weak ball with defined finger marks, "
       "darkened color, no water staining on fingers, grains break away.",
       "Moderately coarse 50-75 %: moist, forms a ball with defined finger marks, very light "
       "soil/water staining on fingers, darkened color, will not slick.",
       "Moderately coarse 75-100 %: wet, forms a ball with wet outline left on hand, light to "
       "medium water staining on fingers, makes a weak ribbon between thumb and forefinger."},
      {"Medium (sandy clay loam, loam, silt loam) 0-25 %: dry, soil aggregations break away "
       "easily, no moisture staining on fingers, clods crumble with applied pressure.",
       "Medium 25-50 %: slightly moist, forms a weak ball with rough surfaces, no water staining "
       "on fingers, few aggregated soil grains break away.",
       "Medium 50-75 %: moist, forms a ball, very light staining on fingers, darkened color, "
       "pliable, forms a weak ribbon between thumb and forefinger.",
       "Medium 75-100 %: wet, forms a ball with well-defined finger marks, light to heavy "
       "soil/water coating on fingers, ribbons between thumb and forefinger."},
      {"Fine (clay, clay loam, silty clay loam) 0-25 %: dry, soil aggregations separate easily, "
       "clods are hard to crumble with applied pressure.",
       "Fine 25-50 %: slightly moist, forms a weak ball, very few soil aggregations break away, "
       "no water stains, clods flatten with applied pressure.",
       "Fine 50-75 %: moist, forms a smooth ball with defined finger marks, light soil/water "
       "staining on fingers, ribbons between thumb and forefinger.",
       "Fine 75-100 %: wet, forms a ball, uneven medium to heavy soil/water coating on fingers, "
       "ribbons easily between thumb and forefinger."}};
  return kText[texture_index(t)][std::clamp(band, 0, 3)];
}

ModalityEstimate estimate_probe(const VisitFeatures& f, const AssessmentParams& p) {
  constexpr const char* kName = "probe";
  if (!f.probe) return invalid(kName, "no probe reading");
  const ProbeFeature& pr = *f.probe;
  const bool drift = pr.quality == "drift_suspected";
  if (pr.quality != "ok" && !drift) return invalid(kName, "probe reading flagged " + pr.quality);
  if (!std::isfinite(pr.vwc) || pr.vwc < 0.0 || pr.vwc > 0.7) {
    return invalid(kName, "probe VWC " + fmt(pr.vwc) + " m3/m3 is implausible");
  }
  const double awc = f.field_capacity - f.wilting_point;
  const double spread = std::isfinite(pr.vwc_std) ? pr.vwc_std : 0.0;
  double sigma_vwc = std::sqrt(p.probe_sigma_vwc * p.probe_sigma_vwc +
                               std::pow(p.probe_sigma_rel * pr.vwc, 2) + spread * spread);
  std::string note;
  if (drift) {
    sigma_vwc *= p.drift_sigma_factor;
    note = "pads drift suspected: sigma x" + fmt(p.drift_sigma_factor);
  }
  return make(kName, (pr.vwc - f.wilting_point) / awc, sigma_vwc / awc, p, note);
}

ModalityEstimate estimate_feel(const VisitFeatures& f, const AssessmentParams& p,
                               const ModalityCorrection* c) {
  constexpr const char* kName = "feel";
  if (!f.feel) return invalid(kName, "no compliance estimate");
  const FeelFeature& fe = *f.feel;
  if (fe.status != "ok") return invalid(kName, "arm status " + fe.status + ": compliance unused");
  if (!std::isfinite(fe.compliance_m_per_n) || fe.compliance_m_per_n <= 0.0) {
    return invalid(kName, "compliance " + fmt(fe.compliance_m_per_n) + " m/N is not positive");
  }
  const double c_soil = fe.compliance_m_per_n - p.robot_compliance_m_per_n;
  if (c_soil < p.min_soil_compliance_m_per_n) {
    return invalid(kName, "compliance " + fmt(fe.compliance_m_per_n) +
                              " m/N is rigid (a stone or root, not soil)");
  }
  const TextureModel& m = p.texture[texture_index(f.texture)];
  const double beta = std::log(m.stiffness_dry_n_per_m / m.stiffness_fc_n_per_m);
  const double k = 1.0 / c_soil;
  return make(kName, std::log(m.stiffness_dry_n_per_m / k) / beta, m.feel_sigma_log / beta, p, {},
              c);
}

ModalityEstimate estimate_appearance(const VisitFeatures& f, const AssessmentParams& p,
                                     const ModalityCorrection* c) {
  constexpr const char* kName = "appearance";
  if (!f.appearance) return invalid(kName, "no soil image");
  const AppearanceFeature& ap = *f.appearance;
  if (ap.soil_pixels < p.min_soil_pixels) {
    return invalid(kName, "only " + std::to_string(ap.soil_pixels) + " soil pixels");
  }
  if (!std::isfinite(ap.lightness) || ap.lightness < 0.0 || ap.lightness > 100.0) {
    return invalid(kName, "lightness " + fmt(ap.lightness) + " outside 0-100");
  }
  // Too dark is a property of the image as taken: the white patch rescales a dark image to a
  // plausible L*, but not the quantisation and noise it was measured with.
  if (ap.lightness < p.min_lightness) {
    return invalid(kName, "image too dark (L*=" + fmt(ap.lightness) + ")");
  }
  double l = ap.lightness;
  std::string note;
  bool normalised = false;
  if (std::isfinite(ap.reference_lightness) && ap.reference_lightness >= 99.5) {
    note = "white patch saturated (L*=" + fmt(ap.reference_lightness) + "): not normalised";
  } else if (std::isfinite(ap.reference_lightness) && ap.reference_lightness > 1.0) {
    l = normalise_lightness(l, ap.reference_lightness, p.reference_white_l);
    note = "normalised by white patch L*=" + fmt(ap.reference_lightness);
    normalised = true;
  } else {
    note = "no white patch: exposure not corrected";
  }
  if (l < p.min_lightness) {
    return invalid(kName, "image too dark after normalisation (L*=" + fmt(l) + ")");
  }
  const TextureModel& m = p.texture[texture_index(f.texture)];
  // Without the patch the camera's exposure error stays in L*: a gain g on linear light moves
  // L* + 16 by the factor g^(1/3), so d L* = (L* + 16)/3 d ln g.
  const double exposure_l = normalised ? 0.0 : (l + 16.0) / 3.0 * p.exposure_sigma_log;
  return make(kName, (m.lightness_dry - l) / m.lightness_drop_fc,
              std::hypot(m.appearance_sigma_l, exposure_l) / m.lightness_drop_fc, p, note, c);
}

ModalityEstimate estimate_prior(const VisitFeatures& f, const AssessmentParams& p) {
  constexpr const char* kName = "prior";
  if (!f.prior) return invalid(kName, "no water-balance prior");
  if (!std::isfinite(f.prior->available_water_pct) || !std::isfinite(f.prior->sigma_pct) ||
      f.prior->sigma_pct <= 0.0) {
    return invalid(kName, "prior is not finite or has no positive sigma");
  }
  ModalityEstimate e =
      make(kName, f.prior->available_water_pct / 100.0, f.prior->sigma_pct / 100.0, p);
  e.note.clear();
  return e;
}

Assessment assess(const VisitFeatures& f, const AssessmentParams& p,
                  const HistoryCorrection* history) {
  require_finite(f.field_capacity, "field_capacity");
  require_finite(f.wilting_point, "wilting_point");
  if (f.field_capacity <= f.wilting_point || f.wilting_point < 0.0 || f.field_capacity > 1.0) {
    throw std::invalid_argument("field_capacity " + fmt(f.field_capacity) +
                                " must exceed wilting_point " + fmt(f.wilting_point) +
                                " within 0..1");
  }
  Assessment a;
  a.modalities = {estimate_probe(f, p),
                  estimate_feel(f, p, history != nullptr ? &history->feel : nullptr),
                  estimate_appearance(f, p, history != nullptr ? &history->appearance : nullptr),
                  estimate_prior(f, p)};

  std::vector<Source> used;
  for (std::size_t i = 0; i < a.modalities.size(); ++i) {
    const auto& m = a.modalities[i];
    if (m.valid) used.push_back({i, m.raw_pct, m.available_water_pct, m.sigma_pct});
  }
  // Drop the worst inconsistent source while at least three remain to outvote it.
  while (used.size() >= 3) {
    double worst_z = 0.0;
    std::size_t worst = 0;
    for (std::size_t i = 0; i < used.size(); ++i) {
      std::vector<Source> others;
      for (std::size_t j = 0; j < used.size(); ++j) {
        if (j != i) others.push_back(used[j]);
      }
      double mu_o, sigma_o, chi_o;
      combine(others, true, mu_o, sigma_o, chi_o);
      const double z = std::abs(used[i].mu_clipped - mu_o) / std::hypot(used[i].sigma, sigma_o);
      if (z > worst_z) {
        worst_z = z;
        worst = i;
      }
    }
    if (worst_z <= p.outlier_sigma) break;
    auto& m = a.modalities[used[worst].index];
    m.valid = false;
    m.note += (m.note.empty() ? "" : "; ") + std::string("inconsistent with the others (") +
              fmt(worst_z, 2) + " sigma), dropped";
    used.erase(used.begin() + static_cast<std::ptrdiff_t>(worst));
  }

  std::string dropped;
  for (const auto& m : a.modalities) {
    if (!m.valid && m.modality != "prior") {
      dropped += (dropped.empty() ? "" : "; ") + m.modality + " dropped: " + m.note;
    }
  }

  if (used.empty()) {
    a.valid = false;
    a.available_water_pct = 50.0;
    a.sigma_pct = kUniformSigmaPct;
    a.confidence = 0.0;
    a.note = "no usable modality; " + dropped;
  } else {
    double mu, sigma, chi2, mu_c, sigma_c;
    combine(used, false, mu, sigma, chi2);
    combine(used, true, mu_c, sigma_c, chi2);
    a.valid = true;
    a.available_water_pct = truncated_mean(mu, sigma);
    a.sigma_pct = sigma;
    a.band_probabilities = band_probabilities(mu, sigma);
    a.chi2 = chi2;
    const double dof = static_cast<double>(used.size() - 1);
    // Sources that agree within their sigmas cost nothing: only chi2 beyond its 95 % quantile
    // (a 5 % test) lowers the confidence, so a consistent full set is not less sure than a
    // subset of it.
    double consistency = 1.0;
    const double q95 = chi2_quantile_95(static_cast<int>(dof));
    if (dof > 0.0 && chi2 > q95) consistency = std::exp(-0.5 * (chi2 - q95) / dof);
    // The confidence is the chance that the stated band is right: the posterior mass of the
    // most probable band (below), times the consistency. It falls with sigma, near a band
    // edge and when the sources disagree, and it is honest when sigma is.
    a.confidence = consistency;
    a.note = dropped.empty() ? "all modalities used" : dropped;
    if (consistency < 0.999) a.note += "; sources disagree (chi2 " + fmt(chi2, 3) + ")";
  }
  if (!a.valid) a.band_probabilities = band_probabilities(a.available_water_pct, a.sigma_pct);
  int band = 0;
  for (int i = 1; i < 4; ++i) {
    if (a.band_probabilities[static_cast<std::size_t>(i)] >
        a.band_probabilities[static_cast<std::size_t>(band)]) {
      band = i;
    }
  }
  if (a.valid) {
    a.confidence =
        std::clamp(a.band_probabilities[static_cast<std::size_t>(band)] * a.confidence, 0.0, 1.0);
  }
  static const char* kBands[4] = {"0-25", "25-50", "50-75", "75-100"};
  a.band = kBands[band];
  a.band_description = nrcs_description(f.texture, band);
  return a;
}

}  // namespace iwm::probe
