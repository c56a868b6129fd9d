#include "iwm/probe/probe.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "iwm/probe/soil_models.hpp"

namespace iwm::probe {

// ---------------------------------------------------------------- front end

double AdcFrontEnd::voltage(double r) const {
  if (!(r > 0.0)) return 0.0;
  if (std::isinf(r)) return reference_v;
  return reference_v * r / (r + divider_ohm);
}

double AdcFrontEnd::counts(double r) const {
  return voltage(r) / reference_v * static_cast<double>(full_scale());
}

double AdcFrontEnd::resistance(double c) const {
  const double fs = static_cast<double>(full_scale());
  if (c >= fs) return std::numeric_limits<double>::infinity();
  if (c <= 0.0) return 0.0;
  const double v = c / fs;
  return divider_ohm * v / (1.0 - v);
}

int AdcFrontEnd::quantise(double volts) const {
  const double c = std::round(volts / reference_v * static_cast<double>(full_scale()));
  return static_cast<int>(std::clamp(c, 0.0, static_cast<double>(full_scale())));
}

// ---------------------------------------------------------------- sim backend

SimProbeBackend::SimProbeBackend(AdcFrontEnd front_end, SimProbeParams params)
    : fe_(front_end), params_(params), rng_(params.seed) {}

void SimProbeBackend::set_truth(const std::string& id, const SoilTruth& truth) {
  std::lock_guard<std::mutex> lock(mutex_);
  truth_[id] = truth;
}

std::optional<SoilTruth> SimProbeBackend::truth(const std::string& id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = truth_.find(id);
  if (it == truth_.end()) return std::nullopt;
  return it->second;
}

bool SimProbeBackend::begin(const ProbeContext& ctx, std::string& reason) {
  const auto t = truth(ctx.container_id);
  if (!t) {
    reason = "no simulated truth for container '" + ctx.container_id + "'";
    return false;
  }
  temperature_c_ = t->temperature_c;
  const double fraction = std::clamp(ctx.insertion_fraction, 0.0, 1.0);
  if (fraction <= 1e-3) {
    resistance_ohm_ = kResistanceOpenOhm;
    return true;
  }
  std::normal_distribution<double> contact(0.0, params_.contact_sigma);
  const double r_soil = t->resistance_ohm > 0.0
                            ? t->resistance_ohm
                            : probe_resistance_ohm(t->texture, t->vwc, t->temperature_c);
  const double corrosion = 1.0 + params_.drift_per_use * static_cast<double>(ctx.pad_uses);
  resistance_ohm_ =
      std::min(kResistanceOpenOhm, r_soil / fraction * corrosion * std::exp(contact(rng_)));
  return true;
}

int SimProbeBackend::sample_raw() {
  std::normal_distribution<double> noise(0.0, params_.noise_v);
  return fe_.quantise(fe_.voltage(resistance_ohm_) + noise(rng_));
}

std::optional<double> SimProbeBackend::soil_temperature_c() {
  if (!params_.thermistor) return std::nullopt;
  std::normal_distribution<double> noise(0.0, params_.thermistor_sigma_c);
  return temperature_c_ + noise(rng_);
}

// ---------------------------------------------------------------- IIO backend

IioAdcBackend::IioAdcBackend(std::string raw_path, int full_scale, std::string temperature_path)
    : path_(std::move(raw_path)),
      full_scale_(full_scale),
      temperature_path_(std::move(temperature_path)) {}

bool IioAdcBackend::begin(const ProbeContext&, std::string& reason) {
  std::ifstream in(path_);
  int v = 0;
  if (!in || !(in >> v)) {
    reason = "cannot read ADC counts from " + path_;
    return false;
  }
  return true;
}

int IioAdcBackend::sample_raw() {
  std::ifstream in(path_);  // sysfs attributes are read afresh per conversion
  long v = 0;
  if (!in || !(in >> v) || v < 0) return -1;
  return static_cast<int>(std::min<long>(v, full_scale_));
}

std::optional<double> IioAdcBackend::soil_temperature_c() {
  if (temperature_path_.empty()) return std::nullopt;
  std::ifstream in(temperature_path_);
  double milli_c = 0.0;
  if (!in || !(in >> milli_c) || !std::isfinite(milli_c)) return std::nullopt;
  return milli_c / 1000.0;
}

double resistance_at_calibration_temperature(double resistance_ohm, double temperature_c,
                                             double calibration_temperature_c) {
  return resistance_ohm *
         (1.0 + kResistanceTempCoeffPerC * (temperature_c - calibration_temperature_c));
}

double raw_at_calibration_temperature(const AdcFrontEnd& fe, double raw, double temperature_c,
                                      double calibration_temperature_c) {
  return fe.counts(resistance_at_calibration_temperature(fe.resistance(raw), temperature_c,
                                                         calibration_temperature_c));
}

// ---------------------------------------------------------------- calibration

namespace {

/// Pool-adjacent-violators: least-squares non-increasing fit of y (x already sorted).
std::vector<double> isotonic_decreasing(const std::vector<double>& y) {
  struct Block {
    double sum;
    double n;
  };
  std::vector<Block> blocks;
  for (double v : y) {
    blocks.push_back({v, 1.0});
    while (blocks.size() >= 2) {
      const Block& b = blocks.back();
      const Block& a = blocks[blocks.size() - 2];
      if (a.sum / a.n >= b.sum / b.n) break;
      Block merged{a.sum + b.sum, a.n + b.n};
      blocks.pop_back();
      blocks.back() = merged;
    }
  }
  std::vector<double> out;
  for (const auto& b : blocks) out.insert(out.end(), static_cast<std::size_t>(b.n), b.sum / b.n);
  return out;
}

}  // namespace

Calibration Calibration::fit(const std::vector<CalibrationPoint>& points, const AdcFrontEnd& fe,
                             Model model) {
  std::vector<std::pair<double, double>> xy;  // (ln R, vwc)
  for (const auto& p : points) {
    if (!std::isfinite(p.raw) || !std::isfinite(p.vwc) || p.vwc <= 0.0 || p.vwc >= 1.0) continue;
    const double r = fe.resistance(p.raw);
    if (!(r > 0.0) || std::isinf(r)) continue;
    xy.emplace_back(std::log(r), p.vwc);
  }
  std::sort(xy.begin(), xy.end());
  std::vector<double> x, y;
  for (const auto& [a, b] : xy) {
    x.push_back(a);
    y.push_back(b);
  }
  const std::vector<double> iso = isotonic_decreasing(y);
  // Knots: one per run of equal fitted values (mean x of the run), so the curve is monotone and
  // has no vertical steps.
  Calibration c;
  c.model_ = model;
  for (std::size_t i = 0; i < x.size();) {
    std::size_t j = i;
    double sx = 0.0;
    while (j < x.size() && std::abs(iso[j] - iso[i]) < 1e-12) sx += x[j++];
    const double kx = sx / static_cast<double>(j - i);
    if (c.log_r_.empty() || kx > c.log_r_.back() + 1e-9) {
      c.log_r_.push_back(kx);
      c.log_vwc_.push_back(std::log(iso[i]));
    }
    i = j;
  }
  if (c.log_r_.size() < 2) {
    throw std::invalid_argument(
        "calibration needs at least 2 distinct usable (raw, vwc) points, "
        "got " +
        std::to_string(c.log_r_.size()));
  }
  // Diagnostic power law: ln vwc = c0 + c1 ln R.
  const double n = static_cast<double>(x.size());
  const double mx = std::accumulate(x.begin(), x.end(), 0.0) / n;
  double my = 0.0;
  for (double v : y) my += std::log(v);
  my /= n;
  double sxy = 0.0, sxx = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sxy += (x[i] - mx) * (std::log(y[i]) - my);
    sxx += (x[i] - mx) * (x[i] - mx);
  }
  if (sxx > 0.0 && sxy < 0.0) {
    const double c1 = sxy / sxx;
    const double c0 = my - c1 * mx;
    c.power_n_ = -1.0 / c1;
    c.power_r_ref_ = std::exp((std::log(kThetaRef) - c0) / c1);
  } else if (model == Model::kPowerLaw) {
    throw std::invalid_argument("calibration points do not show VWC falling with resistance");
  }
  double se = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double d = c.vwc(std::exp(x[i])).vwc - y[i];
    se += d * d;
  }
  c.rmse_ = std::sqrt(se / n);
  return c;
}

