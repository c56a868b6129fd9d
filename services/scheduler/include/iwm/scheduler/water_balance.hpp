#pragma once
// The scheduler's belief of each container's root-zone water: the FAO-56 depletion balance
// (Allen et al. 1998, ch. 8) driven by the reference evapotranspiration of the weather config
// and the crop coefficient of the growth stage, corrected at each visit by the assessment with
// a scalar Kalman filter on the depletion D_r (mm). Pure: no DDS.

#include <optional>
#include <string>

#include "iwm/common/greenhouse.hpp"
#include "iwm/scheduler/climate_record.hpp"

namespace iwm::scheduler {

/// FAO-56 single crop coefficient curve (Table 12 / Fig. 25 shape): Kc_ini over the initial
/// stage, linear to Kc_mid over development, Kc_mid over mid-season, linear to Kc_end.
struct CropCurve {
  double kc_ini = 0.6;   ///< sweet pepper, FAO-56 Table 12
  double kc_mid = 1.05;
  double kc_end = 0.9;
  double l_ini = 25;     ///< stage lengths, days (FAO-56 Table 11, peppers)
  double l_dev = 35;
  double l_mid = 40;
  double l_late = 20;
  /// Kc on `day_after_planting`.
  double kc(double day_after_planting) const;
};

/// The crop coefficient from the canopy the cameras measured at a visit, instead of the
/// calendar: FAO-56 chapter 9 (Eq. 98) with Allen & Pereira (2009)'s density coefficient,
///   K_d = min(1, M_L f_c, f_c^(1/(1+h))),   Kc = kc_min + K_d (kc_full - kc_min),
/// f_c the share of the pot's top disk under the plant, h its height (m). Applied here to the
/// single Kc (kc_min: the wet substrate's evaporation with no canopy; the ET scale learns what
/// the greenhouse does otherwise). Allen R.G., Pereira L.S. (2009), Estimating crop
/// coefficients from fraction of ground cover and height, Irrig. Sci. 28:17-34.
struct CoverKcParams {
  bool enabled = true;        ///< false: the calendar alone
  double kc_min = 0.30;       ///< bare wet substrate
  double kc_full = 1.05;      ///< FAO-56 Table 12 Kc_mid, sweet pepper: a full canopy
  double ml = 1.5;            ///< M_L, the canopy's effect per unit cover (1.5-2.0)
  double max_age_days = 10.0; ///< a measurement older than this: the calendar again
};
/// Kc of a canopy covering `cover_frac` of the pot, `height_m` tall.
double cover_crop_coefficient(const CoverKcParams& p, double cover_frac, double height_m);

/// A canopy measured at a visit and the Kc it gave.
struct MeasuredCanopy {
  double cover_frac = 0.0;
  double height_m = 0.0;
  double kc = 0.0;
  double time_s = 0.0;
  std::string request_id;
};

struct WaterBalanceParams {
  double eto_mm_per_day = 4.0;        ///< the weather forecast the scheduler plans with
  double process_noise_mm2_per_day = 3.0;  ///< growth of the depletion variance per day
  double initial_sigma_mm = 5.0;
  CropCurve crop;
  CoverKcParams cover;
  /// The forecast's own bias: each container's ET is scaled by a factor learned from the
  /// measured depletion visit after visit (a configured ET0 or Kc that the greenhouse does not
  /// follow). Prior 1-sigma of the factor about 1, and its random-walk growth per day.
  bool learn_et_scale = true;
  double et_scale_sigma = 0.1;
  double et_scale_drift_per_day = 0.0004;  ///< variance per day (0.02 per day in sigma^2 terms)
  double min_et_for_learning_mm = 1.0;     ///< less ET since the last visit teaches nothing
};

/// Learning the water balance's process noise q (mm^2/day) from the visits, pooled over the
/// greenhouse (`scheduler.process_noise.*`). The configured q is a prior guess; what the
/// forecast really misses by between visits depends on the climate station, the learned ET
/// scales and the pots. Too wide a q makes every belief too uncertain too soon: the planner
/// visits and refills long before a container needs it.
struct ProcessNoiseParams {
  bool learn = true;
  int min_visits = 30;        ///< pooled revisits before the learned q is used
  int window = 500;           ///< revisits the estimate is exponentially weighted over
  double floor_mm2_per_day = 0.05;
  double ceiling_mm2_per_day = 30.0;
  /// A container's own revisits before its own estimate counts: it then uses the larger of
  /// the greenhouse's and its own (a pot whose forecast misses by more than the rest's).
  int container_min_visits = 8;
};

/// q from one sample per revisit: y, what the prior's error variance really was (estimated
/// by the scheduler from the innovations' cross products, which do not trust the filter's
/// own variance) less everything the filter claimed for it but the process noise since the
/// last visit, in mm^2, against the `days` since that visit: E[y] = q days. A weighted
/// regression through the origin, exponentially forgotten; used as q-hat + 1 standard error
/// (the forecast errs wide while it learns), within [floor, ceiling].
class ProcessNoiseLearner {
 public:
  ProcessNoiseLearner() = default;
  ProcessNoiseLearner(ProcessNoiseParams p, double prior_mm2_per_day)
      : params_(p), prior_(prior_mm2_per_day) {}
  /// One revisit (finite, days > 0, weight > 0; anything else is ignored: returns false).
  bool add(double days, double y_mm2, double weight);
  /// Revisits learned from (exponentially weighted count).
  double visits() const { return n_; }
  int samples() const { return samples_; }
  /// The regression's q (mm^2/day) and its standard error; NaN before two samples.
  double estimate() const;
  double standard_error() const;
  /// What the water balance should use: the prior until min_visits, then the estimate plus
  /// one standard error, clamped to [floor, ceiling].
  double value() const;
  /// Persisted form (the store's meta table); from_json throws on a malformed string.
  std::string to_json() const;
  void from_json(const std::string& s);

