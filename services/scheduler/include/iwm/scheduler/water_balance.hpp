#pragma once
// The scheduler's belief of each container's root-zone water: the FAO-56 depletion balance
// (Allen et al. 1998, ch. 8) driven by the reference evapotranspiration of the weather config
// and the crop coefficient of the growth stage, corrected at each visit by the assessment with
// a scalar Kalman filter on the depletion D_r (mm). Pure: no DDS.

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

struct WaterBalanceParams {
  double eto_mm_per_day = 4.0;        ///< the weather forecast the scheduler plans with
  double process_noise_mm2_per_day = 3.0;  ///< growth of the depletion variance per day
  double initial_sigma_mm = 5.0;
  CropCurve crop;
  /// The forecast's own bias: each container's ET is scaled by a factor learned from the
  /// measured depletion visit after visit (a configured ET0 or Kc that the greenhouse does not
  /// follow). Prior 1-sigma of the factor about 1, and its random-walk growth per day.
  bool learn_et_scale = true;
  double et_scale_sigma = 0.1;
  double et_scale_drift_per_day = 0.0004;  ///< variance per day (0.02 per day in sigma^2 terms)
  double min_et_for_learning_mm = 1.0;     ///< less ET since the last visit teaches nothing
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
  const EtoSource* eto_ = nullptr;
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
