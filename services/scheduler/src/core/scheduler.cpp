#include "iwm/scheduler/scheduler.hpp"

#include "iwm/scheduler/visit_queue.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <tuple>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace iwm::scheduler {

common::Schema scheduler_schema() {
  common::Schema s("scheduler");
  const SchedulerParams d;
  s.add_string("clock", "sim", "Time of the water balance: the simulated clock topic or wall time",
               {"sim", "wall"});
  s.add_string("sim_clock.source", "iwm_sim",
               "participant name whose SimClock samples are followed (others are refused and "
               "counted; without DDS Security a name is not an identity: docs/deploy.md)");
  s.add_double("sim_clock.max_speedup", 100000.0, "", 1.0, 1e7,
               "SimClock samples with a larger speed-up are refused");
  s.add_double("sim_clock.max_jump_s", 3600.0, "s", 0.0, 1e9,
               "simulated seconds a SimClock sample may be ahead of what the speed-up explains; "
               "further, or any step backward, is refused");
  s.add_string("database", "iwm.db", "SQLite database (created when missing)");
  s.add_string("calibration_file", "",
               "YAML whose `scheduler:` values override this section (assessment models from "
               "`iwm_scheduler calibrate`), relative to this file; empty: none");
  s.add_double("eto_mm_per_day", d.water.eto_mm_per_day, "mm/day", 0.0, 20.0,
               "Reference evapotranspiration the water balance forecasts with");
  s.add_double("process_noise_mm2_per_day", d.water.process_noise_mm2_per_day, "mm^2/day", 0.0,
               100.0,
               "Growth of the depletion variance per day (model error); with "
               "process_noise.learn the prior of what the visits show");
  s.add_bool("process_noise.learn", d.process_noise.learn,
             "Learn the process noise from the visits' innovations, pooled over the greenhouse "
             "(docs/assessment.md)");
  s.add_int("process_noise.min_visits", d.process_noise.min_visits, "visits", 2, 100000,
            "Revisits before the learned process noise replaces the configured one");
  s.add_int("process_noise.window", d.process_noise.window, "visits", 10, 1000000,
            "Revisits the learned process noise is exponentially weighted over");
  s.add_double("process_noise.floor_mm2_per_day", d.process_noise.floor_mm2_per_day, "mm^2/day",
               0.0, 100.0, "The learned process noise is never below this");
  s.add_double("process_noise.ceiling_mm2_per_day", d.process_noise.ceiling_mm2_per_day,
               "mm^2/day", 0.0, 1000.0, "The learned process noise is never above this");
  s.add_int("process_noise.container_min_visits", d.process_noise.container_min_visits, "visits",
            2, 100000,
            "A container's own revisits before its own estimate counts (the larger of the "
            "greenhouse's and its own is used)");
  s.add_bool("et_scale.learn", d.water.learn_et_scale,
             "Learn each container's ET scale from the measured depletion (the forecast's bias)");
  s.add_double("et_scale.sigma", d.water.et_scale_sigma, "", 0.01, 2.0,
               "Prior 1-sigma of the ET scale about 1");
  s.add_double("et_scale.drift_per_day", d.water.et_scale_drift_per_day, "1/day", 0.0, 1.0,
               "Random-walk growth of the ET scale's variance per day");
  s.add_double("et_scale.min_et_mm", d.water.min_et_for_learning_mm, "mm", 0.0, 100.0,
               "ET the model expected since the last visit below which nothing is learned");
  s.add_bool("crop_cover.enabled", d.water.cover.enabled,
             "Crop coefficient from the canopy cover each multi-view visit measures (FAO-56 "
             "ch. 9 with Allen & Pereira 2009's density coefficient) instead of the calendar");
  s.add_double("crop_cover.kc_min", d.water.cover.kc_min, "", 0.0, 2.0,
               "Kc with no canopy (the wet substrate's evaporation)");
  s.add_double("crop_cover.kc_full", d.water.cover.kc_full, "", 0.0, 2.0,
               "Kc of a full canopy (FAO-56 Table 12 Kc_mid)");
  s.add_double("crop_cover.ml", d.water.cover.ml, "", 1.0, 3.0,
               "M_L of the density coefficient K_d = min(1, M_L fc, fc^(1/(1+h)))");
  s.add_double("crop_cover.max_age_days", d.water.cover.max_age_days, "day", 0.1, 365.0,
               "A canopy measured longer ago than this: the calendar's Kc again");
  s.add_double("initial_depletion_raw_frac", d.initial_depletion_raw_frac, "", 0.0, 2.0,
               "Belief of a new container: depletion as a fraction of RAW");
  s.add_double("initial_sigma_raw_frac", d.initial_sigma_raw_frac, "", 0.0, 2.0,
               "Belief of a new container: 1-sigma of the depletion as a fraction of RAW");
  s.add_double("irrigate_above_raw_frac", d.irrigate_above_raw_frac, "", 0.0, 1.0,
               "Irrigate when the assessed depletion exceeds this fraction of RAW (or, below "
               "it, when the forecast reaches RAW before min_revisit_h + lead_h)");
  s.add_double("refill_k_sigma", d.refill_k_sigma, "", -3.0, 3.0,
               "Refill to field capacity less this many sigma of the depletion; negative: past "
               "it by that many sigma (the excess drains: the pot is surely full)");
  s.add_bool("drainage.enabled", d.drainage.enabled,
             "The workstation has a drain gauge: take in its readings (iwm/irrigation/drainage; "
             "a refill that overflowed measures the water before it, one that did not bounds "
             "it) and, with the filter, leave the greenhouse-wide refit of the texture lines "
             "(assessment.refit) off; false without a gauge");
  s.add_double("drainage.threshold_l", d.drainage.threshold_l, "l", 0.0, 10.0,
               "Drained above this: the pot overflowed (was filled to field capacity)");
  s.add_double("drainage.sigma_floor_l", d.drainage.sigma_floor_l, "l", 0.0, 10.0,
               "The gauge's 1-sigma at least this");
  s.add_double("drainage.taw_sigma_frac", d.drainage.taw_sigma_frac, "", 0.0, 1.0,
               "Relative doubt of the TAW the volumes are converted with");
  s.add_bool("drainage.anchor_refill", d.drainage.anchor_refill,
             "Refill a container whose refills have never overflowed on its visit, below the "
             "threshold too: the drainage measures the water and the sensors' biases there");
  s.add_double("drainage.miss_step_pct", d.drainage.miss_step_pct, "pp", 0.0, 50.0,
               "Water added to a refill, per refill in a row that was expected to overflow "
               "and did not (pp of TAW): the sensors read wet, the pot never fills");
  s.add_bool("drainage.learn_scatter", d.drainage.learn_scatter,
             "Learn each sensor's real per-visit scatter from the drain-anchored visits; the "
             "filter never assumes less");
  s.add_int("drainage.learn_scatter_min_dof", d.drainage.learn_scatter_min_dof, "", 1, 1000,
            "Degrees of freedom (anchored revisits) before the learned scatter is used");
  s.add_bool("filter.enabled", d.filter.enabled,
             "Estimate each container's water and its sensors' persistent biases together "
             "(false: fuse each visit's modalities as independent, with the learned offsets)");
  s.add_double("filter.bias_drift_pct2_per_day", d.filter.bias_drift_pct2_per_day, "pp^2/day",
               0.0, 100.0, "Random-walk growth of each sensor bias's variance");
  s.add_double("filter.refill_sigma_scale", d.filter.refill_sigma_scale, "", 1.0, 5.0,
               "Whether a refill filled the pot is judged with the water's sigma widened by "
               "this factor (a belief that was too sure would otherwise stay too sure)");
  s.add_double_list("filter.greenhouse_bias_sigma_pct",
                    {d.filter.greenhouse_bias_sigma_pct.begin(), d.filter.greenhouse_bias_sigma_pct.end()},
                    "pp", 3, 0.0, 50.0,
                    "Doubt that the calibration holds in this greenhouse at all, per modality "
                    "(probe, feel, appearance): added to each sensor bias's prior");
  s.add_double("filter.gate_sigma", d.filter.gate_sigma, "", 1.0, 20.0,
               "A modality further than this many sigma from the container's state is left out");
  s.add_double("filter.min_visit_sigma_pct", d.filter.min_visit_sigma_pct, "pp", 0.1, 50.0,
               "Floor of a modality's per-visit sigma");
  s.add_bool("filter.learn_scatter", d.filter.learn_scatter,
             "Learn each container's per-visit variance of each modality from the filter's "
             "innovations (E[nu^2] less the state's share) and never weigh it as less");
  s.add_int("filter.scatter_window", d.filter.scatter_window, "visits", 10, 100000,
            "Visits of a container the learned scatter is exponentially weighted over");
  s.add_int("filter.scatter_min_visits", d.filter.scatter_min_visits, "visits", 1, 100000,
            "A container's visits with a modality before its learned scatter is used");
  s.add_double("ugv_speed_m_s", d.ugv_speed_m_s, "m/s", 0.01, 5.0, "UGV speed for plan durations");
  s.add_double("planner.k_sigma", d.planner.k_sigma, "", 0.0, 5.0,
               "Pessimism of the forecast (sigma of the depletion added)");
  s.add_double("planner.lead_h", d.planner.lead_s / 3600.0, "h", 0.0, 72.0,
               "Visit this long before the forecast reaches RAW");
  s.add_double("planner.max_sigma_mm", d.planner.max_sigma_mm, "mm", 0.1, 100.0,
               "A belief more uncertain than this is due for a visit now");
  s.add_double("planner.service_s", d.planner.service_s, "s", 0.0, 7200.0,
               "Workstation time of one visit, for the plan");
  s.add_double("planner.min_revisit_h", d.planner.min_revisit_s / 3600.0, "h", 0.0, 240.0,
               "Never revisit a container sooner than this");
  s.add_double("visit.force_n", d.visit.force_n, "N", 0.5, 30.0, "Insertion set force F_r");
  s.add_double("visit.max_depth_m", d.visit.max_depth_m, "m", 0.005, 0.2, "Deepest insertion");
  s.add_double("visit.hold_s", d.visit.hold_s, "s", 0.2, 60.0, "Hold at the set force");
  s.add_double("visit.probe_window_s", d.visit.probe_window_s, "s", 0.05, 30.0,
               "Probe averaging window (inside the hold)");
  s.add_int("visit.frames", d.visit.frames, "", 1, 30, "Frames per capture (one view)");
  s.add_int("visit.views", d.visit.views, "", 1, 8,
            "Views per capture: the observation pose and views from other sides (the arm's "
            "plan), integrated in one occupancy map; 1: the observation pose only");
  s.add_double("visit.mission_timeout_s", d.visit.mission_timeout_s, "s", 1.0, 3600.0,
               "Wall time a UGV mission may take");
  s.add_double("visit.capture_timeout_s", d.visit.capture_timeout_s, "s", 0.5, 600.0,
               "Wall time from capture request to soil surface");
  s.add_double("visit.sample_timeout_s", d.visit.sample_timeout_s, "s", 1.0, 600.0,
               "Wall time of one sampling");
  s.add_double("visit.probe_timeout_s", d.visit.probe_timeout_s, "s", 0.5, 600.0,
               "Wall time for the probe reading");
  s.add_double("visit.irrigation_timeout_s", d.visit.irrigation_timeout_s, "s", 1.0, 3600.0,
               "Wall time for an irrigation to be confirmed");
  s.add_int("visit.capture_attempts", d.visit.capture_attempts, "", 1, 10, "Capture attempts");
  s.add_int("visit.sample_attempts", d.visit.sample_attempts, "", 1, 10, "Sampling attempts");
  s.add_int("visit.mission_attempts", d.visit.mission_attempts, "", 1, 10,
            "Sends of one UGV mission (same id) before giving up");
  s.add_string("policy", d.policy, "simulate-season policy", {"planner", "timer", "oracle"});
  s.add_double("timer_interval_h", d.timer_interval_s / 3600.0, "h", 1.0, 240.0,
               "The timer policy's irrigation interval");
  s.add_double("timer_volume_mm", d.timer_volume_mm, "mm", 0.0, 200.0,
               "The timer policy's depth per irrigation (0: a generous fixed schedule, the "
               "plan ET0 x Kc_mid x interval x 1.3)");
  probe::add_assessment_keys(s, "assessment");
  const ClimateSite cl;
  s.add_bool("climate.enabled", cl.enabled,
             "Take the water balance's ETo from the greenhouse climate topics (FAO-56 "
             "Penman-Monteith of the station's samples, the forecast ahead); without them, or "
             "false, eto_mm_per_day");
  s.add_double("climate.latitude_deg", cl.latitude_deg, "deg", -65.0, 65.0,
               "the greenhouse's latitude, north positive");
  s.add_double("climate.longitude_deg", cl.longitude_deg, "deg", -180.0, 180.0, "east positive");
  s.add_double("climate.utc_offset_h", cl.utc_offset_h, "h", -12.0, 14.0,
               "the scheduler clock's offset from UTC (standard time)");
  s.add_double("climate.altitude_m", cl.altitude_m, "m", -400.0, 4900.0, "above sea level");
  s.add_int("climate.start_day_of_year", cl.start_day_of_year, "", 1, 365,
            "day of the year of the simulated clock's day 0 (with clock: wall, the calendar's)");
  s.add_double("climate.max_gap_s", cl.max_gap_s, "s", 60.0, 86400.0,
               "station samples further apart leave the gap to the configured ETo");
  s.add_double("climate.keep_days", cl.keep_days, "day", 1.0, 365.0,
               "station samples kept (memory: about 150 per day)");
  probe::add_history_keys(s, "assessment.history");
  probe::add_refit_keys(s, "assessment.refit");
  s.add_node("fleet.ugvs",
             "the ugv.ugv_id of each UGV the graph's scheduler dispatches to (a list, in "
             "preference order)",
             YAML::Load("[ugv1]"));
  s.add_double("fleet.ugv_timeout_s", d.fleet.ugv_timeout_s, "s", 1.0, 600.0,
               "a UGV whose status is silent this long (wall) is out of the plan until it "
               "answers again");
  return s;
}

