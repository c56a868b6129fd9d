#include "iwm/scheduler/season.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <vector>
#include <nlohmann/json.hpp>

#include "iwm/common/config.hpp"
#include "iwm/scheduler/sensing_chain.hpp"
#include "iwm/sim/config.hpp"

namespace iwm::scheduler {

namespace {

// What a visit measured, stored as the scheduler node stores the topics' samples (the keys
// `calibrate` reads).
void store_measurements(Store& store, const std::string& vid, double now, const VisitFindings& f) {
  if (f.surface) {
    const auto& s = *f.surface;
    const nlohmann::json j{{"status", s.status},           {"reason", s.reason},
                           {"inliers", s.inliers},         {"soil_lightness", s.lightness},
                           {"soil_chroma", s.chroma},      {"reference_lightness", s.reference_lightness},
                           {"soil_pixels", s.soil_pixels}};
    store.add_measurement(vid, "soil_surface", vid + "/capture", s.status, now, j.dump());
  }
  if (f.sample) {
    const auto& s = *f.sample;
    const nlohmann::json j{{"status", s.status},
                           {"reason", s.reason},
                           {"final_force_n", s.final_force_n},
                           {"peak_force_n", s.peak_force_n},
                           {"insertion_depth_m", s.depth_m},
                           {"settling_time_s", s.settling_time_s},
                           {"compliance_m_per_n", s.compliance_m_per_n},
                           {"soil_compliance_m_per_n", s.soil_compliance_m_per_n}};
    store.add_measurement(vid, "sample", vid + "/sample", s.status, now, j.dump());
  }
  if (f.probe) {
    const auto& p = *f.probe;
    const nlohmann::json j{{"quality", p.quality}, {"reason", p.reason},
                           {"raw", p.raw},         {"resistance_ohm", p.resistance_ohm},
                           {"vwc", p.vwc},         {"vwc_std", p.vwc_std},
                           {"temperature_c", p.temperature_c},
                           {"temperature_measured", p.temperature_measured}};
    store.add_measurement(vid, "probe", vid + "/probe", p.quality, now, j.dump());
  }
}

double travel_km(const common::Greenhouse& gh, const std::string& id) {
  const auto* c = gh.find(id);
  const auto it = gh.layout.slots.find(c->slot);
  if (it == gh.layout.slots.end()) return 0.0;
  return 2.0 * (it->second - gh.layout.workstation).norm() / 1000.0;
}

}  // namespace

SeasonResult simulate_season(const SeasonOptions& o, const SchedulerParams& base) {
  if ((!o.greenhouse_from_config && o.containers <= 0) || !(o.days > 0) || !(o.step_s > 0)) {
    throw std::invalid_argument("simulate_season: containers, days and step must be positive");
  }
  const std::string config_file =
      o.config_file.empty() ? common::config_dir() + "/iwm.yaml" : o.config_file;
  const common::Greenhouse gh = o.greenhouse_from_config
                                    ? common::load_greenhouse(config_file)
                                    : common::make_greenhouse(o.containers, o.seed);
  // The world from the config's sim section (soil, crop, weather, physics: the robustness
  // worlds too), its mean ETo from the options.
  const common::Params sim_section = sim::sim_schema().load_file(config_file);
  sim::WorldParams wp = sim::world_params_from(sim_section);
  // The workstation's drain gauge, as the sim node reads it in the graph.
  const sim::DrainGaugeParams gauge = sim::service_params_from(sim_section).drain_gauge;
  SchedulerParams params = base;
  if (o.eto_mm_per_day) {
    wp.eto_mm_per_day = *o.eto_mm_per_day;
    wp.climate.enabled = false;
    params.water.eto_mm_per_day = *o.eto_mm_per_day;
    params.climate.enabled = false;
  }
  if (!wp.climate.enabled) params.climate.enabled = false;  // no station without a climate
  sim::World world(gh, wp, o.seed);
  const auto service = sim::service_params_from(sim::sim_schema().load_file(config_file));
  double next_station_s = std::ceil(world.now_s() / service.station_period_s) *
                          service.station_period_s;
  double next_forecast_s = world.now_s();
  // The greenhouse's climate station and forecast, as the sim node publishes them.
  const auto feed_climate = [&](Scheduler& s, double now) {
    if (!params.climate.enabled) return;
    for (; next_station_s <= now; next_station_s += service.station_period_s) {
      const auto c = world.climate().measure(
          next_station_s,
          static_cast<std::uint64_t>(std::llround(next_station_s / service.station_period_s)));
      s.offer_climate({c.t_s, c.air_temperature_c, c.relative_humidity_pct,
                       c.solar_radiation_w_m2, c.air_speed_m_s});
    }
    if (now >= next_forecast_s) {
      const double issued = std::floor(now / 3600.0) * 3600.0;
      std::vector<ClimateObs> hours;
      for (const auto& c : world.climate().hourly_forecast(issued, service.forecast_hours)) {
        hours.push_back({c.t_s, c.air_temperature_c, c.relative_humidity_pct,
                         c.solar_radiation_w_m2, c.air_speed_m_s});
      }
      s.set_climate_forecast(issued, hours);
      next_forecast_s = issued + service.forecast_period_h * 3600.0;
    }
  };
  Store store(o.database.empty() ? ":memory:" : o.database);
  Scheduler sched(gh, params, store);
  // The planner senses through the workstation's own code (camera, perception, arm, probe).
  std::unique_ptr<SensingChain> chain;
  if (o.policy == "planner") chain = std::make_unique<SensingChain>(config_file, o.seed);
  std::vector<truth_score::Pair> pairs;  // every assessment with the world's truth then
  std::map<std::string, int> visits_of;
  std::ofstream pairs_out, refs_out;
  if (!o.references_csv.empty()) {
    refs_out.open(o.references_csv);
    if (!refs_out) throw std::runtime_error("cannot write " + o.references_csv);
    refs_out << "container_id,time_s,vwc\n";
    refs_out.precision(10);
  }
  if (!o.pairs_csv.empty()) {
    pairs_out.open(o.pairs_csv);
    if (!pairs_out) throw std::runtime_error("cannot write " + o.pairs_csv);
    pairs_out << "t_s,container_id,texture,visit_number,true_aw_pct,aw_pct,sigma_pct,confidence,"
                 "band,probe_pct,feel_pct,appearance_pct,prior_pct,true_vwc,probe_vwc\n";
  }

  SeasonResult r;
  r.policy = o.policy;
  r.climate = params.climate.enabled;
  r.containers = static_cast<int>(gh.containers.size());
  const double end = world.now_s() + o.days * 86400.0;
  double busy_until = world.now_s();
  double next_timer = world.now_s();
  int serial = 0;
  double se = 0;
  int n_assessed = 0;
  // Timer depth: generous enough for the peak crop demand over one interval (as a grower sets
  // a fixed schedule so the hottest week does not stress the plants).
  const double timer_mm = params.timer_volume_mm > 0
                              ? params.timer_volume_mm
                              : 1.3 * 1.05 * params.water.eto_mm_per_day *
                                    params.timer_interval_s / 86400.0;

  while (world.now_s() < end) {
    const double now = world.now_s();
    if (o.policy == "planner") {
      feed_climate(sched, now);
      sched.advance(now);
      if (now >= busy_until) {
        if (auto id = sched.due_now(now)) {
          const auto& spec = *gh.find(*id);
          const std::string vid = "v" + std::to_string(++serial);
          sched.begin_visit(vid, *id, now);
          world.set_at_workstation(*id, true);  // this visit's light and insertion spot
          const auto truth = world.truth(*id);
          const VisitFindings f = chain->sense(truth, spec, params.visit, serial);
          if (refs_out) refs_out << *id << ',' << now << ',' << truth.vwc << '\n';
          store_measurements(store, vid, now, f);
          const VisitRecord rec = sched.assess_and_decide(vid, *id, f, now);
          se += std::pow(rec.assessment.available_water_pct - truth.available_water_pct, 2);
          ++n_assessed;
          if (rec.assessment.valid) {
            truth_score::Pair p;
            p.a.container_id = *id;
            p.a.texture = truth.texture;
            p.a.visit_id = vid;
            p.a.t_s = now;
            p.a.aw_pct = rec.assessment.available_water_pct;
            p.a.sigma_pct = rec.assessment.sigma_pct;
            p.a.confidence = rec.assessment.confidence;
            p.a.band = rec.assessment.band;
            for (const auto& m : rec.assessment.modalities) {
              p.a.modalities[m.modality] = {m.valid, m.available_water_pct, m.sigma_pct};
            }
            p.truth = {now, truth.available_water_pct, truth.vwc};
            p.visit_number = ++visits_of[*id];
            if (pairs_out) {
              auto v = [](const truth_score::ModalityValue* m) {
                return m != nullptr && m->valid ? std::to_string(m->aw_pct) : std::string();
              };
              auto mod = [&](const char* k) {
                const auto it = p.a.modalities.find(k);
                return v(it == p.a.modalities.end() ? nullptr : &it->second);
              };
              pairs_out << now << ',' << *id << ',' << p.a.texture << ',' << p.visit_number << ','
                        << truth.available_water_pct << ',' << p.a.aw_pct << ','
                        << p.a.sigma_pct << ',' << p.a.confidence << ',' << p.a.band << ','
                        << mod("probe") << ',' << mod("feel") << ',' << mod("appearance") << ','
                        << mod("prior") << ',' << truth.vwc << ','
                        << (f.probe ? f.probe->vwc : 0.0) << '\n';
            }
            pairs.push_back(std::move(p));
          }
          if (rec.decision.volume_l > 0) {
            const std::string cmd = vid + "/irrigate";
            const sim::IrrigationResult ir = world.apply_irrigation(*id, rec.decision.volume_l);
            store.upsert_irrigation({cmd, vid, *id, rec.decision.volume_l, "commanded", "", now});
            sched.record_irrigation({cmd, vid, *id, rec.decision.volume_l, "applied", "", now});
            if (gauge.enabled) {
              sched.record_drainage({cmd, *id, sim::drain_gauge_reading(ir.drained_l, cmd, o.seed, gauge),
                                     gauge.sigma_l, false, now});
            }
            ++r.irrigations;
          }
          world.set_at_workstation(*id, false);
          sched.end_visit(vid, *id, now, "completed", "");
          ++r.visits;
          r.ugv_km += travel_km(gh, *id);
          busy_until = now + sched.visit_duration_s(*id);
        }
      }
    } else if (o.policy == "timer") {
      if (now >= next_timer) {
        for (const auto& c : gh.containers) {
          world.apply_irrigation(c.id, c.litres_for_mm(timer_mm));
          ++r.irrigations;
        }
        next_timer += params.timer_interval_s;
      }
    } else if (o.policy == "oracle") {
      if (now >= busy_until) {
        // The most depleted container past the trigger, refilled exactly.
        const sim::ContainerTruth* pick = nullptr;
        std::vector<sim::ContainerTruth> truths = world.truths();
        double worst = 0;
        for (const auto& t : truths) {
          const double frac = t.depletion_mm / t.raw_mm;
          if (frac >= o.oracle_margin_raw_frac && frac > worst) {
            worst = frac;
            pick = &t;
          }
        }
        if (pick != nullptr) {
          const auto& spec = *gh.find(pick->container_id);
          world.apply_irrigation(pick->container_id, spec.litres_for_mm(pick->depletion_mm));
          ++r.irrigations;
          ++r.visits;
          r.ugv_km += travel_km(gh, pick->container_id);
          busy_until = now + sched.visit_duration_s(pick->container_id);
        }
      }
    } else {
      throw std::invalid_argument("unknown policy '" + o.policy + "' (planner, timer, oracle)");
    }
    world.step(std::min(o.step_s, end - now));
    for (const auto& t : world.truths()) {
      r.min_available_water_pct = std::min(r.min_available_water_pct, t.available_water_pct);
    }
  }
  {
    const double t0 = end - o.days * 86400.0;
    r.eto_mm_per_day = world.eto_between(t0, end) / o.days;
  }
  const auto totals = world.totals();
  r.water_l = totals.water_applied_l;
  r.stress_days = totals.stress_days;
  r.drainage_l = totals.drained_l;
  r.assessment_rmse_pct = n_assessed > 0 ? std::sqrt(se / n_assessed) : 0.0;
  if (chain) r.sensing = chain->stats();
  r.truth = truth_score::score(pairs, n_assessed);
  return r;
}

}  // namespace iwm::scheduler
