#include "iwm/sim/config.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace iwm::sim {

const common::Schema& sim_schema() {
  static const common::Schema schema = [] {
    common::Schema s("sim");
    s.add_int("seed", 1, "", 0, 4294967295.0, "seed of weather, initial state and scenes")
        .add_double("speedup", 600.0, "sim s / wall s", 0.0, 1e6,
                    "simulated seconds per wall second (0: paused)")
        .add_double("wall_period_s", 0.05, "s", 0.001, 1.0, "world thread period (wall)")
        .add_double("clock_rate_hz", 10.0, "Hz", 0.1, 1000.0, "SimClock publishing rate")
        .add_double("truth_rate_hz", 1.0, "Hz", 0.01, 100.0,
                    "SimTruth republishing rate (also published on every change)")
        .add_double("start_time_h", 6.0, "h", 0.0, 24.0 * 3650.0,
                    "simulated time at start, hours since season day 0 00:00")
        .add_double("weather.eto_mm_per_day", 4.0, "mm/day", 0.0, 20.0,
                    "mean daily reference evapotranspiration ET0")
        .add_double("weather.eto_variation", 0.15, "", 0.0, 1.0,
                    "relative 1-sigma of day-to-day ET0 (seeded)")
        .add_double("weather.sunrise_h", 6.0, "h", 0.0, 24.0, "ET0 half-sine starts")
        .add_double("weather.sunset_h", 20.0, "h", 0.0, 24.0, "ET0 half-sine ends")
        .add_bool("climate.enabled", true,
                  "the greenhouse's own climate drives ET (Penman-Monteith) and is published; "
                  "false: the weather.* half-sine ET0")
        .add_double("climate.latitude_deg", 36.8, "deg", -65.0, 65.0, "north positive")
        .add_double("climate.longitude_deg", -2.4, "deg", -180.0, 180.0, "east positive")
        .add_double("climate.utc_offset_h", 0.0, "h", -12.0, 14.0,
                    "the sim clock is this standard time")
        .add_double("climate.altitude_m", 20.0, "m", -400.0, 4900.0, "above sea level")
        .add_int("climate.start_day_of_year", 152, "", 1, 365, "day of the year of season day 0")
        .add_double("climate.transmissivity", 0.62, "", 0.05, 1.0,
                    "share of the global radiation the cover lets in")
        .add_double("climate.cloud_mean", 0.25, "", 0.0, 1.0, "mean cloud fraction of a day")
        .add_double("climate.cloud_sigma", 0.22, "", 0.0, 1.0, "day-to-day cloud 1-sigma")
        .add_double("climate.t_mean_c", 22.0, "degC", -5.0, 40.0,
                    "mean air temperature inside on day 0")
        .add_double("climate.t_trend_c_per_day", 0.04, "degC/day", -1.0, 1.0, "season trend")
        .add_double("climate.t_day_sigma_c", 1.5, "degC", 0.0, 10.0, "day-to-day anomaly")
        .add_double("climate.t_amplitude_c", 6.0, "degC", 0.0, 20.0,
                    "half the daily range on a clear day")
        .add_double("climate.heating_setpoint_c", 15.0, "degC", -10.0, 40.0, "heating below")
        .add_double("climate.vent_setpoint_c", 28.0, "degC", 0.0, 50.0, "vents open above")
        .add_double("climate.rh_mean_pct", 68.0, "%", 6.0, 99.0,
                    "relative humidity at the day's mean temperature")
        .add_double("climate.rh_day_sigma_pct", 6.0, "%", 0.0, 40.0, "day-to-day")
        .add_double("climate.air_speed_m_s", 0.3, "m/s", 0.0, 10.0, "vents closed")
        .add_double("climate.air_speed_vent_m_s", 0.5, "m/s", 0.0, 10.0,
                    "added with the vents fully open")
        .add_double("climate.station_period_s", 600.0, "s", 10.0, 86400.0,
                    "the climate station samples every this many simulated seconds")
        .add_double("climate.station_t_sigma_c", 0.2, "degC", 0.0, 5.0, "station noise")
        .add_double("climate.station_rh_sigma_pct", 2.0, "%", 0.0, 20.0, "station noise")
        .add_double("climate.station_rs_sigma_rel", 0.03, "", 0.0, 1.0, "station noise")
        .add_double("climate.station_air_sigma_m_s", 0.05, "m/s", 0.0, 2.0, "station noise")
        .add_double("climate.forecast_period_h", 3.0, "h", 0.25, 48.0,
                    "a forecast is issued every this many simulated hours")
        .add_int("climate.forecast_hours", 48, "h", 1, 72, "hourly values in a forecast")
        .add_bool("drain_gauge.enabled", true,
                  "the workstation weighs what drains from each irrigated pot "
                  "(iwm/irrigation/drainage)")
        .add_double("drain_gauge.sigma_l", 0.003, "l", 0.0, 1.0, "1-sigma of a reading")
        .add_double("drain_gauge.detect_l", 0.005, "l", 0.0, 1.0,
                    "a reading below this is reported as 0")
        .add_double("drain_gauge.window_s", 600.0, "s", 0.0, 86400.0,
                    "how long the tray collects after an irrigation")
        .add_double("climate.forecast_t_sigma_c", 0.5, "degC", 0.0, 10.0,
                    "forecast error at lead 0")
        .add_double("climate.forecast_t_growth_c_per_h", 0.03, "degC/h", 0.0, 1.0,
                    "its growth per hour of lead")
        .add_double("climate.forecast_cloud_sigma", 0.08, "", 0.0, 1.0, "forecast error at lead 0")
        .add_double("climate.forecast_cloud_growth_per_h", 0.004, "1/h", 0.0, 0.1,
                    "its growth per hour of lead")
        .add_double("climate.forecast_rh_sigma_pct", 3.0, "%", 0.0, 40.0,
                    "forecast error at lead 0")
        .add_double("climate.forecast_rh_growth_pct_per_h", 0.08, "%/h", 0.0, 5.0,
                    "its growth per hour of lead")
        .add_double("crop.et_factor_sigma", 0.08, "", 0.0, 1.0,
                    "lognormal sigma of each container's share of Kc ETo (plant size)")
        .add_double("crop.kc_ini", 0.60, "", 0.0, 2.0, "FAO-56 Kc initial stage (sweet pepper)")
        .add_double("crop.kc_mid", 1.05, "", 0.0, 2.0, "FAO-56 Kc mid-season")
        .add_double("crop.kc_end", 0.90, "", 0.0, 2.0, "FAO-56 Kc end of season")
        .add_double_list("crop.stage_days", {25.0, 35.0, 40.0, 20.0}, "day", 4, 0.0, 365.0,
                         "FAO-56 stage lengths L_ini, L_dev, L_mid, L_late")
        .add_bool("plant.enabled", true,
                  "plants grow and their leaf area drives the ET (false: the crop.* calendar)")
        .add_double("plant.leaf_area_max_m2", 0.05, "m2", 1e-4, 2.0,
                    "one-sided leaf area of a grown plant of vigour 1")
        .add_double("plant.half_growth_age_days", 35.0, "day", 0.1, 365.0,
                    "crop age at half the maximum leaf area (logistic)")
        .add_double("plant.growth_days", 8.0, "day", 0.1, 100.0, "the logistic's time constant")
        .add_double("plant.vigour_sigma", 0.25, "", 0.0, 1.0,
                    "lognormal sigma of each plant's leaf area against the curve")
        .add_double("plant.height_max_m", 0.26, "m", 0.01, 1.0,
                    "stem above the soil of a grown plant of vigour 1")
        .add_double("plant.kc_full", 1.10, "", 0.0, 2.0,
                    "Kc of a canopy that intercepts all the light")
        .add_double("plant.kc_soil", 0.35, "", 0.0, 2.0, "Kc of the exposed wet substrate alone")
        .add_double("plant.extinction", 0.7, "", 0.01, 5.0,
                    "Beer's law coefficient: lit share exp(-k LAI)")
        .add_double_list("soil.initial_depletion_raw", {0.2, 0.8}, "", 2, 0.0, 3.0,
                         "initial D_r drawn uniformly in [a, b] x RAW")
        .add_double("soil.initial_freeboard_m", 0.02, "m", 0.0, 1.0,
                    "pot rim above the initial soil surface")
        .add_double("soil.surface_jitter_m", 0.003, "m", 0.0, 0.1,
                    "+- jitter of the initial surface height")
        .add_double("soil.settle_per_irrigation_m", 0.001, "m", 0.0, 0.1,
                    "surface settling per irrigation (bounded by max_settling_m)")
        .add_double("soil.settle_per_day_m", 0.0005, "m", 0.0, 0.1, "surface settling per day")
        .add_double("soil.max_settling_m", 0.02, "m", 0.0, 0.5, "bound of the total settling");
    s.add_double("physics.colour_scale", 1.0, "", 0.01, 2.0,
                 "multiplies every dry soil reflectance (robustness runs: 0.8, 1.2)")
        .add_double("physics.stiffness_scale", 1.0, "", 0.01, 100.0,
                    "multiplies every soil stiffness (robustness runs: 0.5, 2)")
        .add_double("physics.probe_exponent_scale", 1.0, "", 0.5, 2.0,
                    "multiplies the Archie saturation exponent (robustness runs: 0.85, 1.15)")
        .add_double("physics.light_gain", 0.9, "", 0.01, 3.0,
                    "workstation illuminance (1: a white reflector saturates the camera)")
        .add_double("physics.light_visit_sigma", 0.03, "", 0.0, 1.0,
                    "relative 1-sigma of the light from visit to visit (daylight)")
        .add_double("physics.organic_matter_sigma_pct", 0.6, "%", 0.0, 10.0,
                    "between-container 1-sigma of soil organic matter")
        .add_double("physics.bulk_density_sigma", 0.04, "g/cm3", 0.0, 1.0,
                    "between-container 1-sigma of dry bulk density")
        .add_double("physics.stiffness_container_sigma", 0.08, "", 0.0, 2.0,
                    "ln-sigma of a container's own stiffness factor (roots, compaction)")
        .add_double("physics.stiffness_visit_sigma", 0.08, "", 0.0, 2.0,
                    "ln-sigma of the stiffness from insertion to insertion (where the tip lands)")
        .add_double("physics.salinity_sigma", 0.08, "", 0.0, 2.0,
                    "relative 1-sigma of a container's pore-water EC")
        .add_double("physics.pore_water_ec_ds_per_m", 1.2, "dS/m", 0.01, 20.0,
                    "mean pore-water electrical conductivity")
        .add_double("physics.soil_temperature_c", 22.0, "degC", -4.0, 49.0, "mean soil temperature")
        .add_double("physics.soil_temperature_sigma_c", 1.0, "degC", 0.0, 10.0,
                    "between-container 1-sigma of the mean soil temperature")
        .add_double("physics.soil_temperature_swing_c", 2.5, "degC", 0.0, 10.0,
                    "amplitude of the daily soil temperature cycle (peak at 15 h)")
        .add_node("stones", "map container id -> stone depth below the surface, m",
                  YAML::Load("{}"))
        .add_double("stone_probability", 0.0, "", 0.0, 1.0,
                    "chance of a stone in each container not listed in `stones`")
        .add_double_list("stone_depth_range_m", {0.03, 0.08}, "m", 2, 0.001, 1.0,
                         "depth range of random stones")
        .add_double("max_substep_s", 300.0, "s", 1.0, 86400.0, "longest internal integration step");
    return s;
  }();
  return schema;
}