SchedulerParams scheduler_params_from(const common::Params& p) {
  SchedulerParams o;
  o.water.eto_mm_per_day = p.get_double("eto_mm_per_day");
  o.water.process_noise_mm2_per_day = p.get_double("process_noise_mm2_per_day");
  o.process_noise.learn = p.get_bool("process_noise.learn");
  o.process_noise.min_visits = static_cast<int>(p.get_int("process_noise.min_visits"));
  o.process_noise.window = static_cast<int>(p.get_int("process_noise.window"));
  o.process_noise.floor_mm2_per_day = p.get_double("process_noise.floor_mm2_per_day");
  o.process_noise.ceiling_mm2_per_day = p.get_double("process_noise.ceiling_mm2_per_day");
  o.process_noise.container_min_visits =
      static_cast<int>(p.get_int("process_noise.container_min_visits"));
  if (o.process_noise.floor_mm2_per_day > o.process_noise.ceiling_mm2_per_day) {
    throw common::ConfigError("scheduler.process_noise.floor_mm2_per_day",
                              "above scheduler.process_noise.ceiling_mm2_per_day");
  }
  o.water.learn_et_scale = p.get_bool("et_scale.learn");
  o.water.et_scale_sigma = p.get_double("et_scale.sigma");
  o.water.et_scale_drift_per_day = p.get_double("et_scale.drift_per_day");
  o.water.min_et_for_learning_mm = p.get_double("et_scale.min_et_mm");
  o.water.cover.enabled = p.get_bool("crop_cover.enabled");
  o.water.cover.kc_min = p.get_double("crop_cover.kc_min");
  o.water.cover.kc_full = p.get_double("crop_cover.kc_full");
  o.water.cover.ml = p.get_double("crop_cover.ml");
  o.water.cover.max_age_days = p.get_double("crop_cover.max_age_days");
  if (o.water.cover.kc_min > o.water.cover.kc_full) {
    throw common::ConfigError("scheduler.crop_cover.kc_min", "above scheduler.crop_cover.kc_full");
  }
  o.initial_depletion_raw_frac = p.get_double("initial_depletion_raw_frac");
  o.initial_sigma_raw_frac = p.get_double("initial_sigma_raw_frac");
  o.irrigate_above_raw_frac = p.get_double("irrigate_above_raw_frac");
  o.refill_k_sigma = p.get_double("refill_k_sigma");
  o.filter.enabled = p.get_bool("filter.enabled");
  o.climate.enabled = p.get_bool("climate.enabled");
  o.climate.epoch_clock = p.get_string("clock") == "wall";
  o.climate.latitude_deg = p.get_double("climate.latitude_deg");
  o.climate.longitude_deg = p.get_double("climate.longitude_deg");
  o.climate.utc_offset_h = p.get_double("climate.utc_offset_h");
  o.climate.altitude_m = p.get_double("climate.altitude_m");
  o.climate.start_day_of_year = static_cast<int>(p.get_int("climate.start_day_of_year"));
  o.climate.max_gap_s = p.get_double("climate.max_gap_s");
  o.climate.keep_days = p.get_double("climate.keep_days");
  o.filter.bias_drift_pct2_per_day = p.get_double("filter.bias_drift_pct2_per_day");
  o.filter.gate_sigma = p.get_double("filter.gate_sigma");
  o.filter.refill_sigma_scale = p.get_double("filter.refill_sigma_scale");
  o.drainage.enabled = p.get_bool("drainage.enabled");
  o.drainage.threshold_l = p.get_double("drainage.threshold_l");
  o.drainage.sigma_floor_l = p.get_double("drainage.sigma_floor_l");
  o.drainage.taw_sigma_frac = p.get_double("drainage.taw_sigma_frac");
  o.drainage.miss_step_pct = p.get_double("drainage.miss_step_pct");
  o.drainage.anchor_refill = p.get_bool("drainage.anchor_refill");
  o.drainage.learn_scatter = p.get_bool("drainage.learn_scatter");
  o.drainage.learn_scatter_min_dof = static_cast<int>(p.get_int("drainage.learn_scatter_min_dof"));
  {
    const auto& g = p.get_double_list("filter.greenhouse_bias_sigma_pct");
    for (std::size_t i = 0; i < 3; ++i) o.filter.greenhouse_bias_sigma_pct[i] = g.at(i);
  }
  o.filter.min_visit_sigma_pct = p.get_double("filter.min_visit_sigma_pct");
  o.filter.learn_scatter = p.get_bool("filter.learn_scatter");
  o.filter.scatter_window = static_cast<int>(p.get_int("filter.scatter_window"));
  o.filter.scatter_min_visits = static_cast<int>(p.get_int("filter.scatter_min_visits"));
  o.ugv_speed_m_s = p.get_double("ugv_speed_m_s");
  o.planner.k_sigma = p.get_double("planner.k_sigma");
  o.planner.lead_s = p.get_double("planner.lead_h") * 3600.0;
  o.planner.max_sigma_mm = p.get_double("planner.max_sigma_mm");
  o.planner.service_s = p.get_double("planner.service_s");
  o.planner.min_revisit_s = p.get_double("planner.min_revisit_h") * 3600.0;
  o.visit.force_n = p.get_double("visit.force_n");
  o.visit.max_depth_m = p.get_double("visit.max_depth_m");
  o.visit.hold_s = p.get_double("visit.hold_s");
  o.visit.probe_window_s = p.get_double("visit.probe_window_s");
  if (o.visit.probe_window_s > o.visit.hold_s) {
    throw common::ConfigError("scheduler.visit.probe_window_s",
                              "must fit in visit.hold_s", p.origin());
  }
  o.visit.frames = static_cast<int>(p.get_int("visit.frames"));
  o.visit.views = static_cast<int>(p.get_int("visit.views"));
  o.visit.mission_timeout_s = p.get_double("visit.mission_timeout_s");
  o.visit.capture_timeout_s = p.get_double("visit.capture_timeout_s");
  o.visit.sample_timeout_s = p.get_double("visit.sample_timeout_s");
  o.visit.probe_timeout_s = p.get_double("visit.probe_timeout_s");
  o.visit.irrigation_timeout_s = p.get_double("visit.irrigation_timeout_s");
  o.visit.capture_attempts = static_cast<int>(p.get_int("visit.capture_attempts"));
  o.visit.sample_attempts = static_cast<int>(p.get_int("visit.sample_attempts"));
  o.visit.mission_attempts = static_cast<int>(p.get_int("visit.mission_attempts"));
  o.policy = p.get_string("policy");
  o.timer_interval_s = p.get_double("timer_interval_h") * 3600.0;
  o.timer_volume_mm = p.get_double("timer_volume_mm");
  o.assessment = probe::assessment_params_from(p, "assessment");
  o.history = probe::history_params_from(p, "assessment.history");
  o.refit = probe::refit_params_from(p, "assessment.refit");
  o.fleet.ugv_timeout_s = p.get_double("fleet.ugv_timeout_s");
  const YAML::Node& ugvs = p.get_node("fleet.ugvs");
  if (!ugvs || !ugvs.IsSequence() || ugvs.size() == 0) {
    throw common::ConfigError("scheduler.fleet.ugvs", "must be a non-empty list of ugv ids",
                              p.origin());
  }
  o.fleet.ugvs.clear();
  for (std::size_t i = 0; i < ugvs.size(); ++i) {
    const std::string key = "scheduler.fleet.ugvs[" + std::to_string(i) + "]";
    if (!ugvs[i].IsScalar() || ugvs[i].as<std::string>().empty()) {
      throw common::ConfigError(key, "must be a UGV's ugv_id (a non-empty string)", p.origin());
    }
    const std::string id = ugvs[i].as<std::string>();
    if (std::find(o.fleet.ugvs.begin(), o.fleet.ugvs.end(), id) != o.fleet.ugvs.end()) {
      throw common::ConfigError(key, "names '" + id + "' a second time", p.origin());
    }
    o.fleet.ugvs.push_back(id);
  }
  return o;
}

