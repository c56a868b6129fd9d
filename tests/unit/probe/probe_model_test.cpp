#include <gtest/gtest.h>
#include <sstream>

#include <cmath>
#include <fstream>
#include <optional>

#include "iwm/probe/probe.hpp"
#include "iwm/probe/soil_models.hpp"

namespace iwm::probe {
namespace {

const Texture kTextures[] = {Texture::Coarse, Texture::ModeratelyCoarse, Texture::Medium,
                             Texture::Fine};

TEST(SoilModels, ResistanceFallsWithWaterContent) {
  for (Texture t : kTextures) {
    double prev = std::numeric_limits<double>::infinity();
    for (double vwc = 0.01; vwc <= 0.55; vwc += 0.01) {
      const double r = probe_resistance_ohm(t, vwc, 25.0);
      EXPECT_LT(r, prev) << common::texture_name(t) << " vwc " << vwc;
      prev = r;
    }
  }
}

TEST(SoilModels, ResistanceFallsWithTemperatureAndFinerTexture) {
  EXPECT_NEAR(probe_resistance_ohm(Texture::Medium, 0.25, 25.0), 1800.0, 1e-9);
  const double r25 = probe_resistance_ohm(Texture::Medium, 0.2, 25.0);
  const double r35 = probe_resistance_ohm(Texture::Medium, 0.2, 35.0);
  EXPECT_NEAR(r25 / r35, 1.2, 1e-9);  // 2 %/degC
  EXPECT_GT(probe_resistance_ohm(Texture::Coarse, 0.2, 25.0),
            probe_resistance_ohm(Texture::Fine, 0.2, 25.0));
}

TEST(SoilModels, StiffnessAndLightnessFallWithWater) {
  for (Texture t : kTextures) {
    EXPECT_GT(expected_stiffness_n_per_m(t, 0.0), expected_stiffness_n_per_m(t, 0.5));
    EXPECT_GT(expected_stiffness_n_per_m(t, 0.5), expected_stiffness_n_per_m(t, 1.0));
    EXPECT_NEAR(expected_stiffness_n_per_m(t, 1.0), soil_physics(t).stiffness_fc_n_per_m, 1e-6);
    EXPECT_GT(expected_lightness(t, 0.0), expected_lightness(t, 1.0));
    EXPECT_DOUBLE_EQ(expected_lightness(t, 1.0), expected_lightness(t, 1.4));
  }
}

double srgb8_to_lightness(const std::array<std::uint8_t, 3>& rgb) {
  auto lin = [](std::uint8_t v) {
    const double c = v / 255.0;
    return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
  };
  const double y = 0.2126729 * lin(rgb[0]) + 0.7151522 * lin(rgb[1]) + 0.0721750 * lin(rgb[2]);
  return y > 0.008856 ? 116.0 * std::cbrt(y) - 16.0 : 903.3 * y;
}

TEST(SoilModels, SrgbColourHasTheExpectedLightness) {
  for (Texture t : kTextures) {
    for (double a : {0.0, 0.5, 1.0}) {
      const auto rgb = expected_soil_srgb(t, a);
      EXPECT_NEAR(srgb8_to_lightness(rgb), expected_lightness(t, a), 0.6);
      EXPECT_GT(rgb[0], rgb[2]);  // brown: more red than blue
    }
  }
  const auto white = lab_to_srgb8(100.0, 0.0, 0.0);
  EXPECT_EQ(white[0], 255);
  EXPECT_EQ(white[2], 255);
}

TEST(AdcFrontEnd, QuantisesAndInverts) {
  AdcFrontEnd fe;  // 12 bit, 3.3 V, 10 kOhm
  EXPECT_EQ(fe.full_scale(), 4095);
  EXPECT_EQ(fe.quantise(-1.0), 0);
  EXPECT_EQ(fe.quantise(10.0), 4095);
  const double lsb = 3.3 / 4095.0;
  EXPECT_EQ(fe.quantise(100 * lsb + 0.49 * lsb), 100);
  EXPECT_EQ(fe.quantise(100 * lsb + 0.51 * lsb), 101);
  // Equal resistors: half scale.
  EXPECT_NEAR(fe.counts(10000.0), 4095.0 / 2.0, 1e-9);
  for (double r : {300.0, 1800.0, 10000.0, 90000.0}) {
    EXPECT_NEAR(fe.resistance(fe.counts(r)), r, 1e-6 * r);
  }
  EXPECT_TRUE(std::isinf(fe.resistance(4095.0)));
  AdcFrontEnd fe8;
  fe8.bits = 8;
  EXPECT_EQ(fe8.full_scale(), 255);
  // A coarser ADC resolves a small resistance change worse: the quantised counts collapse.
  const int a12 = fe.quantise(fe.voltage(1800.0)), b12 = fe.quantise(fe.voltage(1810.0));
  const int a8 = fe8.quantise(fe8.voltage(1800.0)), b8 = fe8.quantise(fe8.voltage(1810.0));
  EXPECT_NE(a12, b12);
  EXPECT_EQ(a8, b8);
}

std::vector<CalibrationPoint> exact_points(Texture t, const AdcFrontEnd& fe) {
  std::vector<CalibrationPoint> pts;
  for (double vwc = 0.03; vwc <= 0.5; vwc *= 1.3) {
    pts.push_back({fe.counts(probe_resistance_ohm(t, vwc, 25.0)), vwc});
  }
  return pts;
}

TEST(Calibration, RoundTripBothModels) {
  AdcFrontEnd fe;
  for (auto model : {Calibration::Model::kPowerLaw, Calibration::Model::kPiecewise}) {
    for (Texture t : kTextures) {
      const Calibration c = Calibration::fit(exact_points(t, fe), fe, model);
      for (double vwc : {0.05, 0.12, 0.2, 0.33, 0.40}) {
        const auto v = c.vwc(probe_resistance_ohm(t, vwc, 25.0));
        EXPECT_TRUE(v.in_range);
        EXPECT_NEAR(v.vwc, vwc, 1e-3) << common::texture_name(t);
      }
      // Written back as knots and refitted: the same curve.
      const Calibration c2 = Calibration::fit(c.knots_raw(fe), fe, model);
      EXPECT_NEAR(c2.vwc(2000.0).vwc, c.vwc(2000.0).vwc, 1e-4);
    }
  }
  const Calibration p = Calibration::fit(exact_points(Texture::Medium, fe), fe);
  EXPECT_NEAR(p.power_law_exponent(), 1.8, 1e-3);
  EXPECT_NEAR(p.power_law_r_ref_ohm(), 1800.0, 1.0);
}

TEST(Calibration, IsotonicFitIsMonotoneOnNoisyPoints) {
  AdcFrontEnd fe;
  auto pts = exact_points(Texture::Medium, fe);
  std::swap(pts[3].vwc, pts[4].vwc);  // a violation
  const Calibration c = Calibration::fit(pts, fe, Calibration::Model::kPiecewise);
  double prev = 1.0;
  for (double r = 200.0; r < 60000.0; r *= 1.05) {
    const double v = c.vwc(r).vwc;
    EXPECT_LE(v, prev + 1e-12);
    prev = v;
  }
  EXPECT_FALSE(c.vwc(1e6).in_range);
  EXPECT_THROW(Calibration::fit({{1000.0, 0.2}}, fe), std::invalid_argument);
}

TEST(Calibration, ReadsSampleFileAndNamesBadLine) {
  const std::string path = ::testing::TempDir() + "/cal_samples.csv";
  {
    std::ofstream f(path);
    f << "raw,vwc\n# comment\n3000,0.05\n1500, 0.15\n\n400,0.40\n";
  }
  auto pts = read_calibration_file(path);
  ASSERT_EQ(pts.size(), 3u);
  EXPECT_DOUBLE_EQ(pts[1].raw, 1500.0);
  EXPECT_DOUBLE_EQ(pts[1].vwc, 0.15);
  {
    std::ofstream f(path);
    f << "3000,0.05\n1500;x\n";
  }
  try {
    read_calibration_file(path);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":2:"), std::string::npos) << e.what();
  }
  const std::string yaml = calibration_yaml(Texture::Fine, pts);
  EXPECT_NE(yaml.find("fine: [[3000.0, 0.0500]"), std::string::npos) << yaml;
}

