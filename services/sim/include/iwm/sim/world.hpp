#pragma once
// The simulated greenhouse world: per container the true root-zone water balance (FAO-56
// single crop coefficient, water stress Ks, drainage above field capacity), the soil surface
// that settles over the season, soil stiffness from moisture, optional stones, and whether the
// container stands at the workstation. Pure: no DDS. Seeded and reproducible: the same
// greenhouse, parameters and seed give the same trajectory for any sequence of step sizes
// (weather is drawn per day, ET0 is integrated analytically over the diurnal half-sine).
//
// Time: simulated seconds since the season epoch (day 0, 00:00). Water depths in mm over the
// pot's soil area (ContainerSpec::soil_area_m2), volumes in litres (1 mm over 1 m2 = 1 L).

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "iwm/common/clock.hpp"
#include "iwm/common/greenhouse.hpp"
#include "iwm/sim/climate.hpp"
#include "iwm/sim/soil_physics.hpp"

namespace iwm::sim {

/// FAO-56 single crop coefficient curve (Table 11/12; defaults: sweet pepper).
struct CropParams {
  double kc_ini = 0.60;
  double kc_mid = 1.05;
  double kc_end = 0.90;
  /// Stage lengths L_ini, L_dev, L_mid, L_late, days.
  double stage_days[4] = {25.0, 35.0, 40.0, 20.0};
};

/// The plant of each container grows: its one-sided leaf area follows a logistic curve of the
/// crop's age, scaled by the plant's own vigour (a lognormal draw per container), and its
/// height the square root of the leaf area's share of the maximum. The crop's ET follows from
/// the leaf area, not from the calendar: transpiration in proportion to the light the canopy
/// intercepts (Beer's law over the leaf area index of the pot, Ritchie 1972's partition) plus
/// the evaporation of the substrate the canopy leaves lit:
///   Kc = kc_full (1 - exp(-k LAI)) + kc_soil exp(-k LAI),  LAI = leaf area / soil area.
/// The world's own physics: the scheduler knows neither this curve nor these numbers; it
/// measures the canopy (docs/multiview.md, "The canopy and the crop coefficient").
struct PlantGrowthParams {
  bool enabled = true;  ///< false: the FAO-56 calendar (CropParams) drives the ET, no growth
  double leaf_area_max_m2 = 0.05;     ///< of a plant of vigour 1, one-sided
  double half_growth_age_days = 35.0;  ///< age at half the maximum leaf area
  double growth_days = 8.0;            ///< the logistic's time constant
  double vigour_sigma = 0.25;          ///< lognormal sigma of the per-container vigour
  double height_max_m = 0.26;          ///< stem above the soil at the maximum leaf area
  double kc_full = 1.10;               ///< a canopy that intercepts all the light
  double kc_soil = 0.35;               ///< the exposed wet substrate alone
  double extinction = 0.7;             ///< Beer's law coefficient of the leaf area
};

/// One-sided leaf area of a plant of `vigour` at `age_days`, m2 (0 before planting).
double leaf_area_m2(const PlantGrowthParams& p, double age_days, double vigour);
/// Stem height above the soil of a plant with `leaf_area`, m.
double plant_height_m(const PlantGrowthParams& p, double leaf_area, double vigour);
/// The world's crop coefficient of a canopy of leaf area index `lai`.
double canopy_crop_coefficient(const PlantGrowthParams& p, double lai);

struct WorldParams {
  // weather
  double eto_mm_per_day = 4.0;  ///< mean daily reference evapotranspiration ET0, mm/day
  double eto_variation = 0.15;  ///< relative 1-sigma of the day-to-day ET0 (0: constant)
  double sunrise_h = 6.0;       ///< ET0 follows a half-sine between sunrise and sunset
  double sunset_h = 20.0;
  double start_time_s = 0.0;  ///< simulated time at construction, s since day 0 00:00
  /// The greenhouse's climate; when enabled (the default) the world evaporates with the
  /// Penman-Monteith ETo of it and the weather fields above are unused.
  ClimateParams climate;
  CropParams crop;
  PlantGrowthParams plant;
  /// Each container's crop transpires its own share of Kc ETo (plant size, leaf area): a
  /// lognormal factor per container with this sigma (the scheduler's ET scale learns it).
  double et_factor_sigma = 0.08;
  // soil
  double initial_depletion_raw_min = 0.2;  ///< initial D_r drawn in [min, max] x RAW
  double initial_depletion_raw_max = 0.8;
  double initial_freeboard_m = 0.02;       ///< pot rim above the initial soil surface, m
  double surface_jitter_m = 0.003;         ///< +- uniform jitter of the initial surface height, m
  double settle_per_irrigation_m = 0.001;  ///< settling per irrigation, m (before the bound)
  double settle_per_day_m = 0.0005;        ///< settling per day, m (before the bound)
  double max_settling_m = 0.02;            ///< settling approaches this bound exponentially, m
  /// The soil's optics, mechanics and electrics (soil_physics.hpp): the world's own physics.
  PhysicsParams physics;
  /// Stones: container id -> depth below the surface, m.
  std::map<std::string, double> stones;
  double stone_probability = 0.0;  ///< other containers get a stone with this chance
  double stone_depth_min_m = 0.03;
  double stone_depth_max_m = 0.08;
  double max_substep_s = 300.0;  ///< Ks is re-evaluated at least this often, s
};

/// FAO-56 crop coefficient for a crop age in days (piecewise linear over the four stages;
/// Kc_ini before planting, Kc_end after the season).
double crop_coefficient(const CropParams& crop, double age_days);

/// FAO-56 Eq. 84 water stress coefficient: 1 while D_r <= RAW, then linear to 0 at TAW.
double water_stress_coefficient(double depletion_mm, double taw_mm, double raw_mm);

/// Everything the simulated camera, arm and probe read about one container (the SimTruth
/// topic), plus the balance terms.
struct ContainerTruth {
  std::string container_id;
  std::string texture;          ///< common::texture_name
  double vwc = 0.0;             ///< root-zone volumetric water content, m3/m3
  double field_capacity = 0.0;  ///< m3/m3
  double wilting_point = 0.0;   ///< m3/m3
  double depletion_mm = 0.0;    ///< root-zone depletion D_r, mm
  double taw_mm = 0.0;
  double raw_mm = 0.0;
  double available_water_pct = 0.0;  ///< 100 (1 - D_r / TAW)
  double kc = 0.0;                   ///< crop coefficient now
  double leaf_area_m2 = 0.0;         ///< the plant's one-sided leaf area now (0: no growth model)
  double leaf_area_index = 0.0;      ///< over the pot's soil area
  double plant_height_m = 0.0;       ///< stem above the soil (0: no growth model)
  /// This container's own ET against Kc ET0 (its plant, its exposure): ETc = Kc factor ET0 Ks.
  double et_factor = 1.0;
  double ks = 1.0;                   ///< water stress coefficient now
  /// Contact stiffness the probe tip meets on this visit (soil only, not the robot), N/m.
  double soil_stiffness_n_per_m = 0.0;
  /// Linear sRGB reflectance of the soil surface now (0..1 per channel).
  std::array<double, 3> soil_reflectance{0.0, 0.0, 0.0};
  /// Illuminance at the workstation on this visit, relative (white reflector x gain = signal).
  double light_gain = 1.0;
  double soil_temperature_c = 22.0;
  /// Resistance between clean, fully inserted probe pads now, ohm.
  double probe_resistance_ohm = 0.0;
  SoilProperties soil;  ///< the container's persistent soil properties
  int arrivals = 0;     ///< times the container arrived at the workstation (visit draws)
  double soil_surface_height_m = 0.0;  ///< above the pot bottom, m
  double pot_height_m = 0.0;
  double pot_top_diameter_m = 0.0;
  double pot_bottom_diameter_m = 0.0;
  double stone_depth_m = 0.0;  ///< below the surface; <= 0: no stone
  bool at_workstation = false;
  std::uint32_t seed = 0;     ///< per-container scene seed (plant shape, soil relief)
  double applied_l = 0.0;     ///< irrigation applied so far, litres
  double drained_l = 0.0;     ///< drained so far, litres
  double et_actual_mm = 0.0;  ///< Ks Kc ET0 integrated so far, mm
  double stress_days = 0.0;   ///< time with D_r > RAW so far, days
  int irrigations = 0;
};

struct IrrigationResult {
  double applied_l = 0.0;  ///< what reached the pot (all of the request)
  double drained_l = 0.0;  ///< the part beyond field capacity that drained
  double depletion_before_mm = 0.0;
  double depletion_after_mm = 0.0;
};

struct WorldTotals {
  double water_applied_l = 0.0;
  double drained_l = 0.0;
  /// Container-days with D_r > RAW, integrated over time (a container 6 h above RAW adds 0.25).
  double stress_days = 0.0;
  /// Container-calendar-days with D_r > RAW at any moment of that day.
  int stress_day_count = 0;
  double et_actual_l = 0.0;
  double et_potential_l = 0.0;  ///< Kc ET0 (no stress), litres
  int irrigations = 0;
  double sim_days = 0.0;  ///< simulated time since construction, days
};

/// The world. Not thread-safe: the DDS adapter serialises access.
class World {
 public:
  /// \param gh the containers (their ContainerSpec is the starting truth) and layout
  /// \param params weather, crop and soil parameters (throws std::invalid_argument if invalid)
  /// \param seed drives weather, initial depletion, surface jitter, stones and scene seeds
  World(const common::Greenhouse& gh, WorldParams params, std::uint64_t seed);