Scheduler::Scheduler(common::Greenhouse gh, SchedulerParams params, Store& store)
    : gh_(std::move(gh)), params_(std::move(params)), store_(store),
      planner_(params_.planner, params_.water),
      climate_([this] {
        ClimateSite s = params_.climate;
        s.fallback_eto_mm_per_day = params_.water.eto_mm_per_day;
        return s;
      }()) {
  // With the drain gauge the filter learns each sensor's bias in each container against the
  // water the drainage measured; the greenhouse-wide refit of the texture lines against the
  // probe would move the same sensors' readings under the biases it learned (measured: on a
  // world with soil colour x1.2 the two together read 15 pp wet and let plants dry, either
  // alone does not). The refit is the fallback of a workstation without a gauge.
  if (params_.drainage.enabled && params_.filter.enabled) params_.refit.enabled = false;
  // The process noise as the visits before this start taught it (a damaged record: the
  // configured prior again).
  process_noise_ =
      ProcessNoiseLearner(params_.process_noise, params_.water.process_noise_mm2_per_day);
  if (const auto m = store_.meta("process_noise")) {
    try {
      process_noise_.from_json(*m);
    } catch (const std::exception&) {
      process_noise_ = ProcessNoiseLearner(params_.process_noise,
                                           params_.water.process_noise_mm2_per_day);
    }
  }
  ProcessNoiseParams own = params_.process_noise;
  own.min_visits = own.container_min_visits;
  for (const auto& c : gh_.containers) {
    ProcessNoiseLearner l(own, params_.water.process_noise_mm2_per_day);
    if (const auto m = store_.meta("process_noise/" + c.id)) {
      try {
        l.from_json(*m);
      } catch (const std::exception&) {
        l = ProcessNoiseLearner(own, params_.water.process_noise_mm2_per_day);
      }
    }
    own_process_noise_.emplace(c.id, l);
  }
  for (const auto& c : gh_.containers) {
    WaterState initial;
    initial.depletion_mm = params_.initial_depletion_raw_frac * c.raw_mm();
    initial.variance_mm2 = std::pow(params_.initial_sigma_raw_frac * c.raw_mm(), 2);
    common::Greenhouse one;
    one.layout = gh_.layout;
    one.containers = {c};
    store_.register_containers(one, initial);
    auto row = store_.container(c.id);
    if (!row) throw StoreError("container '" + c.id + "' missing after registration");
    WaterBalance belief(c, params_.water, row->water);
    belief.set_process_noise(process_noise_of(c.id));
    if (params_.climate.enabled) belief.set_eto_source(&climate_);
    if (const auto e = store_.et_scale(c.id)) {
      belief.set_et_scale({e->scale, e->variance, e->updates, e->time_s});
    }
    if (const auto cr = store_.canopy(c.id)) {
      belief.set_canopy(cr->cover_frac, cr->height_m, cr->time_s, cr->request_id);
    }
    beliefs_.emplace(c.id, std::move(belief));
    rows_.emplace(c.id, *row);
    probe::ContainerOffsets off;
    for (const auto& o : store_.offsets(c.id)) {
      probe::OffsetState* st = o.modality == "feel"         ? &off.feel
                               : o.modality == "appearance" ? &off.appearance
                                                            : nullptr;
      if (st != nullptr) {
        *st = probe::OffsetState{o.offset_pct, o.variance_pct2, o.updates, o.time_s,
                                 o.scatter_ratio_sum};
      }
    }
    offsets_.emplace(c.id, off);
    ContainerFilter filter;
    if (const auto st = store_.filter(c.id)) {
      try {
        filter = ContainerFilter::from_json(*st);
      } catch (const std::invalid_argument&) {
        // A damaged state: the container starts over from its belief on its next visit.
      }
    }
    filters_.emplace(c.id, filter);
  }
  load_operator_commands();
  {
    // What the database's rows mean without the greenhouse's config: each container's
    // capacities, for readers of the record (iwm_dashboard --database).
    nlohmann::json g = nlohmann::json::array();
    for (const auto& c : gh_.containers) {
      g.push_back({{"id", c.id}, {"slot", c.slot}, {"texture", common::texture_name(c.texture)},
                   {"taw_mm", c.taw_mm()}, {"raw_mm", c.raw_mm()},
                   {"litres_per_mm", c.litres_for_mm(1.0)}});
    }
    const std::string text = nlohmann::json{{"containers", g}}.dump();
    if (store_.meta("greenhouse") != text) store_.set_meta("greenhouse", text);
  }
  // The scatter learned from the innovations and from the drain-anchored visits, as it stood
  // when the scheduler stopped.
  for (const auto& r : store_.innovation_scatter()) {
    if (gh_.find(r.container_id) != nullptr && r.modality >= 0 && r.modality < 3 &&
        std::isfinite(r.sum) && std::isfinite(r.weight)) {
      innovation_[r.container_id][static_cast<std::size_t>(r.modality)] = r;
    }
  }
  if (params_.drainage.enabled && params_.drainage.learn_scatter) {
    for (const auto& a : store_.drainage_anchors()) {
      if (gh_.find(a.container_id) != nullptr) learn_scatter(a);
    }
  }
  for (const auto& r : store_.refits()) {
    if (r.texture == "all") {  // the greenhouse-wide shift
      (r.modality == "feel" ? refits_.feel_shift : refits_.appearance_shift) = probe::LineBelief{
          r.j00, r.j01, r.j11, r.h0, r.h1, r.updates, r.residual2_sum, r.anchor2_sum, r.time_s};
      continue;
    }
    common::Texture t;
    try {
      t = common::texture_from_name(r.texture);
    } catch (const std::invalid_argument&) {
      continue;  // a texture this build does not know: left in the database
    }
    auto& lines = r.modality == "feel" ? refits_.feel : refits_.appearance;
    lines[static_cast<std::size_t>(t)] = probe::LineBelief{r.j00, r.j01, r.j11, r.h0, r.h1,
                                                           r.updates, r.residual2_sum,
                                                           r.anchor2_sum, r.time_s};
  }
}