struct Rig {
  explicit Rig(SimProbeParams sp = {}, ReaderParams rp = {})
      : config(probe_config_from(probe_schema().defaults())),
        backend(rp.front_end, sp),
        reader(backend, fit_calibrations(config), rp) {}
  ProbeConfig config;
  SimProbeBackend backend;
  ProbeReader reader;
};

TEST(ProbeReader, ReadsKnownWaterContent) {
  SimProbeParams sp;
  sp.contact_sigma = 0.0;
  Rig rig(sp);
  for (Texture t : kTextures) {
    for (double vwc : {0.06, 0.15, 0.3}) {
      rig.backend.set_truth("c1", {t, vwc, 22.0});
      const ProbeReading r = rig.reader.read("c1", t, 0.04, 1.0);
      EXPECT_EQ(r.quality, ProbeQuality::Ok) << r.reason;
      EXPECT_EQ(r.samples, 50u);
      EXPECT_NEAR(r.vwc, vwc, 0.012) << common::texture_name(t);
      EXPECT_GT(r.raw_std, 0.0);  // noisy
      EXPECT_LT(r.vwc_std, 0.01);
      EXPECT_NEAR(r.resistance_ohm, probe_resistance_ohm(t, vwc, 22.0),
                  0.05 * probe_resistance_ohm(t, vwc, 22.0));
    }
  }
}