  /// Advances by dt_s simulated seconds (>= 0, finite; throws std::invalid_argument).
  void step(double dt_s);
  /// Advances to simulated time t_s (no-op when t_s <= now_s()).
  void advance_to(double t_s);

  /// Adds `litres` of water to container `id` now. Throws std::out_of_range for an unknown id
  /// and std::invalid_argument for a negative or non-finite volume.
  IrrigationResult apply_irrigation(const std::string& id, double litres);
  /// Throws std::out_of_range for an unknown id.
  void set_at_workstation(const std::string& id, bool at_workstation);

  bool has(const std::string& id) const;
  /// Throws std::out_of_range for an unknown id.
  ContainerTruth truth(const std::string& id) const;
  std::vector<ContainerTruth> truths() const;
  /// The lowest available water of all containers now, % (truths()' minimum of
  /// available_water_pct, without the sensors' physics); 100 with no containers.
  double min_available_water_pct() const;
  /// Container ids in greenhouse order.
  const std::vector<std::string>& containers() const { return ids_; }
  const common::Greenhouse& greenhouse() const { return gh_; }
  const WorldParams& params() const { return params_; }

  /// Simulated time, s since day 0 00:00, and the same in ns (SimClock).
  double now_s() const { return now_s_; }
  common::TimeNs now() const { return common::from_seconds(now_s_); }
  /// Fractional day of the season (now_s / 86400).
  double day() const { return now_s_ / 86400.0; }