const probe::ContainerOffsets& Scheduler::offsets(const std::string& id) const {
  return offsets_.at(id);
}

void Scheduler::advance(double now_s) {
  for (auto& [id, b] : beliefs_) b.predict(now_s);
}

const WaterBalance& Scheduler::belief(const std::string& id) const { return beliefs_.at(id); }
const ContainerRow& Scheduler::row(const std::string& id) const { return rows_.at(id); }

double Scheduler::visit_duration_s(const std::string& id) const {
  const auto* c = gh_.find(id);
  if (c == nullptr) return params_.planner.service_s;
  const auto it = gh_.layout.slots.find(c->slot);
  const double d = it == gh_.layout.slots.end() ? 0.0 : (it->second - gh_.layout.workstation).norm();
  return 2.0 * d / params_.ugv_speed_m_s + params_.planner.service_s;
}

double Scheduler::visit_period_s() const {
  double p = params_.planner.service_s;
  for (const auto& c : gh_.containers) p = std::max(p, visit_duration_s(c.id));
  return p;
}

std::optional<std::string> Scheduler::due_now(
    double now_s, const std::function<bool(const std::string&)>& eligible) const {
  if (schedule_paused_) return std::nullopt;  // an operator paused the schedule
  // An operator's visit first, in the order asked (not of a paused container).
  for (const auto& o : operator_visits_) {
    if (paused_.count(o.container_id) != 0) continue;
    if (rows_.at(o.container_id).location != "slot") continue;
    if (eligible && !eligible(o.container_id)) continue;
    return o.container_id;
  }
  // Of the containers due now, the one whose pessimistic forecast reaches RAW first (so a
  // batch of equally uncertain newcomers is visited driest-first).
  std::optional<std::string> best;
  double best_reach = std::numeric_limits<double>::infinity();
  for (const auto& c : gh_.containers) {
    const auto& r = rows_.at(c.id);
    if (r.location != "slot") continue;
    // Whether it is due first: most containers are not, and the other checks cost more.
    const auto& b = beliefs_.at(c.id);
    if (planner_.due_s(b, r.last_visit_s) > now_s) continue;
    if (eligible && !eligible(c.id)) continue;
    if (operator_blocked(c.id, now_s)) continue;
    const double reach = b.time_reaching_raw_s(params_.planner.k_sigma);
    if (!best || reach < best_reach) {
      best_reach = reach;
      best = c.id;
    }
  }
  return best;
}

std::vector<Scheduler::AtRiskVisit> Scheduler::at_risk(
    double now_s, double period_s, double horizon_s,
    const std::function<int(const std::string&)>& workstation_of) const {
  std::map<int, std::vector<QueueDeadline>> queues;
  for (std::size_t i = 0; i < gh_.containers.size(); ++i) {
    const auto& id = gh_.containers[i].id;
    if (rows_.at(id).location != "slot" || operator_blocked(id, now_s)) continue;
    const auto& b = beliefs_.at(id);
    const double etc = b.etc_mm_per_day(now_s);  // Kc Ks ET0 x the learned scale
    push_rounds(queues[workstation_of ? workstation_of(id) : 0], i, b.time_reaching_raw_s(0.0),
                etc > 0.0 ? b.spec().raw_mm() / etc * 86400.0 : 0.0, now_s, horizon_s,
                period_s);
  }
  std::vector<AtRiskVisit> out;
  std::set<std::size_t> seen;
  for (auto& [w, q] : queues) {
    std::vector<LateVisit> late;
    edf_slack(q, now_s, period_s, &late);
    for (const auto& l : late) {
      if (seen.insert(l.index).second) {
        out.push_back({gh_.containers[l.index].id, l.deadline_s, l.start_s});
      }
    }
  }
  return out;
}

std::vector<PlannedVisit> Scheduler::plan(double now_s, double horizon_s) const {
  std::vector<const WaterBalance*> b;
  std::vector<double> last;
  for (const auto& c : gh_.containers) {
    b.push_back(&beliefs_.at(c.id));
    last.push_back(rows_.at(c.id).last_visit_s);
  }
  auto p = planner_.plan(b, last, now_s, horizon_s,
                         [this](const std::string& id) { return visit_duration_s(id); });
  // What operators held back is not in the plan (a skip until it ends).
  std::vector<PlannedVisit> out;
  out.reserve(p.size());
  for (auto& v : p) {
    if (paused_.count(v.container_id) != 0) continue;
    const auto s = skip_until_s_.find(v.container_id);
    if (s != skip_until_s_.end() && v.start_s < s->second) continue;
    out.push_back(std::move(v));
  }
  return out;
}

namespace {
nlohmann::json modalities_json(const probe::Assessment& a) {
  nlohmann::json m = nlohmann::json::array();
  for (const auto& e : a.modalities) {
    m.push_back({{"modality", e.modality}, {"valid", e.valid},
                 {"available_water_pct", e.available_water_pct}, {"sigma_pct", e.sigma_pct},
                 {"note", e.note}});
  }
  return m;
}

/// What the history removed on this visit (offset and its sigma, visits learned from) and
/// whether this visit taught it (else why not).
nlohmann::json history_json(const probe::HistoryCorrection& c, const probe::OffsetsUpdate& u,
                            const probe::PopulationOffsets& pop, bool enabled) {
  auto one = [](const probe::ModalityCorrection& m, const probe::OffsetUpdate& x) {
    nlohmann::json j{{"offset_pct", m.offset_pct},
                     {"sigma_pct", std::sqrt(std::max(0.0, m.variance_pct2))},
                     {"visit_scale", m.visit_scale},
                     {"learned_from_visits", m.updates},
                     {"updated", x.updated}};
    if (x.updated) {
      j["residual_pct"] = x.residual_pct;
      j["clipped"] = x.clipped;
    } else {
      j["why_not"] = x.note;
    }
    return j;
  };
  return {{"enabled", enabled},
          {"feel", one(c.feel, u.feel)},
          {"appearance", one(c.appearance, u.appearance)},
          {"population", {{"feel_mean_pct", pop.feel_pct},
                          {"feel_containers", pop.feel_n},
                          {"appearance_mean_pct", pop.appearance_pct},
                          {"appearance_containers", pop.appearance_n}}}};
}
nlohmann::json filter_json(const ContainerFilter& kf, const FilterUpdate& u, bool enabled) {
  nlohmann::json bias = nlohmann::json::object();
  for (int m = 0; m < 3; ++m) {
    bias[filter_modality_name(m)] = {{"bias_pct", kf.bias_pct(m)},
                                     {"sigma_pct", kf.bias_sigma_pct(m)},
                                     {"z", u.z[static_cast<std::size_t>(m)]},
                                     {"used", u.used[static_cast<std::size_t>(m)]}};
  }
  return {{"enabled", enabled}, {"bias", bias}, {"chi2", u.chi2}, {"dof", u.dof}};
}

/// The process noise this container's forecast grows by, and where it comes from.
nlohmann::json process_noise_json(const ProcessNoiseLearner& pooled, const ProcessNoiseParams& p,
                                  const ProcessNoiseLearner& own, double used) {
  auto one = [](const ProcessNoiseLearner& l) {
    nlohmann::json j{{"revisits", l.samples()}};
    if (std::isfinite(l.estimate())) {
      j["estimate_mm2_per_day"] = l.estimate();
      j["standard_error_mm2_per_day"] = l.standard_error();
    }
    return j;
  };
  return {{"mm2_per_day", used},
          {"learned", p.learn && pooled.samples() >= p.min_visits},
          {"greenhouse", one(pooled)},
          {"container", one(own)}};
}

double chi2_quantile_95(int dof) {
  static constexpr double q[] = {0.0, 3.841, 5.991, 7.815, 9.488};
  return dof >= 1 && dof <= 4 ? q[dof] : 9.488 + 1.9 * (dof - 4);
}

/// The published assessment from the container's filter after a visit: the posterior of its
/// water, each modality's own estimate (left out ones say why), the prior it started from.
probe::Assessment filtered_assessment(const ContainerFilter& kf, const FilterUpdate& u,
                                      std::array<probe::ModalityEstimate, 4> m,
                                      common::Texture texture) {
  probe::Assessment a;
  std::string dropped;
  for (int i = 0; i < 3; ++i) {
    auto& e = m[static_cast<std::size_t>(i)];
    if (e.valid && !u.used[static_cast<std::size_t>(i)]) {
      e.valid = false;
      e.note += (e.note.empty() ? "" : "; ") + u.note[static_cast<std::size_t>(i)];
    }
    if (!e.valid) dropped += (dropped.empty() ? "" : "; ") + e.modality + " dropped: " + e.note;
  }
  a.modalities.assign(m.begin(), m.end());
  a.valid = u.dof > 0;
  const double mu = kf.aw_pct(), sigma = kf.sigma_pct();
  a.available_water_pct = probe::truncated_mean(mu, sigma);
  a.sigma_pct = sigma;
  a.band_probabilities = probe::band_probabilities(mu, sigma);
  a.chi2 = u.chi2;
  double consistency = 1.0;
  const double q95 = chi2_quantile_95(u.dof);
  if (u.dof > 0 && u.chi2 > q95) consistency = std::exp(-0.5 * (u.chi2 - q95) / u.dof);
  int band = 0;
  for (int i = 1; i < 4; ++i) {
    if (a.band_probabilities[static_cast<std::size_t>(i)] >
        a.band_probabilities[static_cast<std::size_t>(band)]) {
      band = i;
    }
  }
  // The chance that the stated band is right (the posterior's mass in it), lowered when the
  // visit's measurements disagree with the container's state beyond a 5 % test.
  a.confidence = a.valid ? std::clamp(a.band_probabilities[static_cast<std::size_t>(band)] *
                                          consistency, 0.0, 1.0)
                         : 0.0;
  static const char* kBands[4] = {"0-25", "25-50", "50-75", "75-100"};
  a.band = kBands[band];
  a.band_description = probe::nrcs_description(texture, band);
  a.note = a.valid ? (dropped.empty() ? "all modalities used" : dropped)
                   : "no usable modality: water balance only; " + dropped;
  if (consistency < 0.999) {
    a.note += "; measurements disagree with the state (chi2 " + std::to_string(u.chi2).substr(0, 5) + ")";
  }
  return a;
}

}  // namespace