TEST(ProbeReader, PadsNotFullyInsertedReadDrierAndAreFlagged) {
  SimProbeParams sp;
  sp.contact_sigma = 0.0;
  ReaderParams rp;
  rp.insertion_model = InsertionModel::kDepth;
  Rig rig(sp, rp);
  rig.backend.set_truth("c1", {Texture::Medium, 0.25, 22.0});
  const ProbeReading full = rig.reader.read("c1", Texture::Medium, 0.03, 1.0);
  const ProbeReading half = rig.reader.read("c1", Texture::Medium, 0.0125, 1.0);
  EXPECT_EQ(full.quality, ProbeQuality::Ok);
  EXPECT_EQ(half.quality, ProbeQuality::NotInserted);
  EXPECT_NE(half.reason.find("inserted"), std::string::npos);
  EXPECT_NEAR(half.resistance_ohm / full.resistance_ohm, 2.0, 0.1);
  EXPECT_LT(half.vwc, full.vwc - 0.05);
  const ProbeReading out = rig.reader.read("c1", Texture::Medium, 0.0, 1.0);
  EXPECT_EQ(out.quality, ProbeQuality::NotInserted);
}

TEST(ProbeReader, ContactModelNeedsOnlyContact) {
  SimProbeParams sp;
  sp.contact_sigma = 0.0;
  Rig rig(sp);  // ReaderParams default: kContact
  rig.backend.set_truth("c1", {Texture::Medium, 0.25, 22.0});
  const ProbeReading shallow = rig.reader.read("c1", Texture::Medium, 0.0008, 1.0);
  EXPECT_EQ(shallow.quality, ProbeQuality::Ok) << shallow.reason;
  EXPECT_NEAR(shallow.vwc, 0.25, 0.012);
  const ProbeReading none = rig.reader.read("c1", Texture::Medium, 0.0, 1.0);
  EXPECT_EQ(none.quality, ProbeQuality::NotInserted);
  EXPECT_NE(none.reason.find("no soil contact"), std::string::npos);
  // Open circuit: the divider reads the top rail, which the VWC reflects.
  EXPECT_GT(none.raw, 4080.0);
}

TEST(ProbeReader, CorrosionDriftsAndIsFlagged) {
  SimProbeParams sp;
  sp.contact_sigma = 0.0;
  sp.drift_per_use = 0.001;
  ReaderParams rp;
  rp.drift_suspect_after_uses = 300;
  Rig rig(sp, rp);
  rig.backend.set_truth("c1", {Texture::Medium, 0.25, 22.0});
  const ProbeReading first = rig.reader.read("c1", Texture::Medium, 0.03, 0.2);
  EXPECT_EQ(first.quality, ProbeQuality::Ok);
  ProbeReading last;
  for (int i = 0; i < 299; ++i) last = rig.reader.read("c1", Texture::Medium, 0.03, 0.2);
  EXPECT_EQ(last.pad_uses, 300u);
  EXPECT_EQ(last.quality, ProbeQuality::DriftSuspected) << last.reason;
  EXPECT_GT(last.resistance_ohm, 1.25 * first.resistance_ohm);  // 1 + 0.001 * 299
  EXPECT_LT(last.vwc, first.vwc - 0.02);
  rig.reader.reset_pads();
  EXPECT_EQ(rig.reader.pad_uses(), 0u);
}

