#include <cmath>
#include <string>

#include "iwm/probe/assessment.hpp"
#include "iwm/probe/probe.hpp"
#include "iwm/probe/serial.hpp"

namespace iwm::probe {
namespace {

// Calibration points (raw counts of the default 12-bit / 3.3 V / 10 kOhm front end, VWC m3/m3)
// per texture at 25 degC with fresh pads. Produced by
// `iwm_probe calibrate --texture T --synthesize 12 --seed S` (S = 11, 12, 13, 14 in
// texture order) (simulated lab samples of known
// VWC, so they carry the sim's contact scatter); must equal config/sections/probe.yaml.
constexpr const char* kDefaultCalibrationYaml = R"(
coarse: [[277.8, 0.5098], [446.4, 0.3935], [691.6, 0.3056], [1115.4, 0.2254], [1539.6, 0.1778], [1965.3, 0.1437], [2611.6, 0.1042], [2980.4, 0.0846], [3355.4, 0.0650], [3650.1, 0.0484], [3785.4, 0.0396], [3917.6, 0.0295]]
moderately_coarse: [[237.4, 0.5193], [390.5, 0.3911], [631.8, 0.2929], [892.4, 0.2343], [1320.2, 0.1767], [1780.6, 0.1372], [2293.3, 0.1052], [2765.7, 0.0812], [3070.6, 0.0670], [3464.9, 0.0487], [3637.7, 0.0400], [3825.0, 0.0295]]
medium: [[201.9, 0.5096], [326.5, 0.3824], [479.4, 0.3015], [729.8, 0.2289], [1017.2, 0.1809], [1340.0, 0.1457], [1854.1, 0.1083], [2236.0, 0.0878], [2826.3, 0.0622], [3147.4, 0.0498], [3377.9, 0.0409], [3660.4, 0.0296]]
fine: [[167.4, 0.4745], [220.3, 0.3969], [325.7, 0.3062], [474.7, 0.2364], [704.2, 0.1777], [987.2, 0.1365], [1309.7, 0.1070], [1711.6, 0.0823], [2129.4, 0.0638], [2614.4, 0.0471], [2855.4, 0.0399], [3176.8, 0.0310]]
)";

}  // namespace

std::map<Texture, std::vector<CalibrationPoint>> default_calibration_points() {
  const YAML::Node n = YAML::Load(kDefaultCalibrationYaml);
  std::map<Texture, std::vector<CalibrationPoint>> out;
  for (const auto& name : common::texture_names()) {
    for (const auto& pt : n[name]) {
      out[common::texture_from_name(name)].push_back({pt[0].as<double>(), pt[1].as<double>()});
    }
  }
  return out;
}