  /// ET0 of season day `day_index`, mm/day (the climate's, or the configured weather's).
  double eto_of_day(long day_index) const;
  /// Reference evapotranspiration between two times, mm: the climate's Penman-Monteith, or
  /// without a climate the configured daily ET0 over its diurnal half-sine (exact).
  double eto_between(double t0_s, double t1_s) const;
  const Climate& climate() const { return climate_; }

  WorldTotals totals() const;

 private:
  struct State {
    std::size_t spec_index = 0;  ///< into gh_.containers
    double depletion_mm = 0.0;
    double surface0_m = 0.0;
    double settling_m = 0.0;
    double stone_depth_m = 0.0;
    bool at_workstation = false;
    std::uint32_t seed = 0;
    std::uint64_t key = 0;  ///< per-container random key (visit draws)
    double et_factor = 1.0;  ///< this crop's share of Kc ETo
    double vigour = 1.0;     ///< its plant's leaf area against PlantGrowthParams'
    SoilProperties soil;
    int arrivals = 0;
    double applied_l = 0.0;
    double drained_l = 0.0;
    double et_actual_mm = 0.0;
    double et_potential_mm = 0.0;
    double stress_days = 0.0;
    long last_stress_day = -1;
    int stress_day_count = 0;
    int irrigations = 0;
  };
  const common::ContainerSpec& spec_of(const State& s) const {
    return gh_.containers[s.spec_index];
  }
  void substep(double t0, double t1);
  void settle(State& s, double amount_m);
  State& state(const std::string& id);
  const State& state(const std::string& id) const;
  ContainerTruth make_truth(const State& s) const;
  /// Kc of the container's crop at `day` (of the season): its canopy's, or the calendar's.
  double kc_of(const State& s, double day) const;

  common::Greenhouse gh_;
  WorldParams params_;
  std::uint64_t seed_;
  Climate climate_;
  double start_s_;
  double now_s_;
  std::vector<std::string> ids_;
  std::vector<State> states_;
  std::map<std::string, std::size_t> index_;
};

/// Simulated clock driven by wall time: sim time advances by speedup x wall dt unless paused.
class SimClockDriver {
 public:
  explicit SimClockDriver(double speedup) : speedup_(speedup) {}
  /// Simulated seconds for `wall_dt_s` wall seconds (0 while paused).
  double sim_dt(double wall_dt_s) const { return paused_ ? 0.0 : wall_dt_s * speedup_; }
  double speedup() const { return speedup_; }
  bool paused() const { return paused_; }
  void set_paused(bool p) { paused_ = p; }

 private:
  double speedup_;
  bool paused_ = false;
};

}  // namespace iwm::sim
