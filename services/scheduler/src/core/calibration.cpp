#include "iwm/scheduler/calibration.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iomanip>
#include <map>
#include <numeric>
#include <sstream>
#include <stdexcept>

namespace iwm::scheduler {

namespace {

using common::Texture;
constexpr std::array<Texture, 4> kTextures{Texture::Coarse, Texture::ModeratelyCoarse,
                                           Texture::Medium, Texture::Fine};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

/// Least-squares line y = a + b x.
struct Line {
  double a = 0.0, b = 0.0, residual_sd = 0.0;
  bool ok = false;
};
Line fit_line(const std::vector<double>& x, const std::vector<double>& y) {
  Line l;
  const std::size_t n = x.size();
  if (n < 3) return l;
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n;
  const double my = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  if (!(sxx > 1e-12)) return l;
  l.b = sxy / sxx;
  l.a = my - l.b * mx;
  double ss = 0.0;
  for (std::size_t i = 0; i < n; ++i) ss += std::pow(y[i] - l.a - l.b * x[i], 2);
  l.residual_sd = std::sqrt(ss / static_cast<double>(n - 2));
  l.ok = std::isfinite(l.a) && std::isfinite(l.b);
  return l;
}

/// Residuals in pp with the container each belongs to.
struct Residual {
  std::string container_id;
  double pct;
};

FitResiduals summarise(const std::vector<Residual>& r) {
  FitResiduals f;
  f.n = static_cast<int>(r.size());
  if (r.empty()) return f;
  double se = 0.0, sum = 0.0;
  std::map<std::string, std::vector<double>> by;
  for (const auto& x : r) {
    se += x.pct * x.pct;
    sum += x.pct;
    by[x.container_id].push_back(x.pct);
  }
  f.rmse_pct = std::sqrt(se / f.n);
  f.bias_pct = sum / f.n;
  // Between-container sigma: the spread of the container means less what their own scatter
  // explains (one-way random-effects ANOVA, method of moments), about the texture's mean.
  if (by.size() >= 3) {
    std::vector<double> means;
    double within = 0.0;
    for (const auto& [id, v] : by) {
      const double m = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
      means.push_back(m);
      double ss = 0.0;
      for (double e : v) ss += (e - m) * (e - m);
      const double var = v.size() > 1 ? ss / (v.size() - 1) : 0.0;
      within += var / v.size();
    }
    const double mm = std::accumulate(means.begin(), means.end(), 0.0) / means.size();
    double vm = 0.0;
    for (double m : means) vm += (m - mm) * (m - mm);
    vm /= static_cast<double>(means.size() - 1);
    f.container_sigma_pct = std::sqrt(std::max(0.0, vm - within / means.size()));
  }
  return f;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string num(double v, int prec) {
  std::ostringstream o;
  o << std::setprecision(prec) << v;
  return o.str();
}

}  // namespace

double CalibrationVisit::reference_fraction() const {
  return (reference_vwc - wilting_point) / (field_capacity - wilting_point);
}

std::vector<ReferenceSample> read_references(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the reference samples");
  std::vector<ReferenceSample> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    line = trim(line);
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string id, t, v;
    if (!std::getline(ss, id, ',') || !std::getline(ss, t, ',') || !std::getline(ss, v)) {
      throw std::runtime_error(path + ":" + std::to_string(n) +
                               ": expected container_id,time_s,vwc");
    }
    ReferenceSample r;
    r.container_id = trim(id);
    try {
      std::size_t used = 0;
      r.time_s = std::stod(trim(t), &used);
      r.vwc = std::stod(trim(v));
    } catch (const std::exception&) {
      if (out.empty() && n == 1) continue;  // the header line
      throw std::runtime_error(path + ":" + std::to_string(n) + ": time_s and vwc must be numbers");
    }
    if (r.container_id.empty() || !std::isfinite(r.time_s) || !std::isfinite(r.vwc) ||
        r.vwc < 0.0 || r.vwc > 0.7) {
      throw std::runtime_error(path + ":" + std::to_string(n) +
                               ": need a container id, a finite time and a VWC in 0..0.7");
    }
    out.push_back(r);
  }
  return out;
}

std::vector<CalibrationVisit> gather_visits(const Store& store, const common::Greenhouse& gh,
                                            const std::vector<ReferenceSample>& refs,
                                            double max_gap_s) {
  std::map<std::string, std::vector<const ReferenceSample*>> by;
  for (const auto& r : refs) by[r.container_id].push_back(&r);
  std::vector<CalibrationVisit> out;
  for (const auto& spec : gh.containers) {
    auto rit = by.find(spec.id);
    if (rit == by.end()) continue;
    for (const auto& a : store.assessments(spec.id)) {
      const ReferenceSample* best = nullptr;
      for (const auto* r : rit->second) {
        if (std::abs(r->time_s - a.time_s) <= max_gap_s &&
            (best == nullptr || std::abs(r->time_s - a.time_s) < std::abs(best->time_s - a.time_s))) {
          best = r;
        }
      }
      if (best == nullptr) continue;
      CalibrationVisit v;
      v.visit_id = a.visit_id;
      v.container_id = spec.id;
      v.texture = spec.texture;
      v.field_capacity = spec.field_capacity;
      v.wilting_point = spec.wilting_point;
      v.time_s = a.time_s;
      v.reference_vwc = best->vwc;
      for (const auto& m : store.measurements(a.visit_id)) {
        const auto j = nlohmann::json::parse(m.payload_json, nullptr, false);
        if (j.is_discarded() || !j.is_object()) continue;
        const auto value = [&](const char* key) -> std::optional<double> {
          if (!j.contains(key) || !j[key].is_number()) return std::nullopt;
          const double x = j[key].get<double>();
          return std::isfinite(x) ? std::optional<double>(x) : std::nullopt;
        };
        if (m.kind == "probe" && m.status == "ok") {
          v.probe_raw = value("raw");
          if (j.value("temperature_measured", false)) v.probe_temperature_c = value("temperature_c");
        } else if (m.kind == "sample" && m.status == "ok") {
          const auto c = value("soil_compliance_m_per_n");
          if (c && *c > 0.0) v.soil_compliance = c;
        } else if (m.kind == "soil_surface" && m.status == "ok") {
          const auto l = value("soil_lightness");
          const auto px = value("soil_pixels");
          if (l && *l > 0.0 && px && *px > 0.0) {
            v.lightness = l;
            v.reference_lightness = value("reference_lightness").value_or(0.0);
          }
        }
      }
      out.push_back(std::move(v));
    }
  }
  return out;
}

CalibrationResult fit_calibration(const std::vector<CalibrationVisit>& visits,
                                  const probe::AssessmentParams& current,
                                  const probe::HistoryParams& current_history,
                                  const probe::ReaderParams& reader,
                                  const CalibrationOptions& opt) {
  CalibrationResult r;
  r.visits = static_cast<int>(visits.size());
  r.assessment = current;
  r.history = current_history;
  r.calibration_temperature_c = reader.temperature_c;
  const auto& fe = reader.front_end;
  std::vector<double> probe_err2, probe_theta2;
  for (Texture t : kTextures) {
    const auto ti = static_cast<std::size_t>(t);
    std::vector<const CalibrationVisit*> vs;
    for (const auto& v : visits) {
      if (v.texture == t && v.field_capacity > v.wilting_point) vs.push_back(&v);
    }
    if (vs.empty()) continue;
    TextureFit tf;
    tf.texture = t;
    tf.model = current.texture[ti];

    // Probe: (raw, reference VWC) points, medians of bins along raw, through the probe's own
    // calibration fit; residuals with the fitted curve. The points are counts at the
    // calibration temperature (the reader's configured one): a reading the probe's thermistor
    // compensated is referred to it first, as the reader will refer its readings.
    std::map<const CalibrationVisit*, double> raw_ref;
    std::vector<const CalibrationVisit*> pv;
    for (const auto* v : vs) {
      if (!v->probe_raw || !(*v->probe_raw > 0.0) || !(*v->probe_raw < fe.full_scale())) continue;
      const double raw = v->probe_temperature_c
                             ? probe::raw_at_calibration_temperature(fe, *v->probe_raw,
                                                                     *v->probe_temperature_c,
                                                                     r.calibration_temperature_c)
                             : *v->probe_raw;
      if (!std::isfinite(raw) || !(raw > 0.0) || !(raw < fe.full_scale())) continue;
      raw_ref[v] = raw;
      pv.push_back(v);
    }
    if (static_cast<int>(pv.size()) >= opt.min_points) {
      std::sort(pv.begin(), pv.end(), [&](auto* a, auto* b) { return raw_ref[a] < raw_ref[b]; });
      const std::size_t bins = std::min<std::size_t>(static_cast<std::size_t>(opt.probe_bins), pv.size());
      for (std::size_t b = 0; b < bins; ++b) {
        const std::size_t i0 = b * pv.size() / bins, i1 = (b + 1) * pv.size() / bins;
        std::vector<double> raw, vwc;
        for (std::size_t i = i0; i < i1; ++i) {
          raw.push_back(raw_ref[pv[i]]);
          vwc.push_back(pv[i]->reference_vwc);
        }
        tf.probe_points.push_back({median(raw), median(vwc)});
      }
      try {
        // The reader flags readings outside the calibrated resistance range; the references
        // rarely reach the wilting point or field capacity exactly, so the range is carried
        // along the fitted power law to 0.8 theta_WP .. 1.15 theta_FC of these containers.
        const auto fitted = probe::Calibration::fit(tf.probe_points, fe, probe::Calibration::Model::kPowerLaw);
        double wp = 1.0, fc = 0.0;
        for (const auto* v : pv) {
          wp = std::min(wp, v->wilting_point);
          fc = std::max(fc, v->field_capacity);
        }
        for (const double theta : {0.8 * wp, 1.15 * fc}) {
          const double r_ohm = fitted.power_law_r_ref_ohm() *
                               std::pow(theta / 0.25, -fitted.power_law_exponent());
          const double raw = fe.counts(r_ohm);
          if (!std::isfinite(raw) || raw <= 0.0 || raw >= fe.full_scale()) continue;
          if (raw < tf.probe_points.front().raw) tf.probe_points.insert(tf.probe_points.begin(), {raw, theta});
          if (raw > tf.probe_points.back().raw) tf.probe_points.push_back({raw, theta});
        }
        const auto cal = probe::Calibration::fit(tf.probe_points, fe, probe::Calibration::Model::kPowerLaw);
        std::vector<Residual> res;
        for (const auto* v : pv) {
          const double theta = cal.vwc(fe.resistance(raw_ref[v])).vwc;
          const double e = theta - v->reference_vwc;
          res.push_back({v->container_id, 100.0 * e / (v->field_capacity - v->wilting_point)});
          probe_err2.push_back(e * e);
          probe_theta2.push_back(v->reference_vwc * v->reference_vwc);
        }
        tf.probe = summarise(res);
        tf.probe_fitted = true;
      } catch (const std::invalid_argument&) {
        tf.probe_points.clear();
      }
    }

    // Feel: ln k = ln k_WP - beta a, k = 1 / (soil compliance - robot compliance).
    std::vector<double> fa, fk;
    std::vector<const CalibrationVisit*> fv;
    for (const auto* v : vs) {
      if (!v->soil_compliance) continue;
      const double c = *v->soil_compliance - current.robot_compliance_m_per_n;
      if (c < current.min_soil_compliance_m_per_n) continue;
      fa.push_back(v->reference_fraction());
      fk.push_back(std::log(1.0 / c));
      fv.push_back(v);
    }
    if (static_cast<int>(fa.size()) >= opt.min_points) {
      const Line l = fit_line(fa, fk);
      if (l.ok && l.b < 0.0) {
        tf.model.stiffness_dry_n_per_m = std::exp(l.a);
        tf.model.stiffness_fc_n_per_m = std::exp(l.a + l.b);
        tf.model.feel_sigma_log = std::max(0.01, l.residual_sd);
        std::vector<Residual> res;
        for (std::size_t i = 0; i < fa.size(); ++i) {
          res.push_back({fv[i]->container_id, 100.0 * ((fk[i] - l.a) / l.b - fa[i])});
        }
        tf.feel = summarise(res);
        tf.feel_fitted = true;
      }
    }

    // Appearance: L = L_dry - dL a on the white-patch normalised L*.
    std::vector<double> la, ll;
    std::vector<const CalibrationVisit*> lv;
    for (const auto* v : vs) {
      if (!v->lightness || !(v->reference_lightness > 1.0) || v->reference_lightness >= 99.5) continue;
      la.push_back(v->reference_fraction());
      ll.push_back(probe::normalise_lightness(*v->lightness, v->reference_lightness,
                                              current.reference_white_l));
      lv.push_back(v);
    }
    if (static_cast<int>(la.size()) >= opt.min_points) {
      const Line l = fit_line(la, ll);
      if (l.ok && l.b < 0.0 && l.a <= 100.0) {
        tf.model.lightness_dry = l.a;
        tf.model.lightness_drop_fc = -l.b;
        tf.model.appearance_sigma_l = std::max(0.05, l.residual_sd);
        std::vector<Residual> res;
        for (std::size_t i = 0; i < la.size(); ++i) {
          res.push_back({lv[i]->container_id, 100.0 * ((l.a - ll[i]) / -l.b - la[i])});
        }
        tf.appearance = summarise(res);
        tf.appearance_fitted = true;
      }
    }
    r.assessment.texture[ti] = tf.model;
    // The history's between-container sigmas, where enough containers show them.
    if (tf.feel_fitted && tf.feel.container_sigma_pct > 0.0) {
      r.history.feel_container_sigma_pct[ti] = std::max(0.5, tf.feel.container_sigma_pct);
    }
    if (tf.appearance_fitted && tf.appearance.container_sigma_pct > 0.0) {
      r.history.appearance_container_sigma_pct[ti] = std::max(0.5, tf.appearance.container_sigma_pct);
    }
    if (tf.probe_fitted) {
      r.history.anchor_sigma_pct[ti] = std::max(0.1, tf.probe.container_sigma_pct);
    }
    r.textures.push_back(std::move(tf));
  }
  // Probe error model: e^2 = sigma_abs^2 + sigma_rel^2 theta^2 (least squares in e^2).
  if (static_cast<int>(probe_err2.size()) >= opt.min_points) {
    const Line l = fit_line(probe_theta2, probe_err2);
    if (l.ok) {
      r.probe_sigma_vwc = std::clamp(std::sqrt(std::max(l.a, 0.0)), 1e-4, 0.2);
      r.probe_sigma_rel = std::clamp(std::sqrt(std::max(l.b, 0.0)), 0.0, 1.0);
      r.probe_sigma_fitted = true;
      r.assessment.probe_sigma_vwc = r.probe_sigma_vwc;
      r.assessment.probe_sigma_rel = r.probe_sigma_rel;
    }
  }
  return r;
}

std::string calibration_yaml(const CalibrationResult& r, const std::string& provenance) {
  std::ostringstream o;
  o << "# iwm calibration: the probe's curve and the assessment's models fitted on this\n"
       "# greenhouse's visits against reference water contents (docs/calibration.md).\n";
  std::istringstream prov(provenance);
  for (std::string line; std::getline(prov, line);) o << "# " << line << "\n";
  auto models = [&](const std::string& indent) {
    o << indent << "assessment:\n" << indent << "  texture:\n";
    for (const auto& tf : r.textures) {
      const auto& m = r.assessment.texture[static_cast<std::size_t>(tf.texture)];
      o << indent << "    " << common::texture_name(tf.texture) << ": [" << num(m.stiffness_dry_n_per_m, 6)
        << ", " << num(m.stiffness_fc_n_per_m, 6) << ", " << num(m.lightness_dry, 5) << ", "
        << num(m.lightness_drop_fc, 4) << ", " << num(m.feel_sigma_log, 3) << ", "
        << num(m.appearance_sigma_l, 3) << "]\n";
    }
    if (r.probe_sigma_fitted) {
      o << indent << "  probe_sigma_vwc: " << num(r.probe_sigma_vwc, 3) << "\n"
        << indent << "  probe_sigma_rel: " << num(r.probe_sigma_rel, 3) << "\n";
    }
  };
  o << "probe:\n  compensation:\n    calibration_temperature_c: "
    << num(r.calibration_temperature_c, 4) << "\n  calibration:\n";
  bool any_probe = false;
  for (const auto& tf : r.textures) {
    if (!tf.probe_fitted) continue;
    any_probe = true;
    o << "    " << common::texture_name(tf.texture) << ": [";
    for (std::size_t i = 0; i < tf.probe_points.size(); ++i) {
      o << (i ? ", " : "") << "[" << num(tf.probe_points[i].raw, 5) << ", "
        << num(tf.probe_points[i].vwc, 4) << "]";
    }
    o << "]\n";
  }
  if (!any_probe) o << "    {}\n";
  models("  ");
  o << "scheduler:\n";
  models("  ");
  auto list = [&](const std::array<double, 4>& a) {
    return "[" + num(a[0], 3) + ", " + num(a[1], 3) + ", " + num(a[2], 3) + ", " + num(a[3], 3) + "]";
  };
  o << "  # history: between-container sigmas of the feel and appearance residuals and the\n"
       "  # probe's own persistent error (pp of available water), Texture order\n"
    << "    history:\n"
    << "      feel_container_sigma_pct: " << list(r.history.feel_container_sigma_pct) << "\n"
    << "      appearance_container_sigma_pct: " << list(r.history.appearance_container_sigma_pct) << "\n"
    << "      anchor_sigma_pct: " << list(r.history.anchor_sigma_pct) << "\n";
  return o.str();
}

std::string calibration_report(const CalibrationResult& r) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(2);
  o << "calibration from " << r.visits << " visits with a reference\n";
  o << "texture            modality    n  RMSE pp  bias pp  container sigma pp\n";
  for (const auto& tf : r.textures) {
    auto row = [&](const char* name, const FitResiduals& f, bool fitted) {
      o << std::left << std::setw(19) << common::texture_name(tf.texture) << std::setw(10) << name
        << std::right << std::setw(5) << f.n;
      if (fitted) {
        o << std::setw(9) << f.rmse_pct << std::setw(9) << f.bias_pct << std::setw(20)
          << f.container_sigma_pct << "\n";
      } else {
        o << "  not fitted (too few visits): current model kept\n";
      }
    };
    row("probe", tf.probe, tf.probe_fitted);
    row("feel", tf.feel, tf.feel_fitted);
    row("appearance", tf.appearance, tf.appearance_fitted);
  }
  if (r.probe_sigma_fitted) {
    o << std::setprecision(4) << "probe error model: sigma_vwc " << r.probe_sigma_vwc
      << " m3/m3, sigma_rel " << r.probe_sigma_rel << "\n";
  }
  return o.str();
}