Calibration::Value Calibration::vwc(double resistance_ohm) const {
  if (!(resistance_ohm > 0.0)) return {std::exp(log_vwc_.front()), false};
  if (std::isinf(resistance_ohm)) return {0.0, false};
  const double x = std::log(resistance_ohm);
  if (model_ == Model::kPowerLaw) {
    // 5 % of resistance margin beyond the calibrated range still counts as in range.
    const bool in = x >= log_r_.front() - 0.05 && x <= log_r_.back() + 0.05;
    return {kThetaRef * std::pow(resistance_ohm / power_r_ref_, -1.0 / power_n_), in};
  }
  const std::size_t n = log_r_.size();
  std::size_t i;
  bool in_range = true;
  if (x < log_r_.front()) {
    i = 0;
    in_range = false;
  } else if (x > log_r_.back()) {
    i = n - 2;
    in_range = false;
  } else {
    i = static_cast<std::size_t>(std::upper_bound(log_r_.begin(), log_r_.end(), x) -
                                 log_r_.begin());
    i = std::min(std::max<std::size_t>(i, 1), n - 1) - 1;
  }
  const double t = (x - log_r_[i]) / (log_r_[i + 1] - log_r_[i]);
  return {std::exp(log_vwc_[i] + t * (log_vwc_[i + 1] - log_vwc_[i])), in_range};
}