TEST(ProbeReader, DrySoilIsOutOfRangeAndUnknownContainerRejected) {
  Rig rig;
  rig.backend.set_truth("dry", {Texture::Coarse, 0.004, 22.0});
  const ProbeReading dry = rig.reader.read("dry", Texture::Coarse, 0.03, 1.0);
  EXPECT_EQ(dry.quality, ProbeQuality::OutOfRange) << dry.reason;
  const ProbeReading none = rig.reader.read("nope", Texture::Medium, 0.03, 1.0);
  EXPECT_EQ(none.quality, ProbeQuality::Rejected);
  EXPECT_NE(none.reason.find("nope"), std::string::npos);
  EXPECT_STREQ(quality_name(ProbeQuality::DriftSuspected), "drift_suspected");
}

TEST(ProbeReader, ThermistorCompensatesTheSoilsTemperature) {
  SimProbeParams sp;
  sp.contact_sigma = 0.0;
  sp.thermistor_sigma_c = 0.0;
  Rig with(sp);
  sp.thermistor = false;
  Rig without(sp);
  for (Rig* rig : {&with, &without}) {
    rig->backend.set_truth("warm", {Texture::Medium, 0.2, 34.0});
    rig->backend.set_truth("cold", {Texture::Medium, 0.2, 12.0});
  }
  const ProbeReading warm = with.reader.read("warm", Texture::Medium, 0.01, 1.0);
  const ProbeReading cold = with.reader.read("cold", Texture::Medium, 0.01, 1.0);
  ASSERT_EQ(warm.quality, ProbeQuality::Ok) << warm.reason;
  EXPECT_TRUE(warm.temperature_measured);
  EXPECT_DOUBLE_EQ(warm.temperature_c, 34.0);
  EXPECT_DOUBLE_EQ(cold.temperature_c, 12.0);
  EXPECT_NEAR(warm.vwc, 0.2, 0.006);
  EXPECT_NEAR(cold.vwc, 0.2, 0.006);
  // Without the thermistor the reader assumes 22 degC: warm soil conducts better (reads wet),
  // cold soil reads dry, by far more than the thermistor's residual.
  const ProbeReading warm_assumed = without.reader.read("warm", Texture::Medium, 0.01, 1.0);
  const ProbeReading cold_assumed = without.reader.read("cold", Texture::Medium, 0.01, 1.0);
  EXPECT_FALSE(warm_assumed.temperature_measured);
  EXPECT_DOUBLE_EQ(warm_assumed.temperature_c, 22.0);
  EXPECT_GT(warm_assumed.vwc, 0.2 + 0.02);
  EXPECT_LT(cold_assumed.vwc, 0.2 - 0.02);
}

namespace {
/// A probe whose thermistor reads whatever the test says (a broken one: shorted, open, NaN).
class FixedThermistor final : public ProbeBackend {
 public:
  FixedThermistor(ProbeBackend& inner, std::optional<double> t) : inner_(inner), t_(t) {}
  bool begin(const ProbeContext& ctx, std::string& reason) override { return inner_.begin(ctx, reason); }
  int sample_raw() override { return inner_.sample_raw(); }
  std::optional<double> soil_temperature_c() override { return t_; }
  const char* name() const override { return "fixed-thermistor"; }

 private:
  ProbeBackend& inner_;
  std::optional<double> t_;
};
}  // namespace