void Scheduler::sync_filter(const std::string& id) {
  const auto& spec = *gh_.find(id);
  const WaterBalance& b = beliefs_.at(id);
  ContainerFilter& kf = filters_.at(id);
  const double taw = spec.taw_mm();
  const double k = 100.0 / taw;
  if (!kf.initialised()) {
    const auto t = static_cast<std::size_t>(spec.texture);
    // Each sensor's bias in this container: its between-container spread and the doubt that
    // the calibration holds in this greenhouse at all.
    const auto& g = params_.filter.greenhouse_bias_sigma_pct;
    kf.reset(b.available_water_pct(), k * b.sigma_mm(),
             {std::hypot(params_.history.anchor_sigma_pct[t], g[0]),
              std::hypot(params_.history.feel_container_sigma_pct[t], g[1]),
              std::hypot(params_.history.appearance_container_sigma_pct[t], g[2])});
  } else {
    // What the water balance did since: ET out (its depletion grew), its process noise.
    const double days = std::max(0.0, (b.state().time_s - kf.synced_time_s) / 86400.0);
    kf.predict(-k * (b.state().depletion_mm - kf.synced_depletion_mm),
               k * k * std::max(0.0, b.state().variance_mm2 - kf.synced_variance_mm2), days,
               params_.filter);
  }
  kf.synced_depletion_mm = b.state().depletion_mm;
  kf.synced_variance_mm2 = b.state().variance_mm2;
  kf.synced_time_s = std::max(kf.synced_time_s, b.state().time_s);
}

