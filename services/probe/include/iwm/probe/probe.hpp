#pragma once
// The resistive two-pad soil-moisture probe: its electrical front end (voltage divider + ADC),
// a backend interface (simulated pads in simulated soil by default; a real ADC would implement
// the same), the per-texture calibration raw -> VWC and the reader that averages a hold window
// and flags the reading. Pure: no DDS.

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "iwm/common/config.hpp"
#include "iwm/common/ledger.hpp"
#include "iwm/common/greenhouse.hpp"

namespace iwm::probe {

using common::Texture;

/// The divider and the ADC. The soil sits on the low side of the divider:
/// V = V_ref R_soil / (R_soil + R_div), so dry soil (high R) reads high counts.
struct AdcFrontEnd {
  int bits = 12;               ///< ADC resolution
  double reference_v = 3.3;    ///< ADC reference and divider supply, V
  double divider_ohm = 10000;  ///< series resistor, ohm

  int full_scale() const { return (1 << bits) - 1; }
  /// Divider output for a soil resistance, V.
  double voltage(double resistance_ohm) const;
  /// Ideal (unquantised) counts for a resistance.
  double counts(double resistance_ohm) const;
  /// Resistance for (mean) counts, ohm; +inf at or above full scale, 0 at or below 0.
  double resistance(double counts) const;
  /// Quantises a voltage (with whatever noise it carries) to counts, clamped to the rails.
  int quantise(double volts) const;
};

/// One insertion of the pads, as the reader tells the backend.
struct ProbeContext {
  std::string container_id;
  double insertion_depth_m = 0.0;   ///< depth of the pads below the soil surface, m
  double insertion_fraction = 1.0;  ///< fraction of the pad length in the soil, 0..1
  std::uint64_t pad_uses = 0;       ///< readings done with these pads before this one
};

/// Where raw ADC counts come from.
class ProbeBackend {
 public:
  virtual ~ProbeBackend() = default;
  /// Starts one reading (one insertion). Returns false and sets `reason` when this backend
  /// cannot read the container (the sim has no truth for it, the hardware is absent).
  virtual bool begin(const ProbeContext& ctx, std::string& reason) = 0;
  /// One ADC conversion of the current reading, counts in [0, full_scale]; negative when the
  /// conversion failed (the reading is then rejected).
  virtual int sample_raw() = 0;
  /// The probe's own soil-temperature sensor (a thermistor beside the pads), degC, read once
  /// per reading after begin(); nullopt when this probe has none or it could not be read (the
  /// reader then compensates with the configured temperature).
  virtual std::optional<double> soil_temperature_c() { return std::nullopt; }
  /// Why the last begin() or conversion failed, when the backend knows more than "failed"
  /// (the serial port stalled, the device was unplugged); empty otherwise.
  virtual std::string last_error() const { return {}; }
  /// Whether the device answers (checked once at service start: a backend that cannot start
  /// stops the service with the reason). The simulation is always ready.
  virtual bool ready(std::string& reason) {
    (void)reason;
    return true;
  }
  virtual const char* name() const = 0;
};

/// What the simulated probe needs to know of one container.
struct SoilTruth {
  Texture texture = Texture::Medium;
  double vwc = 0.2;             ///< m3/m3
  double temperature_c = 22.0;  ///< soil temperature, degC
  /// > 0: the resistance of clean, fully inserted pads in this soil, ohm, as the simulated
  /// world computes it from its own physics (SimTruth.probe_resistance_ohm); the backend uses it
  /// as is. 0: the probe's nominal lab model (soil_models.hpp) from texture, vwc and temperature
  /// (`iwm_probe calibrate --synthesize`, the component benches).
  double resistance_ohm = 0.0;
};

struct SimProbeParams {
  double noise_v = 0.002;         ///< white noise on the divider voltage, V (1 sigma)
  double contact_sigma = 0.04;    ///< per-insertion lognormal spread of pad contact
  double drift_per_use = 0.0005;  ///< corrosion: resistance grows by this fraction per use
  bool thermistor = true;         ///< the simulated probe carries a thermistor
  double thermistor_sigma_c = 0.3;  ///< its noise per reading, degC (1 sigma)
  std::uint32_t seed = 1;
};

/// The serial backend's port and timing (serial.hpp, docs/probe-serial.md).
struct SerialProbeParams {
  std::string device = "/dev/ttyACM0";  ///< the port (a udev /dev/serial/by-id/ link is best)
  int baud = 115200;
  double sample_timeout_s = 0.5;   ///< a reading fails when no valid line comes for this long
  double connect_timeout_s = 3.0;  ///< begin(): open the port and see a valid line within this
  double reconnect_backoff_s = 0.1;      ///< first wait between opening attempts, doubled...
  double reconnect_backoff_max_s = 1.0;  ///< ...up to this
  std::size_t max_line_bytes = 96;
  int full_scale = 4095;  ///< from the ADC bits: a larger raw value is a malformed line
};

/// Simulated pads in the simulated soil of each container (SoilTruth::resistance_ohm).
/// Pads inserted over a fraction f < 1 of their length see R / f; not in the soil at all, an
/// open circuit. Thread-safe: set_truth() may be called from another thread than the reads.
class SimProbeBackend final : public ProbeBackend {
 public:
  SimProbeBackend(AdcFrontEnd front_end, SimProbeParams params);
  void set_truth(const std::string& container_id, const SoilTruth& truth);
  std::optional<SoilTruth> truth(const std::string& container_id) const;