const common::Schema& probe_schema() {
  static const common::Schema schema = [] {
    common::Schema s("probe");
    s.add_string("calibration_file", "",
                 "YAML whose `probe:` values override this section (probe calibration and "
                 "assessment models from `iwm_scheduler calibrate`), relative to this file; "
                 "empty: none")
        .add_string("backend", "sim",
                 "where raw counts come from: sim (SimTruth through the soil models), iio "
                 "(a real ADC via Linux IIO sysfs) or serial (a microcontroller streaming "
                 "checksummed lines, docs/probe-serial.md)",
                 {"sim", "iio", "serial"})
        .add_string("iio.raw_path", "/sys/bus/iio/devices/iio:device0/in_voltage0_raw",
                    "iio backend: file with the raw ADC counts of the divider")
        .add_string("iio.temperature_path", "",
                    "iio backend: the probe thermistor's temperature channel (in_temp_input, "
                    "milli-degC); empty: the probe has none")
        .add_string("serial.device", "/dev/ttyACM0",
                    "serial backend: the port (best a /dev/serial/by-id/ link, stable across "
                    "re-plugging)")
        .add_int("serial.baud", 115200, "baud", 9600, 921600,
                 "serial backend: 9600, 19200, 38400, 57600, 115200, 230400, 460800 or 921600")
        .add_double("serial.sample_timeout_s", 0.5, "s", 0.01, 10.0,
                    "serial backend: a reading fails when no valid line comes for this long")
        .add_double("serial.connect_timeout_s", 3.0, "s", 0.05, 60.0,
                    "serial backend: time to (re)open the port and see a valid line at the "
                    "start of a reading (and at service start)")
        .add_int("serial.max_line_bytes", 96, "B", 16, 4096,
                 "serial backend: longer lines are dropped as garbage")
        .add_int("adc.bits", 12, "bit", 8, 24, "ADC resolution")
        .add_double("adc.reference_v", 3.3, "V", 0.5, 12.0, "ADC reference = divider supply")
        .add_double("adc.divider_ohm", 10000.0, "ohm", 10.0, 1e7,
                    "series divider resistor (soil on the low side)")
        .add_string("pads.insertion_model", "contact",
                    "depth: the arm's insertion depth / pad length is the wetted fraction "
                    "(not_inserted below insertion_tolerance); contact: the depth only says the "
                    "arm touched the soil (the simulated arm's spring contact gives mm depths)",
                    {"contact", "depth"})
        .add_double("pads.min_contact_depth_m", 0.0, "m", 0.0, 0.1,
                    "contact model: deeper than this counts as in the soil")
        .add_double("pads.length_m", 0.025, "m", 0.001, 0.2, "exposed pad length")
        .add_double("pads.insertion_tolerance", 0.8, "", 0.1, 1.0,
                    "pads count as inserted from this fraction of their length")
        .add_int("pads.uses_at_start", 0, "", 0, 1e9, "readings already done with these pads")
        .add_int("pads.drift_suspect_after_uses", 400, "", 1, 1e9,
                 "from this many uses on, readings are flagged drift_suspected")
        .add_double("sampling.rate_hz", 50.0, "Hz", 1.0, 10000.0, "ADC conversions per second")
        .add_double("sampling.default_window_s", 1.0, "s", 0.0, 60.0,
                    "window when a request asks for 0 (a negative one is refused)")
        .add_double("sampling.max_window_s", 10.0, "s", 0.0, 600.0,
                    "longer requested windows are refused")
        .add_bool("sampling.pace_realtime", true,
                  "hold the reading for the window in wall time (false: return at once)")
        .add_double("compensation.temperature_c", 22.0, "degC", -10.0, 60.0,
                    "assumed soil temperature (no sensor): resistance is referred to the "
                    "calibration temperature at 2 %/degC")
        .add_double("compensation.calibration_temperature_c", 25.0, "degC", -10.0, 60.0,
                    "temperature of the calibration points")
        .add_bool("compensation.thermistor", true,
                  "compensate with the probe's own thermistor when the backend has one (sim: "
                  "sim.thermistor; iio: iio.temperature_path); a reading of it outside "
                  "-10..60 degC, or none, falls back to temperature_c")
        .add_int("quality.rail_margin_counts", 8, "counts", 0, 1e6,
                 "mean raw this close to 0 or full scale is out_of_range")
        .add_double("quality.vwc_min", 0.0, "m3/m3", 0.0, 1.0, "plausible VWC, lower")
        .add_double("quality.vwc_max", 0.6, "m3/m3", 0.0, 1.0, "plausible VWC, upper")
        .add_double("sim.noise_v", 0.002, "V", 0.0, 1.0, "white noise on the divider voltage")
        .add_double("sim.contact_sigma", 0.04, "", 0.0, 2.0,
                    "per-insertion lognormal scatter of the pad contact resistance")
        .add_double("sim.drift_per_use", 0.0005, "1/use", 0.0, 1.0,
                    "corrosion: fractional resistance increase per use")
        .add_double("sim.soil_temperature_c", 22.0, "degC", -10.0, 60.0,
                    "temperature of the simulated soil when the world publishes none")
        .add_bool("sim.thermistor", true, "the simulated probe carries a thermistor")
        .add_double("sim.thermistor_sigma_c", 0.3, "degC", 0.0, 10.0,
                    "noise of the simulated thermistor per reading (1 sigma)")
        .add_int("sim.seed", 1, "", 0, 4294967295.0, "noise seed")
        .add_string("calibration_model", "power_law",
                    "curve through the calibration points: power_law (least squares) or "
                    "piecewise (isotonic knots, interpolated in log-log)",
                    {"power_law", "piecewise"})
        // No default node: a non-empty YAML default would be shared by reference with every
        // Params copy. Textures the file leaves out keep default_calibration_points().
        .add_node("calibration",
                  "per texture (coarse, moderately_coarse, medium, fine): list of [raw counts, "
                  "vwc m3/m3]; fitted to a monotone curve; textures not given keep the "
                  "built-in points (config/sections/probe.yaml)");
    add_assessment_keys(s, "assessment");
    common::add_ledger_keys(s, "probe.db");
    return s;
  }();
  return schema;
}