VisitRecord Scheduler::assess_and_decide(const std::string& visit_id,
                                         const std::string& container_id, const VisitFindings& f,
                                         double now_s) {
  const auto* spec = gh_.find(container_id);
  if (spec == nullptr) throw std::out_of_range("unknown container '" + container_id + "'");
  auto& b = beliefs_.at(container_id);
  b.predict(now_s);

  probe::VisitFeatures feat;
  feat.texture = spec->texture;
  feat.field_capacity = spec->field_capacity;
  feat.wilting_point = spec->wilting_point;
  if (f.probe && f.probe->quality != "rejected") {
    feat.probe = probe::ProbeFeature{f.probe->vwc, f.probe->quality, f.probe->vwc_std};
  }
  if (f.sample) {
    // Feel is calibrated on the compliance after first contact (soil and robot in series,
    // SampleResult.soil_compliance_m_per_n); compliance_m_per_n also holds the surface offset.
    const double c = f.sample->soil_compliance_m_per_n;
    std::string status = f.sample->status;
    if (status == "ok" && !(std::isfinite(c) && c > 0.0)) status = "no_contact_compliance";
    feat.feel = probe::FeelFeature{std::isfinite(c) ? c : 0.0, status};
  }
  if (f.surface && f.surface->soil_pixels > 0) {
    feat.appearance = probe::AppearanceFeature{f.surface->lightness, f.surface->chroma,
                                               f.surface->reference_lightness,
                                               f.surface->soil_pixels};
  }
  VisitRecord rec;
  rec.depletion_before_mm = b.state().depletion_mm;
  // The assessment fuses the belief as its prior with the measurements (a Bayesian product
  // that also drops a modality inconsistent with the rest): its result is the posterior, so the
  // belief becomes exactly what is published. The measurement-only estimate is kept for the
  // record.
  // The container's own history: its learned feel/appearance offsets (from the visits before
  // this one) are removed from both assessments; then this visit's measurements teach it.
  probe::ContainerOffsets& off = offsets_.at(container_id);
  std::vector<probe::TexturedOffsets> all;
  for (const auto& c : gh_.containers) all.push_back({c.texture, &offsets_.at(c.id)});
  const probe::PopulationOffsets pop = probe::population_offsets(all, params_.history, now_s);
  const probe::HistoryCorrection hc =
      probe::history_correction(off, spec->texture, params_.history, now_s, &pop);
  // The texture's lines as the greenhouse's own probe-anchored visits have refitted them.
  // Containers of each texture whose visits have been anchored on the probe (a learned offset).
  std::array<int, 4> anchored{};
  for (const auto& c : gh_.containers) {
    const auto& o = offsets_.at(c.id);
    if (o.feel.updates > 0 || o.appearance.updates > 0) ++anchored[static_cast<std::size_t>(c.texture)];
  }
  const probe::AssessmentParams ap =
      probe::refitted_params(params_.assessment, refits_, params_.refit, anchored);
  const double taw = spec->taw_mm();
  probe::Assessment measured;
  bool et_learned = false;
  probe::OffsetsUpdate learned;
  probe::RefitUpdate refit;
  FilterUpdate fu;
  if (params_.filter.enabled) {
    // A revisit: the filter's water grew by the balance's process noise since it last took
    // the balance's variance (what learn_process_noise checks against the innovations).
    const bool revisit = filters_.at(container_id).initialised();
    const double days_since =
        std::max(0.0, (b.state().time_s - filters_.at(container_id).synced_time_s) / 86400.0);
    const double q_used = b.process_noise();
    sync_filter(container_id);
    ContainerFilter& kf = filters_.at(container_id);
    feat.prior = probe::PriorFeature{kf.aw_pct(), kf.sigma_pct()};
    std::array<probe::ModalityEstimate, 4> est{
        probe::estimate_probe(feat, ap), probe::estimate_feel(feat, ap, nullptr),
        probe::estimate_appearance(feat, ap, nullptr), probe::estimate_prior(feat, ap)};
    const auto t = static_cast<std::size_t>(spec->texture);
    const std::array<double, 3> container_sigma{params_.history.anchor_sigma_pct[t],
                                                params_.history.feel_container_sigma_pct[t],
                                                params_.history.appearance_container_sigma_pct[t]};
    std::array<FilterObservation, 3> obs;
    for (std::size_t i = 0; i < 3; ++i) {
      obs[i] = {est[i].valid, est[i].raw_pct, est[i].sigma_pct, container_sigma[i]};
    }
    const FilterParams fp = filter_params_for(container_id);
    // Each modality as the user should read it: less the bias learned before this visit.
    std::array<probe::ModalityEstimate, 4> shown = est;
    for (std::size_t i = 0; i < 3; ++i) {
      auto& e = shown[i];
      if (!e.valid) continue;
      const double r2 = std::max({std::pow(fp.min_visit_sigma_pct, 2),
                                  e.sigma_pct * e.sigma_pct - container_sigma[i] * container_sigma[i],
                                  fp.visit_var_floor_pct2[i]});
      const double bias = kf.bias_pct(static_cast<int>(i));
      e.raw_pct -= bias;
      e.available_water_pct = std::clamp(e.raw_pct, 0.0, 100.0);
      e.sigma_pct = std::sqrt(r2 + std::pow(kf.bias_sigma_pct(static_cast<int>(i)), 2));
      if (std::abs(bias) >= 0.05) {
        std::ostringstream n;
        n.precision(2);
        n << std::fixed << "less this container's learned bias " << bias << " pp";
        e.note += (e.note.empty() ? "" : "; ") + n.str();
      }
    }
    fu = kf.update(obs, fp);
    if (params_.filter.learn_scatter) learn_innovation_scatter(container_id, fu, now_s);
    if (params_.process_noise.learn && revisit && days_since > 0.0) {
      learn_process_noise(*spec, fu, days_since, q_used);
    }
    // The forecast's bias from the measurements alone (less their learned biases).
    if (fu.measured_valid) {
      et_learned = b.learn_et_scale(fu.measured_pct, fu.measured_sigma_pct);
      measured.valid = true;
      measured.available_water_pct = fu.measured_pct;
      measured.sigma_pct = fu.measured_sigma_pct;
    }
    rec.assessment = filtered_assessment(kf, fu, shown, spec->texture);
    b.set_estimate(rec.assessment.available_water_pct, kf.sigma_pct());
    kf.synced_depletion_mm = b.state().depletion_mm;
    kf.synced_variance_mm2 = b.state().variance_mm2;
    // The texture refits and the per-modality offsets keep learning against the probe, less
    // the bias the filter has learned for it against the water balance: a probe the whole
    // greenhouse reads wrong does not drag the feel and appearance lines along.
    probe::VisitFeatures anchored_feat = feat;
    if (anchored_feat.probe) {
      anchored_feat.probe->vwc -= kf.bias_pct(kFilterProbe) / 100.0 *
                                  (spec->field_capacity - spec->wilting_point);
    }
    learned = probe::update_offsets(off, anchored_feat, ap, params_.history, now_s);
    refit = probe::update_refits(refits_, anchored_feat, params_.assessment, params_.refit, now_s,
                                 params_.history.anchor_sigma_pct[t]);
  } else {
    measured = probe::assess(feat, ap, &hc);
    learned = probe::update_offsets(off, feat, ap, params_.history, now_s);
    refit = probe::update_refits(refits_, feat, params_.assessment, params_.refit, now_s,
                                 params_.history.anchor_sigma_pct[static_cast<std::size_t>(spec->texture)]);
    // The forecast's bias: what the measurements say was lost since the last visit against
    // what the water balance expected (before the belief takes this visit's posterior).
    et_learned = measured.valid && b.learn_et_scale(measured.available_water_pct, measured.sigma_pct);
    feat.prior = probe::PriorFeature{b.available_water_pct(), 100.0 * b.sigma_mm() / taw};
    rec.assessment = probe::assess(feat, ap, &hc);
    if (measured.valid && rec.assessment.valid) {
      b.set_estimate(rec.assessment.available_water_pct, rec.assessment.sigma_pct);
    }
  }
  rec.depletion_after_mm = b.state().depletion_mm;

  const double threshold = params_.irrigate_above_raw_frac * spec->raw_mm();
  std::ostringstream why;
  why.precision(3);
  why << "depletion " << b.state().depletion_mm << " +- " << b.sigma_mm() << " mm, RAW "
      << spec->raw_mm() << " mm";
  if (!measured.valid) why << ", no usable measurement: water balance only";
  // A container that dries fast (small pot, hot day) can reach RAW before the planner may
  // bring it back (min_revisit) with the lead it wants: then refill now, even below the
  // threshold, rather than leave it to the next visit.
  const double reach_s = b.time_reaching_raw_s(params_.planner.k_sigma);
  const double next_visit_s = now_s + params_.planner.min_revisit_s;
  // Refills the belief expected to overflow and that did not (the gauge said so): every
  // sensor reads wetter than the pot is. Each adds miss_step_pct of TAW until one overflows
  // and the drainage measures the water.
  const int missed = params_.drainage.enabled && params_.filter.enabled
                         ? filters_.at(container_id).missed_overflows()
                         : 0;
  const double extra_mm = missed * params_.drainage.miss_step_pct / 100.0 * taw;
  const auto refill = [&] {
    const double l = b.refill_litres(params_.refill_k_sigma);
    return l > 0.0 && extra_mm > 0.0 ? l + spec->litres_for_mm(extra_mm) : l;
  };
  // A container whose sensors have never been measured against a known water (no overflow
  // yet) is refilled on its visit: the drainage then measures the water before it and every
  // sensor's bias here, instead of the visits believing a calibration this greenhouse may
  // not follow (measured: a world whose every sensor read 10-20 pp wet stayed 9-11 pp off
  // for days without irrigating, the truth drying under a belief at 85 %).
  // Only while the gauge answers: a container whose last irrigation still waits for its
  // drainage (a workstation without a gauge left drainage.enabled on) is not refilled again.
  const ContainerFilter& kf_now = filters_.at(container_id);
  const bool anchor_refill = params_.drainage.enabled && params_.filter.enabled &&
                             params_.drainage.anchor_refill && kf_now.initialised() &&
                             kf_now.anchors() == 0 && !kf_now.awaiting_drainage() &&
                             b.state().depletion_mm > 0.0;
  if (b.state().depletion_mm > threshold) {
    rec.decision.volume_l = refill();
    why << ", above " << threshold << " mm: refill to field capacity";
  } else if (anchor_refill) {
    rec.decision.volume_l = refill();
    why << ", below " << threshold << " mm but no refill of this container has overflowed yet "
        << "(its sensors' biases unmeasured): refill past field capacity for the drain gauge";
  } else if (b.state().depletion_mm > 0.0 && reach_s < next_visit_s + params_.planner.lead_s) {
    rec.decision.volume_l = refill();
    why << ", below " << threshold << " mm but the forecast reaches RAW at day "
        << reach_s / 86400.0 << ", before a revisit (day " << next_visit_s / 86400.0
        << ") with " << params_.planner.lead_s / 3600.0 << " h lead: refill to field capacity";
  } else {
    why << ", below " << threshold << " mm";
  }
  if (rec.decision.volume_l > 0.0 && missed > 0) {
    why << "; " << missed << " refill(s) in a row did not overflow: " << extra_mm
        << " mm more";
  }
  rec.decision.reason = why.str();
  apply_operator_irrigation(visit_id, container_id, rec.decision);

  nlohmann::json detail{{"sigma_pct", rec.assessment.sigma_pct},
                        {"band_description", rec.assessment.band_description},
                        {"note", rec.assessment.note},
                        {"modalities", modalities_json(rec.assessment)},
                        {"measured_only_pct", measured.available_water_pct},
                        {"measured_only_valid", measured.valid},
                        {"history", history_json(hc, learned, pop, params_.history.enabled)},
                        {"refit", {{"feel_updated", refit.feel},
                                   {"appearance_updated", refit.appearance},
                                   {"note", refit.note}}},
                        {"filter", filter_json(filters_.at(container_id), fu, params_.filter.enabled)},
                        {"kc", {{"value", b.kc_at(now_s)},
                                {"source", b.kc_source(now_s)},
                                {"calendar", params_.water.crop.kc(now_s / 86400.0 - spec->planted_day)},
                                {"cover_frac", b.canopy() ? b.canopy()->cover_frac : -1.0},
                                {"height_m", b.canopy() ? b.canopy()->height_m : -1.0}}},
                        {"et_scale", {{"scale", b.et_scale().scale},
                                      {"sigma", std::sqrt(b.et_scale().variance)},
                                      {"updates", b.et_scale().updates},
                                      {"updated", et_learned}}},
                        {"process_noise", process_noise_json(process_noise_, params_.process_noise,
                                                             own_process_noise_.at(container_id),
                                                             process_noise_of(container_id))}};
  store_.add_assessment({visit_id, container_id, now_s, rec.assessment.available_water_pct,
                         rec.assessment.band, rec.assessment.confidence, detail.dump()});
  store_.add_decision(visit_id, container_id, now_s, rec.decision.volume_l > 0,
                      rec.decision.volume_l, b.state().depletion_mm, rec.decision.reason);
  persist(container_id);
  for (const auto& [name, st] : {std::pair<const char*, const probe::OffsetState*>{"feel", &off.feel},
                                 {"appearance", &off.appearance}}) {
    store_.save_offset({container_id, name, st->offset_pct, st->variance_pct2, st->updates,
                        st->time_s, st->scatter_ratio_sum});
  }
  if (refit.feel || refit.appearance) persist_refit(spec->texture);
  if (params_.filter.enabled) {
    store_.save_filter(container_id, filters_.at(container_id).to_json(), now_s);
  }
  const auto& e = b.et_scale();
  store_.save_et_scale({container_id, e.scale, e.variance, e.updates, e.time_s});
  return rec;
}

