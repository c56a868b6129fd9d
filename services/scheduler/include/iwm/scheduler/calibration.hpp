#pragma once
// Calibration of the feel-and-appearance models from the greenhouse's own visits: what the
// graph measured (the probe's raw counts, the arm's compliance, the soil's L* and the white
// patch, as stored by the scheduler) against reference water contents (gravimetric samples on
// a real greenhouse; the simulated world's truth in simulation), fitted per texture in the
// forms the assessment inverts. `iwm_scheduler calibrate` runs it and writes a YAML file the
// probe and the scheduler load (`calibration_file`). docs/calibration.md walks through it.
// Pure: no DDS.

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "iwm/common/greenhouse.hpp"
#include "iwm/probe/assessment.hpp"
#include "iwm/probe/history.hpp"
#include "iwm/probe/probe.hpp"
#include "iwm/scheduler/store.hpp"

namespace iwm::scheduler {

/// One reference sample: the container's volumetric water content at a time.
struct ReferenceSample {
  std::string container_id;
  double time_s = 0.0;  ///< the scheduler's clock (sim time in simulation), s
  double vwc = 0.0;     ///< m3/m3
};

/// Reads "container_id,time_s,vwc" lines (a header line, blank lines and '#' comments are
/// skipped). Throws std::runtime_error naming the file and line of a malformed or implausible
/// row (VWC outside 0..0.7, time not finite).
std::vector<ReferenceSample> read_references(const std::string& path);

/// What one visit measured, with the reference that belongs to it.
struct CalibrationVisit {
  std::string visit_id;
  std::string container_id;
  common::Texture texture = common::Texture::Medium;
  double field_capacity = 0.3, wilting_point = 0.15;
  double time_s = 0.0;
  double reference_vwc = 0.0;
  std::optional<double> probe_raw;          ///< mean counts of an "ok" reading
  /// The soil temperature the probe's thermistor measured with it, degC (none: the reading
  /// was compensated with the configured temperature).
  std::optional<double> probe_temperature_c;
  std::optional<double> soil_compliance;    ///< m/N of an "ok" sample (soil + robot)
  std::optional<double> lightness;          ///< L* of the soil region
  double reference_lightness = 0.0;         ///< L* of the white patch (0: none)
  /// Available water fraction of the reference: (theta - WP) / (FC - WP).
  double reference_fraction() const;
};

/// Pairs the store's assessed visits with the nearest reference of the same container within
/// `max_gap_s`; visits of containers not in the greenhouse or without a reference are skipped.
std::vector<CalibrationVisit> gather_visits(const Store& store, const common::Greenhouse& gh,
                                            const std::vector<ReferenceSample>& refs,
                                            double max_gap_s);

/// Residuals of one modality of one texture after the fit, in pp of available water.
struct FitResiduals {
  int n = 0;
  double rmse_pct = 0.0;
  double bias_pct = 0.0;
  double container_sigma_pct = 0.0;  ///< between-container sigma of the residuals (persistent)
};

struct TextureFit {
  common::Texture texture = common::Texture::Medium;
  std::vector<probe::CalibrationPoint> probe_points;  ///< binned (raw, reference VWC)
  FitResiduals probe, feel, appearance;
  bool probe_fitted = false, feel_fitted = false, appearance_fitted = false;
  probe::TextureModel model{};  ///< the assessment's coefficients (the current ones where unfitted)
};

struct CalibrationResult {
  int visits = 0;
  std::vector<TextureFit> textures;  ///< the textures with visits, in Texture order
  double probe_sigma_vwc = 0.0, probe_sigma_rel = 0.0;
  bool probe_sigma_fitted = false;
  probe::AssessmentParams assessment;  ///< the current parameters with the fitted ones in
  probe::HistoryParams history;
  double calibration_temperature_c = 22.0;  ///< readings referred to the soil as it was
};

struct CalibrationOptions {
  int min_points = 6;              ///< fewer visits of a texture and modality: keep the current
  int probe_bins = 16;             ///< the probe's points are medians of this many bins
  double max_gap_s = 3600.0;       ///< reference to visit
};

/// Fits what the visits support; keeps `current` elsewhere. `reader` is the probe's front end
/// and temperature assumption (the calibration points are referred to its assumed soil
/// temperature, which becomes the calibration temperature).
CalibrationResult fit_calibration(const std::vector<CalibrationVisit>& visits,
                                  const probe::AssessmentParams& current,
                                  const probe::HistoryParams& current_history,
                                  const probe::ReaderParams& reader,
                                  const CalibrationOptions& options = {});

/// The calibration file: `probe:` (calibration points, the calibration temperature, the
/// assessment models) and `scheduler:` (the assessment models and the history's sigmas).
/// `provenance` goes into the header comment.
std::string calibration_yaml(const CalibrationResult& r, const std::string& provenance);

/// A table of the fit's residuals for people.
std::string calibration_report(const CalibrationResult& r);

/// One database with the reference samples of its visits.
struct CalibrationRun {
  std::string database;
  std::string references;
};

/// `iwm_scheduler calibrate`: reads the references and the databases (visits of several runs
/// or greenhouses of the same layout are pooled; their containers are kept apart), fits with
/// the current models of `scheduler_params` and the probe section of `config_file` as the
/// starting point, prints the residuals to stderr and writes the file (`out`, or stdout when
/// empty). Returns the exit code (2: nothing to fit, with the reason on stderr).
int run_calibrate(const std::string& config_file, const std::vector<CalibrationRun>& runs,
                  const common::Greenhouse& gh, const common::Params& scheduler_params,
                  const std::string& out, const CalibrationOptions& options);

}  // namespace iwm::scheduler