ProbeConfig probe_config_from(const common::Params& p) {
  ProbeConfig c;
  c.backend = p.get_string("backend");
  c.iio_raw_path = p.get_string("iio.raw_path");
  c.iio_temperature_path = p.get_string("iio.temperature_path");
  c.serial.device = p.get_string("serial.device");
  c.serial.baud = static_cast<int>(p.get_int("serial.baud"));
  try {
    serial_speed_constant(c.serial.baud);
  } catch (const std::invalid_argument& e) {
    throw common::ConfigError("serial.baud", e.what());
  }
  c.serial.sample_timeout_s = p.get_double("serial.sample_timeout_s");
  c.serial.connect_timeout_s = p.get_double("serial.connect_timeout_s");
  c.serial.max_line_bytes = static_cast<std::size_t>(p.get_int("serial.max_line_bytes"));
  ReaderParams& r = c.reader;
  r.front_end.bits = static_cast<int>(p.get_int("adc.bits"));
  c.serial.full_scale = r.front_end.full_scale();
  r.front_end.reference_v = p.get_double("adc.reference_v");
  r.front_end.divider_ohm = p.get_double("adc.divider_ohm");
  r.sample_rate_hz = p.get_double("sampling.rate_hz");
  r.pad_length_m = p.get_double("pads.length_m");
  r.insertion_model = p.get_string("pads.insertion_model") == "depth" ? InsertionModel::kDepth
                                                                      : InsertionModel::kContact;
  r.min_contact_depth_m = p.get_double("pads.min_contact_depth_m");
  r.insertion_tolerance = p.get_double("pads.insertion_tolerance");
  r.rail_margin_counts = static_cast<int>(p.get_int("quality.rail_margin_counts"));
  r.temperature_c = p.get_double("compensation.temperature_c");
  r.calibration_temperature_c = p.get_double("compensation.calibration_temperature_c");
  r.use_thermistor = p.get_bool("compensation.thermistor");
  r.pad_uses_at_start = static_cast<std::uint64_t>(p.get_int("pads.uses_at_start"));
  r.drift_suspect_after_uses =
      static_cast<std::uint64_t>(p.get_int("pads.drift_suspect_after_uses"));
  r.vwc_min = p.get_double("quality.vwc_min");
  r.vwc_max = p.get_double("quality.vwc_max");
  if (r.vwc_min >= r.vwc_max) throw common::ConfigError("quality.vwc_max", "must exceed vwc_min");
  c.sim.noise_v = p.get_double("sim.noise_v");
  c.sim.contact_sigma = p.get_double("sim.contact_sigma");
  c.sim.drift_per_use = p.get_double("sim.drift_per_use");
  c.sim.seed = static_cast<std::uint32_t>(p.get_int("sim.seed"));
  c.sim.thermistor = p.get_bool("sim.thermistor");
  c.sim.thermistor_sigma_c = p.get_double("sim.thermistor_sigma_c");
  c.sim_soil_temperature_c = p.get_double("sim.soil_temperature_c");
  c.default_window_s = p.get_double("sampling.default_window_s");
  c.max_window_s = p.get_double("sampling.max_window_s");
  c.pace_realtime = p.get_bool("sampling.pace_realtime");

  c.state = common::ledger_options(p);
  c.calibration_model = p.get_string("calibration_model") == "piecewise"
                            ? Calibration::Model::kPiecewise
                            : Calibration::Model::kPowerLaw;
  c.calibration_points = default_calibration_points();
  const YAML::Node& cal = p.get_node("calibration");
  if (!cal.IsDefined() || cal.IsNull()) return c;
  if (!cal.IsMap()) throw common::ConfigError("calibration", "must be a map texture -> points");
  for (const auto& kv : cal) {
    const std::string name = kv.first.as<std::string>();
    const std::string path = "calibration." + name;
    Texture t;
    try {
      t = common::texture_from_name(name);
    } catch (const std::invalid_argument&) {
      throw common::ConfigError(path, "unknown texture (coarse, moderately_coarse, medium, fine)");
    }
    if (!kv.second.IsSequence() || kv.second.size() < 2) {
      throw common::ConfigError(path, "needs a list of at least 2 [raw, vwc] points");
    }
    std::vector<CalibrationPoint> pts;
    for (std::size_t i = 0; i < kv.second.size(); ++i) {
      const YAML::Node& pt = kv.second[i];
      const std::string ip = path + "[" + std::to_string(i) + "]";
      double raw = 0.0, vwc = 0.0;
      try {
        if (!pt.IsSequence() || pt.size() != 2) throw YAML::Exception(YAML::Mark(), "");
        raw = pt[0].as<double>();
        vwc = pt[1].as<double>();
      } catch (const YAML::Exception&) {
        throw common::ConfigError(ip, "must be [raw counts, vwc]");
      }
      if (!(raw > 0.0) || raw >= r.front_end.full_scale()) {
        throw common::ConfigError(ip, "raw must be inside (0, full scale of the ADC)");
      }
      if (!(vwc > 0.0) || vwc >= 1.0) throw common::ConfigError(ip, "vwc must be in (0, 1)");
      pts.push_back({raw, vwc});
    }
    c.calibration_points[t] = std::move(pts);
  }
  return c;
}

std::map<Texture, Calibration> fit_calibrations(const ProbeConfig& c) {
  std::map<Texture, Calibration> out;
  for (const auto& name : common::texture_names()) {
    const Texture t = common::texture_from_name(name);
    auto it = c.calibration_points.find(t);
    if (it == c.calibration_points.end()) {
      throw common::ConfigError("calibration." + name, "missing (every texture needs a curve)");
    }
    try {
      out.emplace(t, Calibration::fit(it->second, c.reader.front_end, c.calibration_model));
    } catch (const std::invalid_argument& e) {
      throw common::ConfigError("calibration." + name, e.what());
    }
  }
  return out;
}

}  // namespace iwm::probe

namespace iwm::probe {

std::unique_ptr<ProbeBackend> make_probe_backend(const ProbeConfig& c) {
  if (c.backend == "iio") {
    return std::make_unique<IioAdcBackend>(c.iio_raw_path, c.reader.front_end.full_scale(),
                                           c.iio_temperature_path);
  }
  if (c.backend == "serial") return std::make_unique<SerialProbeBackend>(c.serial);
  if (c.backend == "sim") return std::make_unique<SimProbeBackend>(c.reader.front_end, c.sim);
  throw common::ConfigError("backend", "unknown backend '" + c.backend + "'");
}

}  // namespace iwm::probe