std::string Scheduler::record_canopy(const std::string& container_id,
                                     const std::string& request_id, double cover_frac,
                                     double height_m, unsigned views, double now_s) {
  auto it = beliefs_.find(container_id);
  if (it == beliefs_.end()) return "unknown container";
  if (!params_.water.cover.enabled) return "crop_cover disabled";
  // One view sees the canopy from above: its cover is the leaves' shadow on the soil it saw,
  // and its height is unknown below the top leaves.
  if (views < 2) return "fewer than 2 views";
  if (!std::isfinite(now_s)) return "no time";
  WaterBalance& b = it->second;
  // A keyed, transient-local topic hands a restarted scheduler the last canopy again.
  if (b.canopy() && !request_id.empty() && b.canopy()->request_id == request_id) {
    return "already taken";
  }
  b.predict(now_s);  // the ET until now at the Kc it had
  if (!b.set_canopy(cover_frac, height_m, now_s, request_id)) {
    return "cover_frac or height_m out of range";
  }
  const auto& c = *b.canopy();
  store_.save_canopy({container_id, request_id, c.cover_frac, c.height_m, c.kc, c.time_s});
  return {};
}

Scheduler::IrrigationIntake Scheduler::record_irrigation(const IrrigationRow& r) {
  const auto sent = store_.irrigation(r.command_id);
  auto it = beliefs_.find(r.container_id);
  if (!sent || sent->container_id != r.container_id || it == beliefs_.end()) {
    ++rejected_irrigation_reports_;
    return IrrigationIntake::UnknownCommand;
  }
  if (sent->status == "applied") return IrrigationIntake::Duplicate;
  // What reaches the pot cannot exceed what was commanded (a little rounding aside).
  const double max_l = 1.01 * sent->volume_l + 1e-6;
  if (r.status == "applied" && !(std::isfinite(r.volume_l) && r.volume_l >= 0.0 && r.volume_l <= max_l)) {
    ++rejected_irrigation_reports_;
    return IrrigationIntake::BadVolume;
  }
  IrrigationRow row = r;
  if (r.status != "applied") row.volume_l = sent->volume_l;  // what was commanded stays on record
  store_.upsert_irrigation(row);
  if (r.status != "applied") return IrrigationIntake::Recorded;
  const auto* spec = gh_.find(r.container_id);
  const double mm = r.volume_l / spec->soil_area_m2();
  if (params_.filter.enabled && filters_.at(r.container_id).initialised()) {
    sync_filter(r.container_id);
    ContainerFilter& kf = filters_.at(r.container_id);
    kf.irrigate(100.0 * mm / spec->taw_mm(), params_.filter.refill_sigma_scale);
    it->second.irrigate_mm(mm);  // moves the ET anchor; the water is the filter's
    const double taw = spec->taw_mm();
    it->second.set_water(taw * (1.0 - probe::truncated_mean(kf.aw_pct(), kf.sigma_pct()) / 100.0),
                         std::pow(taw * kf.sigma_pct() / 100.0, 2));
    kf.synced_depletion_mm = it->second.state().depletion_mm;
    kf.synced_variance_mm2 = it->second.state().variance_mm2;
    store_.save_filter(r.container_id, kf.to_json(), r.time_s);
  } else {
    it->second.irrigate_mm(mm);
  }
  rows_.at(r.container_id).last_irrigation_l = r.volume_l;
  persist(r.container_id);
  if (const auto w = waiting_drainage_.find(r.command_id); w != waiting_drainage_.end()) {
    const DrainageRow d = w->second;
    waiting_drainage_.erase(w);
    row.status = "applied";
    if (store_.add_drainage(d)) apply_drainage(d, row);
  }
  return IrrigationIntake::Applied;
}

Scheduler::DrainageIntake Scheduler::record_drainage(const DrainageRow& in) {
  const auto sent = store_.irrigation(in.command_id);
  if (!sent || sent->container_id != in.container_id || gh_.find(in.container_id) == nullptr) {
    ++rejected_drainage_reports_;
    return DrainageIntake::UnknownCommand;
  }
  // What drains cannot exceed what was applied (the pot was at most at field capacity before);
  // the gauge's noise aside.
  const double sigma = std::isfinite(in.sigma_l) ? std::max(in.sigma_l, 0.0) : -1.0;
  if (!std::isfinite(in.drained_l) || in.drained_l < 0.0 || sigma < 0.0 ||
      in.drained_l > 1.05 * sent->volume_l + 4.0 * sigma + 1e-3) {
    ++rejected_drainage_reports_;
    return DrainageIntake::BadValue;
  }
  if (store_.drainage(in.command_id)) return DrainageIntake::Duplicate;
  DrainageRow d = in;
  d.overflowed = d.drained_l > params_.drainage.threshold_l;
  if (sent->status != "applied") {
    if (sent->status != "commanded") {  // rejected or failed: nothing was applied to drain
      ++rejected_drainage_reports_;
      return DrainageIntake::UnknownCommand;
    }
    waiting_drainage_[d.command_id] = d;
    return DrainageIntake::Waiting;
  }
  if (!store_.add_drainage(d)) return DrainageIntake::Duplicate;
  if (!params_.drainage.enabled) return DrainageIntake::Disabled;
  apply_drainage(d, *sent);
  return DrainageIntake::Applied;
}

void Scheduler::apply_drainage(const DrainageRow& d, const IrrigationRow& sent) {
  if (!params_.drainage.enabled) return;
  const auto* spec = gh_.find(d.container_id);
  auto it = beliefs_.find(d.container_id);
  if (spec == nullptr || it == beliefs_.end()) return;
  const double taw = spec->taw_mm();
  const double area = spec->soil_area_m2();
  const double pct_per_l = 100.0 / (area * taw);  // 1 l over the soil, in pp of TAW
  const double add_pct = sent.volume_l * pct_per_l;
  const double gauge_pct = std::max(d.sigma_l, params_.drainage.sigma_floor_l) * pct_per_l;
  const double sigma_pct =
      std::max(0.5, std::hypot(gauge_pct, params_.drainage.taw_sigma_frac * add_pct));
  const double drained_pct = d.drained_l * pct_per_l;
  const double threshold_pct = params_.drainage.threshold_l * pct_per_l;
  WaterBalance& b = it->second;
  if (params_.filter.enabled && filters_.at(d.container_id).initialised()) {
    sync_filter(d.container_id);
    ContainerFilter& kf = filters_.at(d.container_id);
    const DrainageResult res = kf.observe_drainage(drained_pct, sigma_pct, threshold_pct);
    if (!res.applied) return;
    if (res.overflowed) {
      DrainageRow anchored = d;
      anchored.anchor_sigma_pct = sigma_pct;
      for (std::size_t m = 0; m < 3; ++m) {
        if (res.have[m] && std::isfinite(res.error_pct[m])) anchored.error_pct[m] = res.error_pct[m];
      }
      store_.set_drainage_anchor(anchored);
      if (params_.drainage.learn_scatter) learn_scatter(anchored);
    }
    if (d.overflowed) {
      // At field capacity now, known: a fresh anchor for the ET scale as well.
      b.set_estimate(kf.aw_pct(), kf.sigma_pct());
    } else {
      b.set_water(taw * (1.0 - std::clamp(kf.aw_pct(), 0.0, 100.0) / 100.0),
                  std::pow(taw * kf.sigma_pct() / 100.0, 2));
    }
    kf.synced_depletion_mm = b.state().depletion_mm;
    kf.synced_variance_mm2 = b.state().variance_mm2;
    store_.save_filter(d.container_id, kf.to_json(), d.time_s);
  } else if (d.overflowed) {
    b.set_estimate(100.0, std::max(sigma_pct, 1.0));
  }
  persist(d.container_id);
}

void Scheduler::learn_scatter(const DrainageRow& a) {
  if (!std::isfinite(a.anchor_sigma_pct)) return;
  auto& stats = drain_errors_[a.container_id];
  anchor_var_sum_ += a.anchor_sigma_pct * a.anchor_sigma_pct;
  ++anchors_;
  for (std::size_t m = 0; m < 3; ++m) {
    const double e = a.error_pct[m];
    if (!std::isfinite(e)) continue;
    ErrorStats& s = stats[m];
    ++s.n;
    const double d = e - s.mean;
    s.mean += d / s.n;
    s.m2 += d * (e - s.mean);
  }
  // Pooled within-container variance of the errors: the per-visit scatter (each container's
  // own mean, its persistent bias, taken out), less the anchors' own variance.
  const double anchor_var = anchor_var_sum_ / std::max(1, anchors_);
  for (std::size_t m = 0; m < 3; ++m) {
    double m2 = 0.0;
    int dof = 0;
    for (const auto& [cid, st] : drain_errors_) {
      if (st[m].n < 2) continue;
      m2 += st[m].m2;
      dof += st[m].n - 1;
    }
    if (dof >= params_.drainage.learn_scatter_min_dof) {
      params_.filter.visit_var_floor_pct2[m] = std::max(0.0, m2 / dof - anchor_var);
    }
  }
}