std::vector<CalibrationPoint> Calibration::knots_raw(const AdcFrontEnd& fe) const {
  std::vector<CalibrationPoint> out;
  if (model_ == Model::kPowerLaw) {
    // The fitted law sampled at the pooled knots' resistances (so the output is smooth).
    for (double lr : log_r_) {
      out.push_back({fe.counts(std::exp(lr)), vwc(std::exp(lr)).vwc});
    }
    return out;
  }
  for (std::size_t i = 0; i < log_r_.size(); ++i) {
    out.push_back({fe.counts(std::exp(log_r_[i])), std::exp(log_vwc_[i])});
  }
  return out;
}

std::vector<CalibrationPoint> read_calibration_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::vector<CalibrationPoint> out;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ls(line);
    CalibrationPoint p;
    std::string rest;
    if (!(ls >> p.raw >> p.vwc) || (ls >> rest)) {
      if (out.empty() && line_no == 1) continue;  // header
      throw std::runtime_error(path + ":" + std::to_string(line_no) +
                               ": expected 'raw,vwc', got '" + line + "'");
    }
    if (p.raw < 0.0 || p.vwc <= 0.0 || p.vwc >= 1.0) {
      throw std::runtime_error(path + ":" + std::to_string(line_no) +
                               ": raw must be >= 0 and vwc in (0, 1)");
    }
    out.push_back(p);
  }
  return out;
}

std::string calibration_yaml(Texture t, const std::vector<CalibrationPoint>& knots) {
  std::ostringstream os;
  os << "probe:\n  calibration:\n    " << common::texture_name(t) << ": [";
  for (std::size_t i = 0; i < knots.size(); ++i) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "[%.1f, %.4f]", knots[i].raw, knots[i].vwc);
    os << (i ? ", " : "") << buf;
  }
  os << "]\n";
  return os.str();
}

// ---------------------------------------------------------------- reader

const char* quality_name(ProbeQuality q) {
  switch (q) {
    case ProbeQuality::Ok:
      return "ok";
    case ProbeQuality::NotInserted:
      return "not_inserted";
    case ProbeQuality::OutOfRange:
      return "out_of_range";
    case ProbeQuality::DriftSuspected:
      return "drift_suspected";
    case ProbeQuality::Rejected:
      return "rejected";
  }
  return "rejected";
}

ProbeReader::ProbeReader(ProbeBackend& backend, std::map<Texture, Calibration> calibrations,
                         ReaderParams params)
    : backend_(backend),
      calibrations_(std::move(calibrations)),
      params_(params),
      pad_uses_(params.pad_uses_at_start) {}

