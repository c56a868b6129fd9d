#pragma once
// The command-line subcommands of iwm_probe, as functions (the executable only parses flags):
//   iwm_probe assess --vwc V --texture T [--compliance C] [--lightness L] [--json]
//   iwm_probe calibrate --texture T (--samples FILE | --synthesize N) [--seed S]
//   iwm_probe read --texture T [--depth M] [--window S] [--count N] [--json]
// Each returns the process exit code and writes results to `out`, problems to `err`.

#include <optional>
#include <ostream>
#include <string>

#include "iwm/common/config.hpp"
#include "iwm/probe/assessment.hpp"
#include "iwm/probe/probe.hpp"

namespace iwm::probe {

struct AssessArgs {
  double vwc = 0.0;                  ///< m3/m3
  std::string texture;               ///< NRCS group name
  std::optional<double> compliance;  ///< m/N
  std::optional<double> lightness;   ///< CIELAB L*
  std::optional<double> reference_lightness;
  std::optional<double> field_capacity;  ///< default: typical for the texture
  std::optional<double> wilting_point;
  std::optional<double> prior_pct;
  std::optional<double> prior_sigma_pct;
  std::string probe_quality = "ok";
  std::string feel_status = "ok";
  bool json = false;
};

/// Validates (naming the input on error, exit 2), assesses and prints. Exit 0 on success.
int assess_command(const AssessArgs& args, const AssessmentParams& params, std::ostream& out,
                   std::ostream& err);

/// The assessment as one JSON object (available_water_pct, band, band_description, confidence,
/// sigma_pct, valid, note, modalities[]).
std::string assessment_json(const Assessment& a, int indent = -1);

struct CalibrateArgs {
  std::string texture;
  std::string samples_file;  ///< "raw,vwc" lines
  int synthesize = 0;        ///< > 0: make this many simulated lab samples instead
  unsigned seed = 7;
  double vwc_lo = 0.03;  ///< range of the synthesized samples, m3/m3
  double vwc_hi = 0.50;
};

/// Fits the calibration curve and prints the YAML to paste into the config (stdout) and the fit
/// diagnostics (err). Exit 2 on bad input.
int calibrate_command(const CalibrateArgs& args, const ProbeConfig& config, std::ostream& out,
                      std::ostream& err);

struct ReadArgs {
  std::string texture = "medium";  ///< calibration to read with
  double depth_m = 0.05;           ///< insertion depth the reading assumes, m
  double window_s = 1.0;
  int count = 1;
  bool json = false;
};

/// Reads `count` times from the configured device backend (iio, serial) without DDS: the
/// bench check of a probe on its port. One line per reading (JSON with --json), then the
/// serial link's counters. Exit 0 when every reading is ok, 1 when one is not, 2 on bad input,
/// 3 when the backend cannot start (the reason on `err`).
int read_command(const ReadArgs& args, const ProbeConfig& config, std::ostream& out,
                 std::ostream& err);

}  // namespace iwm::probe