 private:
  ProcessNoiseParams params_;
  double prior_ = 3.0;
  double sw_tt_ = 0.0, sw_ty_ = 0.0, sw_yy_ = 0.0, n_ = 0.0;
  int samples_ = 0;
};

/// The learned ET scale of one container.
struct EtScale {
  double scale = 1.0;
  double variance = 0.01;  ///< of the scale (WaterBalance sets et_scale_sigma squared)
  int updates = 0;
  double time_s = 0.0;
};

/// Belief of one container.
struct WaterState {
  double depletion_mm = 0.0;   ///< D_r, 0 = field capacity
  double variance_mm2 = 25.0;  ///< of D_r
  double time_s = 0.0;         ///< simulated time of the belief
};

class WaterBalance {
 public:
  WaterBalance(const common::ContainerSpec& spec, WaterBalanceParams params, WaterState initial);

  /// Crop evapotranspiration rate at `time_s` (Kc ET0 Ks), mm/day. Ks < 1 once D_r > RAW.
  /// With the configured ET0 (the mean rate; with a climate record, predict() integrates it).
  double etc_mm_per_day(double time_s) const;
  /// The reference ET the balance integrates: the climate record's (measured, forecast) when
  /// set, else the configured eto_mm_per_day spread evenly over the day. Not owned; must
  /// outlive the balance (the Scheduler owns both).
  void set_eto_source(const EtoSource* source) { eto_ = source; }
  /// The process noise from now on (ProcessNoiseLearner::value()), mm^2/day.
  void set_process_noise(double mm2_per_day) { params_.process_noise_mm2_per_day = mm2_per_day; }
  double process_noise() const { return params_.process_noise_mm2_per_day; }
  /// Advances the belief to `time_s` (no-op for earlier times).
  void predict(double time_s);
  /// Replaces the belief by a posterior computed elsewhere (the assessment fuses this belief as
  /// its prior with the visit's measurements): available water % and its 1-sigma.
  void set_estimate(double available_water_pct, double sigma_pct);
  /// Learns the ET scale from a measurement-only estimate of the depletion now (call after
  /// predict() to now, before set_estimate()): the water lost since the last estimate against
  /// the ET the model integrated since, as a scalar Kalman step on the scale. Returns false
  /// (nothing learned) when disabled, too little ET has passed, or the measurement sits at a
  /// bound of the available water (clipped: no information on the scale).
  bool learn_et_scale(double measured_available_water_pct, double measured_sigma_pct);
  const EtScale& et_scale() const { return et_; }
  /// The canopy measured now: its Kc replaces the calendar's from its time on (for
  /// CoverKcParams::max_age_days). Ignored when disabled or when the values are not finite,
  /// the cover outside [0, 1] or the height outside [0, 2] m; returns whether it was taken.
  bool set_canopy(double cover_frac, double height_m, double time_s,
                  const std::string& request_id = "");
  const std::optional<MeasuredCanopy>& canopy() const { return canopy_; }
  /// The Kc the balance uses at `time_s`: the measured canopy's, else the calendar's.
  double kc_at(double time_s) const;
  /// Which one kc_at uses at `time_s`: "canopy" or "calendar".
  const char* kc_source(double time_s) const;
  void set_et_scale(const EtScale& e) { et_ = e; }
  /// Water applied: the depletion becomes max(0, D - mm) (the rest drains), as the mean and
  /// variance of that clipped Gaussian. Returns the mm that went into storage.
  double irrigate_mm(double mm);
  /// The depletion and its variance as the container's joint filter has them (after an
  /// irrigation the filter clipped with its own, wider doubt).
  void set_water(double depletion_mm, double variance_mm2);

  /// Litres that bring the container back to field capacity, erring low by `k_sigma` standard
  /// deviations (negative: past it, the excess drains). 0 when nothing is needed.
  double refill_litres(double k_sigma = 0.5) const;
  /// Simulated time at which D_r + k_sigma*sigma reaches RAW (now if already there).
  double time_reaching_raw_s(double k_sigma) const;

  const WaterState& state() const { return state_; }
  double sigma_mm() const;
  double available_water_pct() const;
  const common::ContainerSpec& spec() const { return spec_; }

 private:
  common::ContainerSpec spec_;
  WaterBalanceParams params_;
  WaterState state_;
  EtScale et_;
  std::optional<MeasuredCanopy> canopy_;
  const EtoSource* eto_ = nullptr;
  /// Whether the measured canopy gives the Kc at time_s.
  bool canopy_holds(double time_s) const;
  /// Kc Ks x scale at time_s and the current depletion.
  double crop_factor(double time_s) const;
  /// Kc Ks ET0 x scale between t0 and t1 at the current depletion, mm.
  double etc_between(double t0_s, double t1_s) const;
  // Since the last estimate: its depletion (lowered by irrigation) and variance, and the ET
  // the model integrated at scale 1 (all mm).
  double anchor_depletion_mm_ = 0.0;
  double anchor_variance_mm2_ = -1.0;  ///< < 0: no estimate yet
  double et_since_mm_ = 0.0;
};

}  // namespace iwm::scheduler