int run_calibrate(const std::string& config_file, const std::vector<CalibrationRun>& runs,
                  const common::Greenhouse& gh, const common::Params& scheduler_params,
                  const std::string& out, const CalibrationOptions& options) {
  std::vector<CalibrationVisit> visits;
  std::string provenance = "iwm_scheduler calibrate";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const auto& run = runs[i];
    const auto refs = read_references(run.references);
    if (!std::filesystem::exists(run.database)) {
      std::cerr << "calibrate: no database " << run.database << "\n";
      return 2;
    }
    const Store store(run.database);
    auto v = gather_visits(store, gh, refs, options.max_gap_s);
    std::cerr << "calibrate: " << v.size() << " visits of " << run.database << " with a reference in "
              << run.references << "\n";
    // The same container id in two runs is two containers.
    if (runs.size() > 1) {
      for (auto& x : v) x.container_id = "run" + std::to_string(i + 1) + "/" + x.container_id;
    }
    visits.insert(visits.end(), v.begin(), v.end());
    provenance += " --run " + run.database + "," + run.references;
  }
  if (visits.empty()) {
    std::cerr << "calibrate: no assessed visit has a reference within " << options.max_gap_s
              << " s\n";
    return 2;
  }
  const auto probe_cfg = probe::probe_config_from(probe::probe_schema().load_file(config_file));
  const auto assessment = probe::assessment_params_from(scheduler_params, "assessment");
  const auto history = probe::history_params_from(scheduler_params, "assessment.history");
  const auto r = fit_calibration(visits, assessment, history, probe_cfg.reader, options);
  std::cerr << calibration_report(r);
  provenance += "\n" + std::to_string(r.visits) + " visits with a reference";
  const std::string yaml = calibration_yaml(r, provenance);
  if (out.empty()) {
    std::cout << yaml;
  } else {
    std::ofstream f(out);
    if (!(f << yaml)) {
      std::cerr << "calibrate: cannot write " << out << "\n";
      return 1;
    }
    std::cerr << "calibrate: wrote " << out << "\n";
  }
  return 0;
}

}  // namespace iwm::scheduler