void Scheduler::learn_innovation_scatter(const std::string& id, const FilterUpdate& u,
                                         double now_s) {
  const double keep = 1.0 - 1.0 / std::max(1, params_.filter.scatter_window);
  const double gate = params_.filter.gate_sigma;
  // Each modality's innovation, an outlier clipped at the gate's width (a wild reading
  // widens the scatter, it does not own it).
  std::array<double, 3> nu{}, s2{};
  int scored = 0;
  for (std::size_t m = 0; m < 3; ++m) {
    if (!u.scored[m] || !std::isfinite(u.nu[m]) || !std::isfinite(u.state_var[m])) continue;
    s2[m] = u.state_var[m] + u.r[m];
    const double lim = gate * std::sqrt(std::max(s2[m], 0.0));
    nu[m] = std::clamp(u.nu[m], -lim, lim);
    ++scored;
  }
  // nu_m = e_m - e_a: the sensor's own error less the state's. E[nu_m nu_n] (m != n) is the
  // state's error variance, whatever the filter claims it is, so nu_m^2 less the mean of
  // nu_m nu_n over the other modalities estimates r_m without trusting H P H^T (a container
  // whose water balance is far better or worse than its variance says would otherwise hide
  // or invent scatter). Weighed by 1/s2^2, the estimate's inverse variance: a visit whose
  // biases were still unknown says little.
  if (scored < 2) return;
  auto& rows = innovation_[id];
  for (std::size_t m = 0; m < 3; ++m) {
    if (s2[m] <= 0.0) continue;
    double cross = 0.0;
    int n = 0;
    for (std::size_t k = 0; k < 3; ++k) {
      if (k == m || s2[k] <= 0.0) continue;
      cross += nu[m] * nu[k];
      ++n;
    }
    const double x = nu[m] * nu[m] - cross / n;
    const double w = 1.0 / std::max(s2[m] * s2[m], 1e-6);
    InnovationScatterRow& st = rows[m];
    st.container_id = id;
    st.modality = static_cast<int>(m);
    ++st.n;
    st.weight = keep * st.weight + w;
    st.sum = keep * st.sum + w * x;
    st.time_s = now_s;
    store_.save_innovation_scatter(st);
  }
}

void Scheduler::learn_process_noise(const common::ContainerSpec& spec, const FilterUpdate& u,
                                   double days, double q_used) {
  // As learn_innovation_scatter: nu_m = e_m - e_a, so E[nu_m nu_n] (m != n) is what the
  // state's error really was (plus the covariance of the two biases' errors, which the
  // filter's H_m P H_n^T claims too). The excess of the product over that claim is process
  // noise the balance did not grow by; added to what it did grow by (q_used x days), one
  // sample of q x days, in mm^2.
  const double k = 100.0 / spec.taw_mm();
  const double gate = params_.filter.gate_sigma;
  std::array<double, 3> nu{}, s2{};
  std::array<bool, 3> ok{};
  for (std::size_t m = 0; m < 3; ++m) {
    if (!u.scored[m] || !std::isfinite(u.nu[m]) || !std::isfinite(u.state_var[m])) continue;
    s2[m] = u.state_var[m] + u.r[m];
    if (!(s2[m] > 0.0)) continue;
    const double lim = gate * std::sqrt(s2[m]);
    nu[m] = std::clamp(u.nu[m], -lim, lim);
    ok[m] = true;
  }
  static constexpr std::array<std::array<std::size_t, 2>, 3> kPairs{{{0, 1}, {0, 2}, {1, 2}}};
  double y = 0.0, var = 0.0;
  int pairs = 0;
  for (std::size_t p = 0; p < 3; ++p) {
    const auto [m, n] = kPairs[p];
    if (!ok[m] || !ok[n] || !std::isfinite(u.pair_state_cov[p])) continue;
    y += (nu[m] * nu[n] - u.pair_state_cov[p]) / (k * k) + q_used * days;
    // Var of a product of two jointly Gaussian errors: s_m s_n + cov^2 (pp^4), in mm^4.
    var += (s2[m] * s2[n] + u.pair_state_cov[p] * u.pair_state_cov[p]) / std::pow(k, 4);
    ++pairs;
  }
  if (pairs == 0) return;
  y /= pairs;
  var /= pairs;
  const double w = 1.0 / std::max(var, 1e-9);
  if (!process_noise_.add(days, y, w)) return;
  store_.set_meta("process_noise", process_noise_.to_json());
  ProcessNoiseLearner& own = own_process_noise_.at(spec.id);
  own.add(days, y, w);
  store_.set_meta("process_noise/" + spec.id, own.to_json());
  for (auto& [id, belief] : beliefs_) belief.set_process_noise(process_noise_of(id));
}

double Scheduler::process_noise_of(const std::string& id) const {
  const double pooled = process_noise_.value();
  const auto it = own_process_noise_.find(id);
  if (!params_.process_noise.learn || it == own_process_noise_.end() ||
      it->second.samples() < params_.process_noise.container_min_visits) {
    return pooled;
  }
  return std::max(pooled, it->second.value());
}

FilterParams Scheduler::filter_params_for(const std::string& id) const {
  FilterParams fp = params_.filter;
  if (!fp.learn_scatter) return fp;
  const auto it = innovation_.find(id);
  if (it == innovation_.end()) return fp;
  for (std::size_t m = 0; m < 3; ++m) {
    const InnovationScatterRow& st = it->second[m];
    if (st.n < fp.scatter_min_visits || !(st.weight > 0.0)) continue;
    fp.visit_var_floor_pct2[m] = std::max(fp.visit_var_floor_pct2[m], st.sum / st.weight);
  }
  return fp;
}

const char* to_string(Scheduler::DrainageIntake i) {
  switch (i) {
    case Scheduler::DrainageIntake::Applied: return "applied";
    case Scheduler::DrainageIntake::Waiting: return "waiting";
    case Scheduler::DrainageIntake::Duplicate: return "duplicate";
    case Scheduler::DrainageIntake::UnknownCommand: return "unknown_command";
    case Scheduler::DrainageIntake::BadValue: return "bad_value";
    case Scheduler::DrainageIntake::Disabled: return "disabled";
  }
  return "unknown";
}

const char* to_string(Scheduler::IrrigationIntake i) {
  switch (i) {
    case Scheduler::IrrigationIntake::Applied: return "applied";
    case Scheduler::IrrigationIntake::Recorded: return "recorded";
    case Scheduler::IrrigationIntake::Duplicate: return "duplicate";
    case Scheduler::IrrigationIntake::UnknownCommand: return "unknown_command";
    case Scheduler::IrrigationIntake::BadVolume: return "bad_volume";
  }
  return "unknown";
}

void Scheduler::begin_visit(const std::string& visit_id, const std::string& container_id,
                            double now_s) {
  store_.begin_visit({visit_id, container_id, now_s, -1, "running", ""});
  operator_visit_started(visit_id, container_id);
}

void Scheduler::end_visit(const std::string& visit_id, const std::string& container_id,
                          double now_s, const std::string& outcome, const std::string& reason,
                          bool counted) {
  store_.end_visit(visit_id, now_s, outcome, reason);
  operator_visit_ended(visit_id, outcome, reason);
  if (!counted) return;
  auto& r = rows_.at(container_id);
  r.last_visit_s = now_s;
  ++r.visits;
  persist(container_id);
}

void Scheduler::set_location(const std::string& container_id, const std::string& location) {
  rows_.at(container_id).location = location;
  persist(container_id);
}

void Scheduler::persist_refit(common::Texture t) {
  const auto i = static_cast<std::size_t>(t);
  using Row = std::tuple<const char*, const char*, const probe::LineBelief*>;
  for (const auto& [tex, name, b] : {Row{common::texture_name(t), "feel", &refits_.feel[i]},
                                     Row{common::texture_name(t), "appearance", &refits_.appearance[i]},
                                     Row{"all", "feel", &refits_.feel_shift},
                                     Row{"all", "appearance", &refits_.appearance_shift}}) {
    if (b->j00 <= 0.0) continue;
    store_.save_refit({tex, name, b->j00, b->j01, b->j11, b->h0, b->h1, b->updates,
                       b->residual2_sum, b->anchor2_sum, b->time_s});
  }
}

void Scheduler::persist(const std::string& id) {
  auto& r = rows_.at(id);
  r.water = beliefs_.at(id).state();
  store_.save_container(r);
}

}  // namespace iwm::scheduler