ProbeReading ProbeReader::read(const std::string& container_id, Texture texture,
                               double insertion_depth_m, double window_s) {
  ProbeReading r;
  r.texture = texture;
  r.pad_uses = pad_uses_;
  if (!std::isfinite(insertion_depth_m) || !std::isfinite(window_s) || window_s < 0.0) {
    r.reason = "insertion depth or window is not finite / negative";
    return r;
  }
  auto cal = calibrations_.find(texture);
  if (cal == calibrations_.end()) {
    r.reason = std::string("no calibration for texture ") + common::texture_name(texture);
    return r;
  }
  const bool contact_model = params_.insertion_model == InsertionModel::kContact;
  double fraction = 1.0;
  if (contact_model) {
    fraction = insertion_depth_m > params_.min_contact_depth_m ? 1.0 : 0.0;
  } else if (params_.pad_length_m > 0.0) {
    fraction = std::clamp(insertion_depth_m / params_.pad_length_m, 0.0, 1.0);
  }
  ProbeContext ctx{container_id, insertion_depth_m, fraction, pad_uses_};
  std::string reason;
  if (!backend_.begin(ctx, reason)) {
    r.reason = reason;
    return r;
  }
  r.pad_uses = ++pad_uses_;

  const AdcFrontEnd& fe = params_.front_end;
  r.temperature_c = params_.temperature_c;
  if (params_.use_thermistor) {
    const auto t = backend_.soil_temperature_c();
    if (t && std::isfinite(*t) && *t >= params_.thermistor_min_c && *t <= params_.thermistor_max_c) {
      r.temperature_c = *t;
      r.temperature_measured = true;
    }
  }
  const double temp_factor = resistance_at_calibration_temperature(
      1.0, r.temperature_c, params_.calibration_temperature_c);
  const auto n =
      static_cast<std::size_t>(std::max(1.0, std::round(window_s * params_.sample_rate_hz)));
  std::vector<double> raw(n), vwc(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int c = backend_.sample_raw();
    if (c < 0) {
      r.reason = std::string("ADC conversion failed (") + backend_.name() + " backend";
      const std::string why = backend_.last_error();
      r.reason += why.empty() ? std::string(")") : ": " + why + ")";
      return r;
    }
    raw[i] = c;
    vwc[i] = cal->second.vwc(fe.resistance(raw[i]) * temp_factor).vwc;
  }
  auto mean_std = [](const std::vector<double>& v, double& m, double& s) {
    m = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
    double ss = 0.0;
    for (double x : v) ss += (x - m) * (x - m);
    s = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
  };
  double vwc_mean_unused;
  mean_std(raw, r.raw, r.raw_std);
  mean_std(vwc, vwc_mean_unused, r.vwc_std);
  r.samples = n;
  r.resistance_ohm = fe.resistance(r.raw);
  const Calibration::Value v = cal->second.vwc(r.resistance_ohm * temp_factor);
  r.vwc = v.vwc;

  const double fs = static_cast<double>(fe.full_scale());
  char buf[160];
  if (contact_model && fraction < 1.0) {
    r.quality = ProbeQuality::NotInserted;
    std::snprintf(buf, sizeof buf, "no soil contact (insertion depth %.5f m <= %.5f m)",
                  insertion_depth_m, params_.min_contact_depth_m);
    r.reason = buf;
  } else if (!contact_model &&
             insertion_depth_m < params_.insertion_tolerance * params_.pad_length_m) {
    r.quality = ProbeQuality::NotInserted;
    std::snprintf(buf, sizeof buf, "pads inserted %.4f m of %.4f m (need %.0f %%)",
                  insertion_depth_m, params_.pad_length_m, 100.0 * params_.insertion_tolerance);
    r.reason = buf;
  } else if (r.raw <= params_.rail_margin_counts || r.raw >= fs - params_.rail_margin_counts) {
    r.quality = ProbeQuality::OutOfRange;
    std::snprintf(buf, sizeof buf, "raw %.1f counts at the ADC rail (0..%d)", r.raw,
                  fe.full_scale());
    r.reason = buf;
  } else if (!v.in_range || r.vwc < params_.vwc_min || r.vwc > params_.vwc_max) {
    r.quality = ProbeQuality::OutOfRange;
    std::snprintf(buf, sizeof buf, "resistance %.0f ohm (vwc %.3f) outside the %s calibration",
                  r.resistance_ohm, r.vwc, common::texture_name(texture));
    r.reason = buf;
  } else if (pad_uses_ >= params_.drift_suspect_after_uses) {
    r.quality = ProbeQuality::DriftSuspected;
    std::snprintf(buf, sizeof buf, "pads used %llu times (>= %llu): corrosion drift suspected",
                  static_cast<unsigned long long>(pad_uses_),
                  static_cast<unsigned long long>(params_.drift_suspect_after_uses));
    r.reason = buf;
  } else {
    r.quality = ProbeQuality::Ok;
  }
  return r;
}

}  // namespace iwm::probe