TEST(ProbeReader, AThermistorOutOfRangeIsNotUsed) {
  SimProbeParams sp;
  sp.contact_sigma = 0.0;
  Rig rig(sp);
  rig.backend.set_truth("c1", {Texture::Medium, 0.2, 22.0});
  for (const std::optional<double> t :
       {std::optional<double>(150.0), std::optional<double>(-40.0),
        std::optional<double>(std::nan("")), std::optional<double>()}) {
    FixedThermistor broken(rig.backend, t);
    ProbeReader reader(broken, fit_calibrations(rig.config), ReaderParams{});
    const ProbeReading r = reader.read("c1", Texture::Medium, 0.01, 0.2);
    EXPECT_EQ(r.quality, ProbeQuality::Ok) << r.reason;
    EXPECT_FALSE(r.temperature_measured);
    EXPECT_DOUBLE_EQ(r.temperature_c, 22.0);
    EXPECT_NEAR(r.vwc, 0.2, 0.006);
  }
  // Switched off in config, a good thermistor is ignored too.
  FixedThermistor good(rig.backend, 30.0);
  ReaderParams off;
  off.use_thermistor = false;
  ProbeReader reader(good, fit_calibrations(rig.config), off);
  EXPECT_FALSE(reader.read("c1", Texture::Medium, 0.01, 0.2).temperature_measured);
}

TEST(ProbeReader, RawReferredToTheCalibrationTemperatureRoundTrips) {
  AdcFrontEnd fe;
  const double r30 = probe_resistance_ohm(Texture::Fine, 0.25, 30.0);
  const double r25 = probe_resistance_ohm(Texture::Fine, 0.25, 25.0);
  EXPECT_NEAR(resistance_at_calibration_temperature(r30, 30.0, 25.0), r25, 1e-9 * r25);
  EXPECT_NEAR(raw_at_calibration_temperature(fe, fe.counts(r30), 30.0, 25.0), fe.counts(r25), 1e-6);
  EXPECT_DOUBLE_EQ(raw_at_calibration_temperature(fe, 1234.0, 25.0, 25.0), 1234.0);
}

TEST(IioAdcBackend, ReadsCountsFromAFileAndRejectsWhenAbsent) {
  const std::string path = ::testing::TempDir() + "/in_voltage0_raw";
  AdcFrontEnd fe;
  const double counts = std::round(fe.counts(probe_resistance_ohm(Texture::Medium, 0.2, 25.0)));
  {
    std::ofstream f(path);
    f << static_cast<int>(counts) << "\n";
  }
  IioAdcBackend adc(path, fe.full_scale());
  ReaderParams rp;
  rp.temperature_c = 25.0;
  ProbeReader reader(adc, fit_calibrations(probe_config_from(probe_schema().defaults())), rp);
  const ProbeReading r = reader.read("any", Texture::Medium, 0.01, 0.1);
  EXPECT_EQ(r.quality, ProbeQuality::Ok) << r.reason;
  EXPECT_DOUBLE_EQ(r.raw, counts);
  EXPECT_NEAR(r.vwc, 0.2, 0.01);
  EXPECT_FALSE(r.temperature_measured);  // no thermistor channel configured
  // The thermistor's IIO channel (milli-degC): the reading is compensated with it.
  const std::string temp_path = ::testing::TempDir() + "/in_temp_input";
  {
    std::ofstream f(temp_path);
    f << "31500\n";
  }
  IioAdcBackend with_temp(path, fe.full_scale(), temp_path);
  ProbeReader reader_t(with_temp, fit_calibrations(probe_config_from(probe_schema().defaults())), rp);
  const ProbeReading rt = reader_t.read("any", Texture::Medium, 0.01, 0.1);
  EXPECT_TRUE(rt.temperature_measured);
  EXPECT_DOUBLE_EQ(rt.temperature_c, 31.5);
  // The same counts in warmer soil (which conducts better) mean drier soil.
  EXPECT_LT(rt.vwc, r.vwc - 0.005);
  IioAdcBackend missing_temp(path, fe.full_scale(), "/nonexistent/in_temp_input");
  ProbeReader reader_m(missing_temp, fit_calibrations(probe_config_from(probe_schema().defaults())), rp);
  EXPECT_FALSE(reader_m.read("any", Texture::Medium, 0.01, 0.1).temperature_measured);
  IioAdcBackend missing("/nonexistent/in_voltage0_raw", 4095);
  ProbeReader r2(missing, fit_calibrations(probe_config_from(probe_schema().defaults())), rp);
  const ProbeReading bad = r2.read("any", Texture::Medium, 0.01, 0.1);
  EXPECT_EQ(bad.quality, ProbeQuality::Rejected);
  EXPECT_NE(bad.reason.find("/nonexistent"), std::string::npos);
}