  bool begin(const ProbeContext& ctx, std::string& reason) override;
  int sample_raw() override;
  /// The container's soil temperature (SoilTruth::temperature_c) plus the thermistor's noise;
  /// nullopt without a thermistor.
  std::optional<double> soil_temperature_c() override;
  const char* name() const override { return "sim"; }
  /// Resistance the current reading sees (after insertion, drift and contact), ohm.
  double current_resistance_ohm() const { return resistance_ohm_; }

 private:
  AdcFrontEnd fe_;
  SimProbeParams params_;
  mutable std::mutex mutex_;
  std::map<std::string, SoilTruth> truth_;
  std::mt19937 rng_;
  double resistance_ohm_ = 0.0;
  double temperature_c_ = 22.0;  // the current reading's soil
};

/// A real ADC through the Linux IIO sysfs interface: each conversion reads the integer in
/// `raw_path` (e.g. /sys/bus/iio/devices/iio:device0/in_voltage0_raw). The pads are wired as in
/// AdcFrontEnd; the container id is not needed (the pads are wherever the arm put them).
/// `temperature_path`, when not empty, is the probe thermistor's IIO temperature channel
/// (`in_temp_input`, milli-degC by the Linux IIO ABI).
class IioAdcBackend final : public ProbeBackend {
 public:
  IioAdcBackend(std::string raw_path, int full_scale, std::string temperature_path = {});
  bool begin(const ProbeContext& ctx, std::string& reason) override;
  int sample_raw() override;
  std::optional<double> soil_temperature_c() override;
  bool ready(std::string& reason) override { return begin(ProbeContext{}, reason); }
  const char* name() const override { return "iio"; }

