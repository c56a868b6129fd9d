#include "iwm/scheduler/season.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <vector>
#include <nlohmann/json.hpp>

#include "iwm/common/config.hpp"
#include "iwm/scheduler/sensing_chain.hpp"
#include "iwm/scheduler/visit_queue.hpp"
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

// The workstations and UGVs of a season. One workstation: the layout's. Several: spread
// evenly along the rows (x) at the layout workstation's y, each container served by the
// nearest. A visit holds a UGV for the trip both ways and the service, and its workstation for
// the service from the UGV's arrival; in this simulation the visit's sensing, decision and
// irrigation happen when it is dispatched (as with one UGV before).
class Fleet {
 public:
  Fleet(const common::Greenhouse& gh, int ugvs, int workstations, double speed_m_s,
        double service_s)
      : speed_(speed_m_s), service_(service_s), ugv_free_(static_cast<std::size_t>(ugvs), -1e300),
        ws_free_(static_cast<std::size_t>(workstations), -1e300) {
    if (workstations == 1) {
      ws_.push_back(gh.layout.workstation);
    } else {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (const auto& [name, xy] : gh.layout.slots) {
        lo = std::min(lo, xy.x());
        hi = std::max(hi, xy.x());
      }
      if (!std::isfinite(lo)) lo = hi = gh.layout.workstation.x();
      for (int k = 0; k < workstations; ++k) {
        ws_.push_back({lo + (k + 0.5) * (hi - lo) / workstations, gh.layout.workstation.y()});
      }
    }
    for (const auto& c : gh.containers) {
      const auto it = gh.layout.slots.find(c.slot);
      int best = 0;
      double d = 0.0;
      if (it != gh.layout.slots.end()) {
        d = std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < ws_.size(); ++k) {
          const double dk = (it->second - ws_[k]).norm();
          if (dk < d) {
            d = dk;
            best = static_cast<int>(k);
          }
        }
      }
      ws_of_[c.id] = best;
      one_way_m_[c.id] = d;
      max_trip_s_.resize(ws_.size(), 0.0);
      max_trip_s_[static_cast<std::size_t>(best)] =
          std::max(max_trip_s_[static_cast<std::size_t>(best)], d / speed_);
    }
  }
  int workstations() const { return static_cast<int>(ws_.size()); }
  int workstation_of(const std::string& id) const { return ws_of_.at(id); }
  double trip_s(const std::string& id) const { return one_way_m_.at(id) / speed_; }
  double visit_s(const std::string& id) const { return 2.0 * trip_s(id) + service_; }
  double km(const std::string& id) const { return 2.0 * one_way_m_.at(id) / 1000.0; }
  /// A UGV free at `now` (index), or -1.
  int free_ugv(double now) const {
    for (std::size_t k = 0; k < ugv_free_.size(); ++k) {
      if (ugv_free_[k] <= now) return static_cast<int>(k);
    }
    return -1;
  }
  /// The container's workstation is free when a UGV dispatched now would arrive with it.
  bool station_ready(const std::string& id, double now) const {
    return ws_free_[static_cast<std::size_t>(workstation_of(id))] <= now + trip_s(id);
  }
  /// Whether any container's workstation could be ready (station_ready for one of them): else
  /// a look for a due container is no use.
  bool any_station_ready(double now) const {
    for (std::size_t k = 0; k < ws_free_.size(); ++k) {
      if (k < max_trip_s_.size() && ws_free_[k] <= now + max_trip_s_[k]) return true;
    }
    return false;
  }
  void dispatch(int ugv, const std::string& id, double now) {
    ugv_free_[static_cast<std::size_t>(ugv)] = now + visit_s(id);
    ws_free_[static_cast<std::size_t>(workstation_of(id))] = now + trip_s(id) + service_;
  }
  /// Seconds between visits one workstation can take with visits of `visit_s`: its service,
  /// or its share of the UGVs' trips when they are the limit.
  double visit_period_s(double visit_s) const {
    const double ugvs_per_station =
        static_cast<double>(ugv_free_.size()) / static_cast<double>(ws_.size());
    return std::max(service_, visit_s / ugvs_per_station);
  }

 private:
  double speed_, service_;
  std::vector<Eigen::Vector2d> ws_;
  std::map<std::string, int> ws_of_;
  std::map<std::string, double> one_way_m_;
  std::vector<double> max_trip_s_;  ///< per workstation: its farthest container's trip
  std::vector<double> ugv_free_, ws_free_;
};

}  // namespace