WorldParams world_params_from(const common::Params& p) {
  WorldParams w;
  w.eto_mm_per_day = p.get_double("weather.eto_mm_per_day");
  w.eto_variation = p.get_double("weather.eto_variation");
  w.sunrise_h = p.get_double("weather.sunrise_h");
  w.sunset_h = p.get_double("weather.sunset_h");
  if (!(w.sunrise_h < w.sunset_h)) {
    throw common::ConfigError("sim.weather.sunset_h", "must be after weather.sunrise_h");
  }
  w.start_time_s = p.get_double("start_time_h") * 3600.0;
  ClimateParams& cl = w.climate;
  cl.enabled = p.get_bool("climate.enabled");
  cl.latitude_deg = p.get_double("climate.latitude_deg");
  cl.longitude_deg = p.get_double("climate.longitude_deg");
  cl.utc_offset_h = p.get_double("climate.utc_offset_h");
  cl.altitude_m = p.get_double("climate.altitude_m");
  cl.start_day_of_year = static_cast<int>(p.get_int("climate.start_day_of_year"));
  cl.transmissivity = p.get_double("climate.transmissivity");
  cl.cloud_mean = p.get_double("climate.cloud_mean");
  cl.cloud_sigma = p.get_double("climate.cloud_sigma");
  cl.t_mean_c = p.get_double("climate.t_mean_c");
  cl.t_trend_c_per_day = p.get_double("climate.t_trend_c_per_day");
  cl.t_day_sigma_c = p.get_double("climate.t_day_sigma_c");
  cl.t_amplitude_c = p.get_double("climate.t_amplitude_c");
  cl.heating_setpoint_c = p.get_double("climate.heating_setpoint_c");
  cl.vent_setpoint_c = p.get_double("climate.vent_setpoint_c");
  if (!(cl.heating_setpoint_c < cl.vent_setpoint_c)) {
    throw common::ConfigError("sim.climate.vent_setpoint_c", "must be above heating_setpoint_c");
  }
  cl.rh_mean_pct = p.get_double("climate.rh_mean_pct");
  cl.rh_day_sigma_pct = p.get_double("climate.rh_day_sigma_pct");
  cl.air_speed_m_s = p.get_double("climate.air_speed_m_s");
  cl.air_speed_vent_m_s = p.get_double("climate.air_speed_vent_m_s");
  cl.station_t_sigma_c = p.get_double("climate.station_t_sigma_c");
  cl.station_rh_sigma_pct = p.get_double("climate.station_rh_sigma_pct");
  cl.station_rs_sigma_rel = p.get_double("climate.station_rs_sigma_rel");
  cl.station_air_sigma_m_s = p.get_double("climate.station_air_sigma_m_s");
  cl.forecast_t_sigma_c = p.get_double("climate.forecast_t_sigma_c");
  cl.forecast_t_growth_c_per_h = p.get_double("climate.forecast_t_growth_c_per_h");
  cl.forecast_cloud_sigma = p.get_double("climate.forecast_cloud_sigma");
  cl.forecast_cloud_growth_per_h = p.get_double("climate.forecast_cloud_growth_per_h");
  cl.forecast_rh_sigma_pct = p.get_double("climate.forecast_rh_sigma_pct");
  cl.forecast_rh_growth_pct_per_h = p.get_double("climate.forecast_rh_growth_pct_per_h");
  w.et_factor_sigma = p.get_double("crop.et_factor_sigma");
  w.crop.kc_ini = p.get_double("crop.kc_ini");
  w.crop.kc_mid = p.get_double("crop.kc_mid");
  w.crop.kc_end = p.get_double("crop.kc_end");
  w.plant.enabled = p.get_bool("plant.enabled");
  w.plant.leaf_area_max_m2 = p.get_double("plant.leaf_area_max_m2");
  w.plant.half_growth_age_days = p.get_double("plant.half_growth_age_days");
  w.plant.growth_days = p.get_double("plant.growth_days");
  w.plant.vigour_sigma = p.get_double("plant.vigour_sigma");
  w.plant.height_max_m = p.get_double("plant.height_max_m");
  w.plant.kc_full = p.get_double("plant.kc_full");
  w.plant.kc_soil = p.get_double("plant.kc_soil");
  w.plant.extinction = p.get_double("plant.extinction");
  const auto& stages = p.get_double_list("crop.stage_days");
  for (int i = 0; i < 4; ++i) w.crop.stage_days[i] = stages.at(static_cast<std::size_t>(i));
  const auto& d0 = p.get_double_list("soil.initial_depletion_raw");
  if (d0.at(0) > d0.at(1)) {
    throw common::ConfigError("sim.soil.initial_depletion_raw", "need a <= b");
  }
  w.initial_depletion_raw_min = d0[0];
  w.initial_depletion_raw_max = d0[1];
  w.initial_freeboard_m = p.get_double("soil.initial_freeboard_m");
  w.surface_jitter_m = p.get_double("soil.surface_jitter_m");
  w.settle_per_irrigation_m = p.get_double("soil.settle_per_irrigation_m");
  w.settle_per_day_m = p.get_double("soil.settle_per_day_m");
  w.max_settling_m = p.get_double("soil.max_settling_m");
  PhysicsParams& ph = w.physics;
  ph.colour_scale = p.get_double("physics.colour_scale");
  ph.stiffness_scale = p.get_double("physics.stiffness_scale");
  ph.probe_exponent_scale = p.get_double("physics.probe_exponent_scale");
  ph.light_gain = p.get_double("physics.light_gain");
  ph.light_visit_sigma = p.get_double("physics.light_visit_sigma");
  ph.organic_matter_sigma_pct = p.get_double("physics.organic_matter_sigma_pct");
  ph.bulk_density_sigma = p.get_double("physics.bulk_density_sigma");
  ph.stiffness_container_sigma = p.get_double("physics.stiffness_container_sigma");
  ph.stiffness_visit_sigma = p.get_double("physics.stiffness_visit_sigma");
  ph.salinity_sigma = p.get_double("physics.salinity_sigma");
  ph.pore_water_ec_ds_per_m = p.get_double("physics.pore_water_ec_ds_per_m");
  ph.soil_temperature_c = p.get_double("physics.soil_temperature_c");
  ph.soil_temperature_sigma_c = p.get_double("physics.soil_temperature_sigma_c");
  ph.soil_temperature_swing_c = p.get_double("physics.soil_temperature_swing_c");
  const YAML::Node& stones = p.get_node("stones");
  if (stones && !stones.IsNull()) {
    if (!stones.IsMap()) throw common::ConfigError("sim.stones", "must be a map id -> depth_m");
    for (const auto& kv : stones) {
      const std::string id = kv.first.as<std::string>();
      double depth = 0.0;
      try {
        depth = kv.second.as<double>();
      } catch (const YAML::Exception&) {
        throw common::ConfigError("sim.stones." + id, "must be a number (m)");
      }
      if (!std::isfinite(depth) || depth <= 0.0 || depth > 1.0) {
        throw common::ConfigError("sim.stones." + id, "must be in (0, 1] m");
      }
      w.stones[id] = depth;
    }
  }
  w.stone_probability = p.get_double("stone_probability");
  const auto& sr = p.get_double_list("stone_depth_range_m");
  if (sr.at(0) > sr.at(1)) throw common::ConfigError("sim.stone_depth_range_m", "need a <= b");
  w.stone_depth_min_m = sr[0];
  w.stone_depth_max_m = sr[1];
  w.max_substep_s = p.get_double("max_substep_s");
  return w;
}