 private:
  std::string path_;
  int full_scale_;
  std::string temperature_path_;
};

/// Resistance referred to the calibration temperature: the pore water conducts about 2 % more
/// per degC (kResistanceTempCoeffPerC, the linear correction of electrical conductivity to
/// 25 degC), so R_cal = R (1 + alpha (T - T_cal)).
double resistance_at_calibration_temperature(double resistance_ohm, double temperature_c,
                                             double calibration_temperature_c);
/// The same for mean ADC counts through the front end (the calibration's points are counts at
/// the calibration temperature).
double raw_at_calibration_temperature(const AdcFrontEnd& fe, double raw, double temperature_c,
                                      double calibration_temperature_c);

/// One calibration sample: mean raw counts of a reading in soil of known VWC.
struct CalibrationPoint {
  double raw = 0.0;  ///< counts
  double vwc = 0.0;  ///< m3/m3
};

/// A monotone curve resistance -> VWC for one texture. Fitted from (raw, vwc) points: raw is
/// turned into ln R through the front end, an isotonic (pool-adjacent-violators) regression
/// makes VWC non-increasing in ln R, and the curve interpolates the pooled knots linearly in
/// (ln R, ln VWC) — exact between knots for a power law. Outside the knots it extrapolates the
/// end segments and says so (in_range = false).
class Calibration {
 public:
  /// kPiecewise: the isotonic knots, interpolated (follows any monotone curve, keeps the
  /// points' scatter). kPowerLaw: the least-squares power law through the points (smooths the
  /// scatter; the right form for a resistive probe), valid over the points' resistance range.
  enum class Model { kPiecewise, kPowerLaw };
  /// Throws std::invalid_argument when fewer than 2 distinct usable points remain (or, for the
  /// power law, when VWC does not fall with resistance).
  static Calibration fit(const std::vector<CalibrationPoint>& points, const AdcFrontEnd& fe,
                         Model model = Model::kPowerLaw);
  Model model() const { return model_; }

  struct Value {
    double vwc;
    bool in_range;
  };
  /// VWC for a (temperature-compensated) resistance, ohm.
  Value vwc(double resistance_ohm) const;
  /// The pooled knots as (raw, vwc) points, ascending raw, to write back into config.
  std::vector<CalibrationPoint> knots_raw(const AdcFrontEnd& fe) const;
  /// Least-squares power law VWC = theta_ref (R / r_ref)^(-1/n) over the input points,
  /// reported as R at theta = 0.25 and n (a diagnostic of the fit).
  double power_law_r_ref_ohm() const { return power_r_ref_; }
  double power_law_exponent() const { return power_n_; }
  /// RMS of (curve - input VWC) over the input points, m3/m3.
  double fit_rmse() const { return rmse_; }

 private:
  Model model_ = Model::kPowerLaw;
  std::vector<double> log_r_;    // ascending
  std::vector<double> log_vwc_;  // non-increasing
  double power_r_ref_ = 0.0;
  double power_n_ = 0.0;
  double rmse_ = 0.0;
};

/// Reads "raw,vwc" lines (comments '#', blank lines and a non-numeric header are skipped).
/// Throws std::runtime_error naming the file and line of a malformed one.
std::vector<CalibrationPoint> read_calibration_file(const std::string& path);
/// YAML block to paste under `probe:` (the `calibration.<texture>` entry).
std::string calibration_yaml(Texture t, const std::vector<CalibrationPoint>& knots);

enum class ProbeQuality { Ok, NotInserted, OutOfRange, DriftSuspected, Rejected };
/// "ok", "not_inserted", "out_of_range", "drift_suspected", "rejected".
const char* quality_name(ProbeQuality q);

struct ProbeReading {
  ProbeQuality quality = ProbeQuality::Rejected;
  std::string reason;           ///< empty when ok
  double raw = 0.0;             ///< mean counts over the window
  double raw_std = 0.0;         ///< counts
  double resistance_ohm = 0.0;  ///< from the mean counts, before temperature compensation
  double temperature_c = 0.0;   ///< soil temperature the resistance was compensated with, degC
  bool temperature_measured = false;  ///< from the probe's thermistor (else the configured one)
  double vwc = 0.0;             ///< m3/m3
  double vwc_std = 0.0;         ///< spread of the per-sample VWC, m3/m3
  std::size_t samples = 0;
  Texture texture = Texture::Medium;  ///< calibration used
  std::uint64_t pad_uses = 0;         ///< readings done with these pads, this one included
};

/// How the reader decides the pads are in the soil.
///  kDepth: the arm's insertion depth over the pad length is the wetted fraction f (R / f);
///          flagged not_inserted below insertion_tolerance * pad_length_m.
///  kContact: the arm's depth only says whether it touched the soil (the simulated arm is a
///          force-controlled spring contact, 5 N / 1-40 kN/m = 0.1-5 mm, not a penetration
///          model); pads count as fully in above min_contact_depth_m, else not_inserted.
enum class InsertionModel { kDepth, kContact };

struct ReaderParams {
  AdcFrontEnd front_end;
  InsertionModel insertion_model = InsertionModel::kContact;
  double min_contact_depth_m = 0.0;  ///< kContact: deeper than this counts as in the soil
  double sample_rate_hz = 50.0;      ///< conversions per second of window
  double pad_length_m = 0.025;
  double insertion_tolerance = 0.8;  ///< pads count as inserted from this fraction of length
  int rail_margin_counts = 8;        ///< counts this close to 0 / full scale are out of range
  double temperature_c = 22.0;       ///< assumed soil temperature for compensation, degC
  double calibration_temperature_c = 25.0;
  /// Compensate with the backend's thermistor when it has one; a reading outside
  /// [thermistor_min_c, thermistor_max_c] (a broken or shorted sensor) is not used.
  bool use_thermistor = true;
  double thermistor_min_c = -10.0;
  double thermistor_max_c = 60.0;
  std::uint64_t pad_uses_at_start = 0;
  std::uint64_t drift_suspect_after_uses = 400;
  double vwc_min = 0.0;  ///< plausible VWC range, m3/m3
  double vwc_max = 0.6;
};

/// Averages a hold window of conversions into one flagged reading. Not thread-safe (one
/// worker thread reads).
class ProbeReader {
 public:
  ProbeReader(ProbeBackend& backend, std::map<Texture, Calibration> calibrations,
              ReaderParams params);
  /// Takes max(1, round(window_s * rate)) conversions as fast as the backend gives them
  /// (pacing to real time is the caller's business).
  ProbeReading read(const std::string& container_id, Texture texture, double insertion_depth_m,
                    double window_s);
  std::uint64_t pad_uses() const { return pad_uses_; }
  /// New pads (or cleaned ones): the use counter restarts.
  void reset_pads() { pad_uses_ = 0; }
  /// Pads that have already been used `uses` times (tests, benchmarks).
  void set_pad_uses(std::uint64_t uses) { pad_uses_ = uses; }
  const ReaderParams& params() const { return params_; }