// The section file documents the defaults; the one key it sets otherwise is
// calibration_file (the shipped fitted models, laid over the section when it is loaded as a
// file): here the section is read as it is written.
TEST(ProbeConfig, SectionFileEqualsSchemaDefaults) {
  std::ifstream in(IWM_PROBE_SECTION);
  std::stringstream text;
  text << in.rdbuf();
  const auto file = probe_schema().load_string(text.str(), IWM_PROBE_SECTION);
  EXPECT_EQ(file.get_string("calibration_file"), "calibration.yaml");
  const auto def = probe_schema().defaults();
  const ProbeConfig a = probe_config_from(file), b = probe_config_from(def);
  ASSERT_TRUE(file.is_set("calibration"));
  ASSERT_EQ(a.calibration_points.size(), 4u);
  ASSERT_EQ(b.calibration_points.size(), 4u);
  for (const auto& [t, pts] : b.calibration_points) {
    ASSERT_EQ(a.calibration_points.at(t).size(), pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
      EXPECT_DOUBLE_EQ(a.calibration_points.at(t)[i].raw, pts[i].raw);
      EXPECT_DOUBLE_EQ(a.calibration_points.at(t)[i].vwc, pts[i].vwc);
    }
  }
  for (const auto& spec : probe_schema().specs()) {
    if (spec.type == common::ParamType::Double) {
      EXPECT_DOUBLE_EQ(file.get_double(spec.key), def.get_double(spec.key)) << spec.key;
    } else if (spec.type == common::ParamType::Int) {
      EXPECT_EQ(file.get_int(spec.key), def.get_int(spec.key)) << spec.key;
    } else if (spec.type == common::ParamType::DoubleList) {
      EXPECT_EQ(file.get_double_list(spec.key), def.get_double_list(spec.key)) << spec.key;
    } else if (spec.type == common::ParamType::String && spec.key != "calibration_file") {
      EXPECT_EQ(file.get_string(spec.key), def.get_string(spec.key)) << spec.key;
    } else if (spec.type == common::ParamType::Bool) {
      EXPECT_EQ(file.get_bool(spec.key), def.get_bool(spec.key)) << spec.key;
    }
  }
  EXPECT_NO_THROW(fit_calibrations(a));
  // Loaded as a file, the shipped calibration replaces the built-in points and still fits.
  const ProbeConfig shipped = probe_config_from(probe_schema().load_file(IWM_PROBE_SECTION));
  EXPECT_NE(shipped.calibration_points.at(Texture::Medium).size(), 0u);
  EXPECT_NE(shipped.calibration_points.at(Texture::Medium).front().raw,
            b.calibration_points.at(Texture::Medium).front().raw);
  EXPECT_NO_THROW(fit_calibrations(shipped));
}

TEST(ProbeConfig, BadCalibrationNamesTheKey) {
  const auto p =
      probe_schema().load_string("probe:\n  calibration:\n    medium: [[1000, 0.2], [500, 1.5]]\n");
  try {
    probe_config_from(p);
    FAIL() << "expected ConfigError";
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("calibration.medium[1]"), std::string::npos) << e.what();
  }
  const auto q =
      probe_schema().load_string("probe:\n  calibration:\n    loam: [[1, 0.2], [2, 0.1]]\n");
  EXPECT_THROW(probe_config_from(q), common::ConfigError);
  // One texture given: the others keep their built-in points. Rising VWC with R is refused.
  const auto one =
      probe_schema().load_string("probe:\n  calibration:\n    medium: [[1000, 0.2], [500, 0.3]]\n");
  EXPECT_NO_THROW(fit_calibrations(probe_config_from(one)));
  const auto rising =
      probe_schema().load_string("probe:\n  calibration:\n    medium: [[1000, 0.2], [500, 0.1]]\n");
  EXPECT_THROW(fit_calibrations(probe_config_from(rising)), common::ConfigError);
  EXPECT_THROW(
      probe_config_from(probe_schema().load_string("probe:\n  calibration:\n    fine: 3\n")),
      common::ConfigError);
  EXPECT_THROW(probe_schema().load_string("probe:\n  adc:\n    bits: 40\n"), common::ConfigError);
}

}  // namespace
}  // namespace iwm::probe