SimServiceParams service_params_from(const common::Params& p) {
  SimServiceParams s;
  s.seed = static_cast<std::uint64_t>(p.get_int("seed"));
  s.speedup = p.get_double("speedup");
  s.wall_period_s = p.get_double("wall_period_s");
  s.clock_rate_hz = p.get_double("clock_rate_hz");
  s.truth_rate_hz = p.get_double("truth_rate_hz");
  s.station_period_s = p.get_double("climate.station_period_s");
  s.forecast_period_h = p.get_double("climate.forecast_period_h");
  s.forecast_hours = static_cast<int>(p.get_int("climate.forecast_hours"));
  s.drain_gauge = drain_gauge_params_from(p);
  return s;
}

common::Greenhouse greenhouse_or_default(const std::string& config_file) {
  if (!config_file.empty() && YAML::LoadFile(config_file)["greenhouse"]) {
    return common::load_greenhouse(config_file);
  }
  return common::greenhouse_from(common::greenhouse_schema().defaults());
}

RunSummary run_world(World& world, double days, const std::string& policy, double refill_trigger,
                     double check_interval_s) {
  if (policy != "none" && policy != "refill") {
    throw std::invalid_argument("run_world: unknown policy '" + policy + "' (none, refill)");
  }
  if (!std::isfinite(days) || days < 0.0 || !(check_interval_s > 0.0)) {
    throw std::invalid_argument("run_world: days must be >= 0 and the interval > 0");
  }
  RunSummary out;
  out.containers = static_cast<int>(world.containers().size());
  out.days = days;
  const double t_end = world.now_s() + days * 86400.0;
  while (world.now_s() < t_end) {
    world.step(std::min(check_interval_s, t_end - world.now_s()));
    for (const auto& t : world.truths()) {
      out.min_available_water_pct = std::min(out.min_available_water_pct, t.available_water_pct);
      if (policy == "refill" && t.depletion_mm > refill_trigger * t.raw_mm) {
        const auto& spec = *world.greenhouse().find(t.container_id);
        world.apply_irrigation(t.container_id, spec.litres_for_mm(t.depletion_mm));
      }
    }
  }
  out.totals = world.totals();
  return out;
}

}  // namespace iwm::sim