SeasonResult simulate_season(const SeasonOptions& o, const SchedulerParams& base) {
  if ((!o.greenhouse_from_config && o.containers <= 0) || !(o.days > 0) || !(o.step_s > 0) ||
      o.ugvs <= 0 || o.workstations <= 0) {
    throw std::invalid_argument(
        "simulate_season: containers, days, step, ugvs and workstations must be positive");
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
  if (o.plants_grow) wp.plant.enabled = *o.plants_grow;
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
      s.offer_climate({c.t_s, c.air_temperature_c, c.relative_humidity_pct, c.solar_radiation_w_m2,
                       c.air_speed_m_s});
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
  if (o.policy == "planner") {
    const int shared = o.shared_geometries.value_or(
        static_cast<int>(gh.containers.size()) > SeasonOptions::kOwnGeometriesUpTo
            ? SeasonOptions::kAutoSharedGeometries
            : 0);
    chain = std::make_unique<SensingChain>(config_file, o.seed, shared);
  }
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
  r.ugvs = o.ugvs;
  r.workstations = o.workstations;
  const double end = world.now_s() + o.days * 86400.0;
  double next_timer = world.now_s();
  int serial = 0;
  double se = 0;
  int n_assessed = 0;
  // Timer depth: generous enough for the peak crop demand over one interval (as a grower sets
  // a fixed schedule so the hottest week does not stress the plants).
  const double timer_mm = params.timer_volume_mm > 0 ? params.timer_volume_mm
                                                     : 1.3 * 1.05 * params.water.eto_mm_per_day *
                                                           params.timer_interval_s / 86400.0;
  Fleet fleet(gh, o.ugvs, o.workstations, params.ugv_speed_m_s, params.planner.service_s);
  // The queue's pace: the longest visit (so that a queue of far containers is not late).
  double longest_visit_s = 0.0;
  for (const auto& c : gh.containers)
    longest_visit_s = std::max(longest_visit_s, fleet.visit_s(c.id));
  // Visits start on the simulation's steps: a UGV or workstation free mid-step waits for the
  // next one.
  const auto on_steps = [&](double s) { return std::ceil(s / o.step_s - 1e-9) * o.step_s; };
  const double period_s = on_steps(fleet.visit_period_s(on_steps(longest_visit_s)));
  // A container is at risk when the fleet's queue, earliest deadline first, cannot reach it
  // before it reaches RAW (planner: its belief's mean; oracle: the truth). One record per
  // episode, closed by its next visit.
  std::set<std::string> open_risk;
  const auto flag = [&](const std::string& id, double now, double reaches_s, double start_s) {
    if (open_risk.insert(id).second) r.at_risk.push_back({id, now, reaches_s, start_s});
  };
  // The queue counts the visits of the next three days (visit_queue.hpp).
  const double horizon_s = 3 * 86400.0;
  const auto workstation_of = [&](const std::string& id) { return fleet.workstation_of(id); };
  // The oracle's: the truth reaching RAW.
  const auto check_risk =
      [&](const std::function<std::pair<double, double>(std::size_t)>& deadline_of, double now) {
        std::vector<std::vector<QueueDeadline>> groups(
            static_cast<std::size_t>(fleet.workstations()));
        for (std::size_t i = 0; i < gh.containers.size(); ++i) {
          const auto [first, interval] = deadline_of(i);
          push_rounds(groups[static_cast<std::size_t>(fleet.workstation_of(gh.containers[i].id))],
                      i, first, interval, now, horizon_s, o.step_s);
        }
        for (auto& g : groups) {
          std::vector<LateVisit> late;
          edf_slack(g, now, period_s, &late);
          for (const auto& l : late) flag(gh.containers[l.index].id, now, l.deadline_s, l.start_s);
        }
      };
  double next_risk_check = world.now_s();
  const auto visit_planner = [&](const std::string& id, double now) {
    const auto& spec = *gh.find(id);
    const std::string vid = "v" + std::to_string(++serial);
    sched.begin_visit(vid, id, now);
    world.set_at_workstation(id, true);  // this visit's light and insertion spot
    const auto truth = world.truth(id);
    const VisitFindings f = chain->sense(truth, spec, params.visit, serial);
    if (refs_out) refs_out << id << ',' << now << ',' << truth.vwc << '\n';
    store_measurements(store, vid, now, f);
    if (params.visit.views > 1) {
      if (const auto c = chain->canopy(truth, serial)) {
        sched.record_canopy(id, vid, c->cover_frac, c->height_m,
                            static_cast<unsigned>(params.visit.views), now);
      }
    }
    const VisitRecord rec = sched.assess_and_decide(vid, id, f, now);
    se += std::pow(rec.assessment.available_water_pct - truth.available_water_pct, 2);
    ++n_assessed;
    if (rec.assessment.valid) {
      truth_score::Pair p;
      p.a.container_id = id;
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
      p.visit_number = ++visits_of[id];
      if (pairs_out) {
        auto v = [](const truth_score::ModalityValue* m) {
          return m != nullptr && m->valid ? std::to_string(m->aw_pct) : std::string();
        };
        auto mod = [&](const char* k) {
          const auto it = p.a.modalities.find(k);
          return v(it == p.a.modalities.end() ? nullptr : &it->second);
        };
        pairs_out << now << ',' << id << ',' << p.a.texture << ',' << p.visit_number << ','
                  << truth.available_water_pct << ',' << p.a.aw_pct << ',' << p.a.sigma_pct << ','
                  << p.a.confidence << ',' << p.a.band << ',' << mod("probe") << ',' << mod("feel")
                  << ',' << mod("appearance") << ',' << mod("prior") << ',' << truth.vwc << ','
                  << (f.probe ? f.probe->vwc : 0.0) << '\n';
      }
      pairs.push_back(std::move(p));
    }
    if (rec.decision.volume_l > 0) {
      const std::string cmd = vid + "/irrigate";
      const sim::IrrigationResult ir = world.apply_irrigation(id, rec.decision.volume_l);
      store.upsert_irrigation({cmd, vid, id, rec.decision.volume_l, "commanded", "", now});
      sched.record_irrigation({cmd, vid, id, rec.decision.volume_l, "applied", "", now});
      if (gauge.enabled) {
        sched.record_drainage({cmd, id, sim::drain_gauge_reading(ir.drained_l, cmd, o.seed, gauge),
                               gauge.sigma_l, false, now});
      }
      ++r.irrigations;
    }
    world.set_at_workstation(id, false);
    sched.end_visit(vid, id, now, "completed", "");
    ++r.visits;
    r.ugv_km += fleet.km(id);
  };
  // The oracle knows each container's true ET: its crop coefficient and own factor now, and
  // the world's ET0 of the coming hours (kEtoHours of them, then their mean rate).
  constexpr int kEtoHours = 72;
  std::vector<double> eto_cum(kEtoHours + 1, 0.0);  // mm of ET0 from now to now + h hours
  const auto oracle_deadline = [&](const sim::ContainerTruth& t, double now, double raw_frac) {
    const double left = raw_frac * t.raw_mm - t.depletion_mm;
    if (left <= 0.0) return now;
    const double per_eto = t.kc * t.et_factor;  // mm of ETc per mm of ET0 below RAW
    if (!(per_eto > 0.0)) return std::numeric_limits<double>::infinity();
    const double need = left / per_eto;
    const auto it = std::lower_bound(eto_cum.begin(), eto_cum.end(), need);
    if (it == eto_cum.end()) {
      const double rate = eto_cum.back() / (kEtoHours * 3600.0);
      return rate > 0.0 ? now + kEtoHours * 3600.0 + (need - eto_cum.back()) / rate
                        : std::numeric_limits<double>::infinity();
    }
    const auto h = static_cast<std::size_t>(it - eto_cum.begin());
    if (h == 0) return now;
    const double in_hour = eto_cum[h] - eto_cum[h - 1];
    const double frac = in_hour > 0.0 ? (need - eto_cum[h - 1]) / in_hour : 0.0;
    return now + (static_cast<double>(h - 1) + frac) * 3600.0;
  };
  const auto oracle_interval = [&](const sim::ContainerTruth& t, double raw_frac) {
    const double mm_per_s = t.kc * t.et_factor * eto_cum.back() / (kEtoHours * 3600.0);
    return mm_per_s > 0.0 ? raw_frac * t.raw_mm / mm_per_s : 0.0;
  };

  double next_water_log = world.now_s();
  while (world.now_s() < end) {
    const double now = world.now_s();
    if (o.policy == "planner") {
      feed_climate(sched, now);
      sched.advance(now);
      if (!o.database.empty() && now >= next_water_log) {
        // The belief every 6 simulated hours in a saved database (as the node logs it), for
        // the report's and the dashboard's charts.
        for (const auto& c : gh.containers) {
          const auto& b = sched.belief(c.id);
          store.add_water_sample(c.id, {now, b.state().depletion_mm, b.sigma_mm()});
        }
        next_water_log = now + 6 * 3600.0;
      }
      for (int u = fleet.free_ugv(now); u >= 0 && fleet.any_station_ready(now);
           u = fleet.free_ugv(now)) {
        const auto id =
            sched.due_now(now, [&](const std::string& c) { return fleet.station_ready(c, now); });
        if (!id) break;
        fleet.dispatch(u, *id, now);
        open_risk.erase(*id);
        visit_planner(*id, now);
      }
      if (now >= next_risk_check) {  // the belief's mean reaching RAW out of the queue's reach
        for (const auto& a : sched.at_risk(now, period_s, horizon_s, workstation_of)) {
          flag(a.container_id, now, a.reaches_raw_s, a.earliest_visit_s);
        }
        next_risk_check = now + 3600.0;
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
      // Knows the truth: each container refilled exactly, as late as the fleet allows. Its
      // deadline is when it reaches the margin below RAW at its true ET rate; per workstation,
      // earliest deadline first, the first one starts when waiting another step would make one
      // of them late (or its own deadline is within the step).
      const std::vector<sim::ContainerTruth> truths = world.truths();
      for (int h = 0; h < kEtoHours; ++h) {
        eto_cum[static_cast<std::size_t>(h) + 1] =
            eto_cum[static_cast<std::size_t>(h)] +
            world.eto_between(now + h * 3600.0, now + (h + 1) * 3600.0);
      }
      std::vector<std::vector<QueueDeadline>> groups(
          static_cast<std::size_t>(fleet.workstations()));
      for (std::size_t i = 0; i < truths.size(); ++i) {
        const auto& t = truths[i];
        push_rounds(groups[static_cast<std::size_t>(fleet.workstation_of(t.container_id))], i,
                    oracle_deadline(t, now, o.oracle_margin_raw_frac),
                    oracle_interval(t, o.oracle_margin_raw_frac), now, horizon_s, o.step_s,
                    t.depletion_mm / t.raw_mm);
      }
      if (now >= next_risk_check) {  // at risk: the truth's RAW itself out of the queue's reach
        check_risk(
            [&](std::size_t i) {
              return std::pair{oracle_deadline(truths[i], now, 1.0),
                               oracle_interval(truths[i], 1.0)};
            },
            now);
      }
      for (auto& g : groups) {
        const double slack = edf_slack(g, now, period_s, nullptr);
        if (g.empty() || slack > o.step_s) continue;  // it can wait another step
        const int u = fleet.free_ugv(now);
        const auto& t = truths[g.front().index];
        if (u < 0 || !fleet.station_ready(t.container_id, now) || t.depletion_mm <= 0.0) continue;
        const auto& spec = *gh.find(t.container_id);
        world.apply_irrigation(t.container_id, spec.litres_for_mm(t.depletion_mm));
        fleet.dispatch(u, t.container_id, now);
        open_risk.erase(t.container_id);
        ++r.irrigations;
        ++r.visits;
        r.ugv_km += fleet.km(t.container_id);
      }
      if (now >= next_risk_check) next_risk_check = now + 3600.0;
    } else {
      throw std::invalid_argument("unknown policy '" + o.policy + "' (planner, timer, oracle)");
    }
    const double dt = std::min(o.step_s, end - now);
    world.step(dt);
    r.min_available_water_pct = std::min(r.min_available_water_pct, world.min_available_water_pct());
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
  r.process_noise_mm2_per_day = sched.process_noise().value();
  r.truth = truth_score::score(pairs, n_assessed);
  return r;
}

}  // namespace iwm::scheduler