 private:
  ProbeBackend& backend_;
  std::map<Texture, Calibration> calibrations_;
  ReaderParams params_;
  std::uint64_t pad_uses_ = 0;
};

/// The `probe` config section (without the assessment keys, which add_assessment_keys adds).
const common::Schema& probe_schema();
/// Default calibration points per texture (the same as config/sections/probe.yaml).
std::map<Texture, std::vector<CalibrationPoint>> default_calibration_points();

struct ProbeConfig {
  std::string backend = "sim";  ///< "sim", "iio" or "serial"
  std::string iio_raw_path;     ///< iio backend: sysfs file of raw counts
  std::string iio_temperature_path;  ///< iio backend: thermistor channel (milli-degC), or empty
  SerialProbeParams serial;          ///< serial backend
  ReaderParams reader;
  SimProbeParams sim;
  double sim_soil_temperature_c = 22.0;
  double default_window_s = 1.0;
  double max_window_s = 10.0;
  bool pace_realtime = true;
  std::map<Texture, std::vector<CalibrationPoint>> calibration_points;
  Calibration::Model calibration_model = Calibration::Model::kPowerLaw;
  /// Executed request ids and their readings (ReadingStore): "auto", a path or ":memory:".
  common::LedgerOptions state;  ///< the command ledger (state.*)
  std::string state_scope = "default";  ///< set by main: "domain-<N>" (not a config key)
};
/// Throws ConfigError naming e.g. "probe.calibration.medium[3]".
ProbeConfig probe_config_from(const common::Params& p);
/// The backend the config names (sim, iio, serial); not yet checked with ready().
std::unique_ptr<ProbeBackend> make_probe_backend(const ProbeConfig& c);
/// Fits every texture's calibration; ConfigError when a texture is missing or unusable.
std::map<Texture, Calibration> fit_calibrations(const ProbeConfig& c);

}  // namespace iwm::probe
