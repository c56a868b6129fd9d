#include "iwm/probe/commands.hpp"

#include "iwm/probe/serial.hpp"

#include <cmath>
#include <iomanip>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>

namespace iwm::probe {
namespace {

bool check_range(std::ostream& err, const char* name, double v, double lo, double hi,
                 const char* unit) {
  if (std::isfinite(v) && v >= lo && v <= hi) return true;
  err << "error: " << name << " = " << v << " is out of range [" << lo << ", " << hi << "] " << unit
      << "\n";
  return false;
}

/// The --texture of a subcommand; false (the error on `err`) when it is not an NRCS group.
bool parse_texture(const std::string& name, std::ostream& err, Texture& out) {
  try {
    out = common::texture_from_name(name);
    return true;
  } catch (const std::invalid_argument&) {
    err << "error: --texture '" << name
        << "' is unknown (coarse, moderately_coarse, medium, fine)\n";
    return false;
  }
}

}  // namespace

std::string assessment_json(const Assessment& a, int indent) {
  nlohmann::json j;
  j["available_water_pct"] = a.available_water_pct;
  j["sigma_pct"] = a.sigma_pct;
  j["band"] = a.band;
  j["band_description"] = a.band_description;
  j["band_probabilities"] = {{"0-25", a.band_probabilities[0]},
                             {"25-50", a.band_probabilities[1]},
                             {"50-75", a.band_probabilities[2]},
                             {"75-100", a.band_probabilities[3]}};
  j["confidence"] = a.confidence;
  j["valid"] = a.valid;
  j["chi2"] = a.chi2;
  j["note"] = a.note;
  j["modalities"] = nlohmann::json::array();
  for (const auto& m : a.modalities) {
    j["modalities"].push_back({{"modality", m.modality},
                               {"valid", m.valid},
                               {"available_water_pct", m.available_water_pct},
                               {"raw_pct", m.raw_pct},
                               {"sigma_pct", m.sigma_pct},
                               {"note", m.note}});
  }
  return j.dump(indent);
}

int assess_command(const AssessArgs& args, const AssessmentParams& params, std::ostream& out,
                   std::ostream& err) {
  VisitFeatures f;
  if (!parse_texture(args.texture, err, f.texture)) return 2;
  const auto hyd = common::typical_hydraulics(f.texture);
  f.field_capacity = args.field_capacity.value_or(hyd.field_capacity);
  f.wilting_point = args.wilting_point.value_or(hyd.wilting_point);
  bool ok = check_range(err, "--vwc", args.vwc, 0.0, 0.6, "m3/m3");
  if (args.compliance) ok &= check_range(err, "--compliance", *args.compliance, 1e-9, 1.0, "m/N");
  if (args.lightness) ok &= check_range(err, "--lightness", *args.lightness, 0.0, 100.0, "L*");
  if (args.reference_lightness) {
    ok &= check_range(err, "--reference-lightness", *args.reference_lightness, 1.0, 100.0, "L*");
  }
  ok &= check_range(err, "--field-capacity", f.field_capacity, 0.01, 0.8, "m3/m3");
  ok &= check_range(err, "--wilting-point", f.wilting_point, 0.0, 0.79, "m3/m3");
  if (ok && f.wilting_point >= f.field_capacity) {
    err << "error: --wilting-point " << f.wilting_point << " must be below --field-capacity "
        << f.field_capacity << "\n";
    ok = false;
  }
  static const char* kQualities[] = {"ok", "not_inserted", "out_of_range", "drift_suspected",
                                     "rejected"};
  static const char* kStatuses[] = {"ok",       "rigid_obstacle", "force_limit", "cancelled",
                                    "rejected", "watchdog",       "workspace",   "timeout"};
  auto one_of = [&](const char* name, const std::string& v, const auto& allowed) {
    for (const char* a : allowed) {
      if (v == a) return true;
    }
    err << "error: " << name << " '" << v << "' is unknown (";
    for (std::size_t i = 0; i < std::size(allowed); ++i) err << (i ? ", " : "") << allowed[i];
    err << ")\n";
    return false;
  };
  ok &= one_of("--probe-quality", args.probe_quality, kQualities);
  ok &= one_of("--feel-status", args.feel_status, kStatuses);
  if (args.reference_lightness && !args.lightness) {
    err << "error: --reference-lightness needs --lightness\n";
    ok = false;
  }
  if (args.prior_sigma_pct && !args.prior_pct) {
    err << "error: --prior-sigma needs --prior\n";
    ok = false;
  }
  if (args.prior_pct) ok &= check_range(err, "--prior", *args.prior_pct, 0.0, 100.0, "%");
  if (args.prior_sigma_pct) {
    ok &= check_range(err, "--prior-sigma", *args.prior_sigma_pct, 0.1, 100.0, "%");
  }
  if (!ok) return 2;

  f.probe = ProbeFeature{args.vwc, args.probe_quality, 0.0};
  if (args.compliance) f.feel = FeelFeature{*args.compliance, args.feel_status};
  if (args.lightness) {
    AppearanceFeature ap;
    ap.lightness = *args.lightness;
    ap.reference_lightness = args.reference_lightness.value_or(0.0);
    f.appearance = ap;
  }
  if (args.prior_pct) f.prior = PriorFeature{*args.prior_pct, args.prior_sigma_pct.value_or(20.0)};

  const Assessment a = assess(f, params);
  if (args.json) {
    out << assessment_json(a) << "\n";
    return 0;
  }
  out << std::fixed << std::setprecision(1);
  out << "available water: " << a.available_water_pct << " % (+/- " << a.sigma_pct << ")  band "
      << a.band << "  confidence " << std::setprecision(2) << a.confidence << "\n";
  out << a.band_description << "\n";
  for (const auto& m : a.modalities) {
    out << "  " << std::left << std::setw(11) << m.modality << std::right;
    if (m.valid) {
      out << std::setprecision(1) << std::setw(6) << m.available_water_pct << " % +/- "
          << m.sigma_pct;
    } else {
      out << "   --- ";
    }
    if (!m.note.empty()) out << "  (" << m.note << ")";
    out << "\n";
  }
  out << "note: " << a.note << "\n";
  return 0;
}

int calibrate_command(const CalibrateArgs& args, const ProbeConfig& config, std::ostream& out,
                      std::ostream& err) {
  Texture texture;
  if (!parse_texture(args.texture, err, texture)) return 2;
  std::vector<CalibrationPoint> points;
  if (args.synthesize > 0) {
    SimProbeParams sp = config.sim;
    sp.seed = args.seed;
    SimProbeBackend sim(config.reader.front_end, sp);
    // Lab samples prepared at log-spaced water contents (the curve is a power law), each
    // within +/-3 % of its nominal value, read for one second with fresh pads at the
    // calibration temperature.
    std::mt19937 rng(args.seed);
    std::uniform_real_distribution<double> jitter(-0.03, 0.03);
    const int n_conv = std::max(1, static_cast<int>(config.reader.sample_rate_hz));
    for (int i = 0; i < args.synthesize; ++i) {
      const double s = args.synthesize > 1 ? static_cast<double>(i) / (args.synthesize - 1) : 0.5;
      const double vwc = args.vwc_lo * std::pow(args.vwc_hi / args.vwc_lo, s) * (1.0 + jitter(rng));
      sim.set_truth("lab", {texture, vwc, config.reader.calibration_temperature_c});
      std::string reason;
      sim.begin({"lab", config.reader.pad_length_m, 1.0, 0}, reason);
      double sum = 0.0;
      for (int k = 0; k < n_conv; ++k) sum += sim.sample_raw();
      points.push_back({sum / n_conv, vwc});
    }
  } else if (!args.samples_file.empty()) {
    try {
      points = read_calibration_file(args.samples_file);
    } catch (const std::exception& e) {
      err << "error: --samples " << e.what() << "\n";
      return 2;
    }
  } else {
    err << "error: give --samples FILE or --synthesize N\n";
    return 2;
  }
  Calibration cal;
  try {
    cal = Calibration::fit(points, config.reader.front_end, config.calibration_model);
  } catch (const std::invalid_argument& e) {
    err << "error: --samples: " << e.what() << "\n";
    return 2;
  }
  const auto knots = cal.knots_raw(config.reader.front_end);
  if (args.synthesize > 0) {
    err << "# synthesized samples (raw,vwc):\n";
    for (const auto& p : points) err << "#   " << p.raw << "," << p.vwc << "\n";
  }
  err << "calibration " << args.texture << ": " << points.size() << " samples, " << knots.size()
      << " monotone knots, fit RMSE " << cal.fit_rmse()
      << " m3/m3; power law R(0.25) = " << cal.power_law_r_ref_ohm()
      << " ohm, n = " << cal.power_law_exponent() << "\n";
  out << calibration_yaml(texture, knots);
  return 0;
}

int read_command(const ReadArgs& args, const ProbeConfig& config, std::ostream& out,
                 std::ostream& err) {
  Texture texture;
  if (!parse_texture(args.texture, err, texture)) return 2;
  if (!check_range(err, "--depth", args.depth_m, 0.0, 0.5, "m") ||
      !check_range(err, "--window", args.window_s, 0.0, config.max_window_s, "s")) {
    return 2;
  }
  if (args.count < 1 || args.count > 100000) {
    err << "error: --count " << args.count << " is out of range [1, 100000]\n";
    return 2;
  }
  if (config.backend == "sim") {
    err << "error: probe.backend is sim: the simulated probe reads the world's truth over DDS; "
           "`read` is for a device backend (iio, serial)\n";
    return 2;
  }
  std::unique_ptr<ProbeBackend> backend;
  try {
    backend = make_probe_backend(config);
  } catch (const std::exception& e) {
    err << "error: " << e.what() << "\n";
    return 2;
  }
  std::string why;
  if (!backend->ready(why)) {
    err << "error: probe backend '" << backend->name() << "' cannot start: " << why << "\n";
    return 3;
  }
  ProbeReader reader(*backend, fit_calibrations(config), config.reader);
  bool all_ok = true;
  for (int i = 0; i < args.count; ++i) {
    const ProbeReading r = reader.read("bench", texture, args.depth_m, args.window_s);
    all_ok = all_ok && r.quality == ProbeQuality::Ok;
    if (args.json) {
      nlohmann::json j{{"reading", i + 1},
                       {"quality", quality_name(r.quality)},
                       {"reason", r.reason},
                       {"raw", r.raw},
                       {"raw_std", r.raw_std},
                       {"resistance_ohm", r.resistance_ohm},
                       {"temperature_c", r.temperature_c},
                       {"temperature_measured", r.temperature_measured},
                       {"vwc", r.vwc},
                       {"vwc_std", r.vwc_std},
                       {"samples", r.samples},
                       {"texture", common::texture_name(texture)}};
      out << j.dump() << "\n";
    } else {
      out << "reading " << (i + 1) << ": " << quality_name(r.quality);
      if (r.quality != ProbeQuality::Rejected) {
        out << " raw " << std::fixed << std::setprecision(1) << r.raw << " +/- " << r.raw_std
            << " counts, " << std::setprecision(0) << r.resistance_ohm << " ohm, "
            << std::setprecision(1) << r.temperature_c << " degC"
            << (r.temperature_measured ? " (thermistor)" : " (configured)") << ", vwc "
            << std::setprecision(3) << r.vwc << " m3/m3, " << r.samples << " samples";
      }
      if (!r.reason.empty()) out << " (" << r.reason << ")";
      out << "\n";
    }
  }
  if (const auto* serial = dynamic_cast<const SerialProbeBackend*>(backend.get())) {
    const SerialStats s = serial->stats();
    err << "serial " << config.serial.device << ": " << s.samples << " samples, "
        << s.dropped_stale << " stale dropped, " << s.bad_checksum << " bad checksums, "
        << s.malformed << " malformed, " << s.overlong << " overlong, " << s.lost_samples
        << " lost (" << s.seq_gaps << " gaps), " << s.stalls << " stalls, " << s.disconnects
        << " disconnects, " << s.connects << " connects\n";
  }
  return all_ok ? 0 : 1;
}

}  // namespace iwm::probe
