#include "iwm/sim/sim_node.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <map>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "iwm/common/log.hpp"
#include "iwm/dds/convert.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/health.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm::sim {

namespace {

msg::SimTruth to_msg(const ContainerTruth& t, common::TimeNs stamp, std::uint64_t& seq) {
  msg::SimTruth m;
  m.container_id(t.container_id);
  m.header(dds::make_header(stamp, "greenhouse", seq));
  m.texture(t.texture);
  m.vwc(t.vwc);
  m.field_capacity(t.field_capacity);
  m.wilting_point(t.wilting_point);
  m.depletion_mm(t.depletion_mm);
  m.taw_mm(t.taw_mm);
  m.available_water_pct(t.available_water_pct);
  m.soil_stiffness_n_per_m(t.soil_stiffness_n_per_m);
  m.soil_reflectance(t.soil_reflectance);
  m.light_gain(t.light_gain);
  m.soil_temperature_c(t.soil_temperature_c);
  m.probe_resistance_ohm(t.probe_resistance_ohm);
  m.soil_surface_height_m(t.soil_surface_height_m);
  m.pot_height_m(t.pot_height_m);
  m.pot_top_diameter_m(t.pot_top_diameter_m);
  m.pot_bottom_diameter_m(t.pot_bottom_diameter_m);
  m.stone_depth_m(t.stone_depth_m);
  m.at_workstation(t.at_workstation);
  m.seed(t.seed);
  m.leaf_area_m2(t.leaf_area_m2);
  m.plant_height_m(t.plant_height_m);
  m.crop_coefficient(t.kc);
  return m;
}

std::set<std::string> split_ids(const std::string& s) {
  std::set<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.insert(item);
  }
  return out;
}

}  // namespace

struct SimNode::Impl {
  Impl(World w, SimNodeOptions o)
      : world(std::move(w)),
        options(std::move(o)),
        clock_driver(options.service.speedup),
        participant(dds::ParticipantOptions{options.domain, "iwm_sim", options.profile_file}),
        clock_writer(participant, dds::topics::kSimClock),
        truth_writer(participant, dds::topics::kSimTruth),
        climate_writer(participant, dds::topics::kClimate),
        forecast_writer(participant, dds::topics::kClimateForecast),
        drainage_writer(participant, dds::topics::kDrainage),
        status_reader(participant, dds::topics::kUgvStatus,
                      [this](const msg::UgvStatus& s) {
                        std::lock_guard<std::mutex> lock(inbox_mutex);
                        statuses.push_back(s);
                      }),
        event_reader(participant, dds::topics::kIrrigationEvent,
                     [this](const msg::IrrigationEvent& e) {
                       std::lock_guard<std::mutex> lock(inbox_mutex);
                       events.push_back(e);
                     }),
        health(participant) {
    dds::expect_matched(health, clock_writer, std::string("writer ") + dds::topics::kSimClock.name,
                        "iwm_scheduler");
    dds::expect_matched(health, status_reader,
                        std::string("reader ") + dds::topics::kUgvStatus.name, "iwm_ugv");
    health.rejects([this] { return rejects.load(); });
    health.counter("sim_day", [this] { return sim_day.load(); });
    health.counter("irrigations_applied", [this] { return double(applied.load()); });
    health.start();
  }

  void run() {
    using clock = std::chrono::steady_clock;
    const auto period = std::chrono::duration<double>(options.service.wall_period_s);
    auto last = clock::now();
    auto next = last;
    double since_clock = 1e9;
    double since_truth = 1e9;
    publish_truth(world.containers());
    while (running.load()) {
      next += std::chrono::duration_cast<clock::duration>(period);
      std::this_thread::sleep_until(next);
      const auto now = clock::now();
      // Bounded so a suspended process does not jump the world by hours.
      const double wall_dt = std::min(std::chrono::duration<double>(now - last).count(),
                                      5.0 * options.service.wall_period_s);
      last = now;
      if (now - next > std::chrono::seconds(1)) next = now;

      health.loop_tick(wall_dt * 1e3);
      std::set<std::string> dirty = handle_inputs();
      world.step(clock_driver.sim_dt(wall_dt));
      sim_day.store(common::to_seconds(world.now()) / 86400.0);

      since_clock += wall_dt;
      since_truth += wall_dt;
      if (since_clock >= 1.0 / options.service.clock_rate_hz) {
        since_clock = 0.0;
        msg::SimClock c;
        c.sim_time(dds::to_msg_time(world.now()));
        c.speedup(clock_driver.speedup());
        c.paused(clock_driver.paused());
        clock_writer.write(c);
      }
      if (world.params().climate.enabled) publish_climate();
      if (since_truth >= 1.0 / options.service.truth_rate_hz) {
        since_truth = 0.0;
        publish_truth(world.containers());
      } else if (!dirty.empty()) {
        publish_truth(std::vector<std::string>(dirty.begin(), dirty.end()));
      }
    }
  }

  std::set<std::string> handle_inputs() {
    std::vector<msg::UgvStatus> st;
    std::vector<msg::IrrigationEvent> ev;
    {
      std::lock_guard<std::mutex> lock(inbox_mutex);
      st.swap(statuses);
      ev.swap(events);
    }
    std::set<std::string> dirty;
    for (const auto& s : st) {
      // A container is at the workstation while a UGV holds it there (after a FETCH
      // succeeded, until a RETURN leaves); each UGV of a fleet by its latest status, so one
      // UGV's status says nothing of what another holds.
      ugv_at_workstation[s.ugv_id()] =
          s.location() == "workstation" ? split_ids(s.carrying()) : std::set<std::string>{};
      for (const auto& id : world.containers()) {
        bool at = false;
        for (const auto& [ugv, held] : ugv_at_workstation) at = at || held.count(id) != 0;
        if (world.truth(id).at_workstation != at) {
          world.set_at_workstation(id, at);
          dirty.insert(id);
          IWM_LOG_INFO("at_workstation", "container={} value={} ugv={} mission={}", id, at,
                       s.ugv_id(), s.mission_id());
        }
      }
    }
    for (const auto& e : ev) {
      if (e.status() != "applied") continue;
      if (!applied_commands.insert(e.command_id()).second) continue;
      if (!world.has(e.container_id())) {
        ++rejects;
        IWM_LOG_WARN("irrigation_ignored", "command={} reason=unknown container '{}'",
                     e.command_id(), e.container_id());
        continue;
      }
      if (!std::isfinite(e.volume_l()) || e.volume_l() < 0.0) {
        ++rejects;
        IWM_LOG_WARN("irrigation_ignored", "command={} reason=invalid volume {}", e.command_id(),
                     e.volume_l());
        continue;
      }
      const IrrigationResult r = world.apply_irrigation(e.container_id(), e.volume_l());
      ++applied;
      dirty.insert(e.container_id());
      IWM_LOG_INFO("irrigation_applied",
                   "command={} container={} volume_l={:.3f} drained_l={:.3f} "
                   "depletion_mm={:.2f}->{:.2f}",
                   e.command_id(), e.container_id(), r.applied_l, r.drained_l,
                   r.depletion_before_mm, r.depletion_after_mm);
      publish_drainage(e, r);
    }
    return dirty;
  }

  /// The drain gauge's reading of what this irrigation drained (the world knows; the gauge
  /// adds its noise and threshold).
  void publish_drainage(const msg::IrrigationEvent& e, const IrrigationResult& r) {
    const DrainGaugeParams& g = options.service.drain_gauge;
    if (!g.enabled) return;
    msg::DrainageSample d;
    d.command_id(e.command_id());
    d.header().stamp(dds::to_msg_time(world.now()));
    d.header().frame_id("workstation");
    d.header().seq(++drainage_seq);
    d.container_id(e.container_id());
    d.drained_l(drain_gauge_reading(r.drained_l, e.command_id(), options.service.seed, g));
    d.sigma_l(g.sigma_l);
    d.window_s(g.window_s);
    drainage_writer.write(d);
    IWM_LOG_INFO("drainage", "command={} container={} gauge_l={:.4f} (world {:.4f})",
                 e.command_id(), e.container_id(), d.drained_l(), r.drained_l);
  }

  /// The climate station's samples and the forecasts due since the last call (simulated time:
  /// at 600x a sample every wall second, a forecast every 18 s).
  void publish_climate() {
    const double now_s = common::to_seconds(world.now());
    const double period = options.service.station_period_s;
    if (next_station_s < 0.0) next_station_s = std::ceil(now_s / period) * period;
    int published = 0;
    while (next_station_s <= now_s && published < 16) {
      const ClimateState c = world.climate().measure(
          next_station_s, static_cast<std::uint64_t>(std::llround(next_station_s / period)));
      msg::ClimateSample m;
      m.station_id(kStation);
      m.header().stamp(dds::to_msg_time(common::from_seconds(next_station_s)));
      m.header().frame_id("greenhouse");
      m.header().seq(++climate_seq);
      m.air_temperature_c(c.air_temperature_c);
      m.relative_humidity_pct(c.relative_humidity_pct);
      m.solar_radiation_w_m2(c.solar_radiation_w_m2);
      m.air_speed_m_s(c.air_speed_m_s);
      climate_writer.write(m);
      next_station_s += period;
      ++published;
    }
    if (next_station_s <= now_s) next_station_s = std::ceil(now_s / period) * period;  // caught up
    const double fperiod = options.service.forecast_period_h * 3600.0;
    if (now_s >= next_forecast_s) {
      const double issued = std::floor(now_s / 3600.0) * 3600.0;
      msg::ClimateForecast f;
      f.station_id(kStation);
      f.header().stamp(dds::to_msg_time(common::from_seconds(issued)));
      f.header().frame_id("greenhouse");
      f.header().seq(++forecast_seq);
      for (const auto& c : world.climate().hourly_forecast(issued, options.service.forecast_hours)) {
        msg::ClimateHour h;
        h.start(dds::to_msg_time(common::from_seconds(c.t_s)));
        h.air_temperature_c(c.air_temperature_c);
        h.relative_humidity_pct(c.relative_humidity_pct);
        h.solar_radiation_w_m2(c.solar_radiation_w_m2);
        h.air_speed_m_s(c.air_speed_m_s);
        f.hours().push_back(h);
      }
      forecast_writer.write(f);
      next_forecast_s = issued + fperiod;
    }
  }

  void publish_truth(const std::vector<std::string>& ids) {
    const common::TimeNs stamp = world.now();
    for (const auto& id : ids) truth_writer.write(to_msg(world.truth(id), stamp, seq));
  }

  World world;
  SimNodeOptions options;
  SimClockDriver clock_driver;
  dds::Participant participant;
  dds::Writer<msg::SimClock> clock_writer;
  dds::Writer<msg::SimTruth> truth_writer;
  dds::Writer<msg::ClimateSample> climate_writer;
  dds::Writer<msg::ClimateForecast> forecast_writer;
  dds::Writer<msg::DrainageSample> drainage_writer;
  static constexpr const char* kStation = "greenhouse";
  double next_station_s = -1.0;
  double next_forecast_s = -1.0;
  std::uint64_t climate_seq = 0, forecast_seq = 0, drainage_seq = 0;
  std::mutex inbox_mutex;
  std::vector<msg::UgvStatus> statuses;
  std::vector<msg::IrrigationEvent> events;
  dds::Reader<msg::UgvStatus> status_reader;
  dds::Reader<msg::IrrigationEvent> event_reader;
  std::set<std::string> applied_commands;
  std::map<std::string, std::set<std::string>> ugv_at_workstation;  // per UGV: held there
  std::atomic<std::uint64_t> rejects{0};
  std::atomic<std::uint64_t> applied{0};
  std::atomic<double> sim_day{0.0};
  dds::HealthReporter health;  // after the endpoints it watches
  std::uint64_t seq = 0;
  std::atomic<bool> running{false};
  std::thread thread;
};

SimNode::SimNode(World world, SimNodeOptions options)
    : impl_(std::make_unique<Impl>(std::move(world), std::move(options))) {
  IWM_LOG_INFO("ready", "service={} containers={} speedup={}", "sim",
               impl_->world.containers().size(), impl_->options.service.speedup);
}

SimNode::~SimNode() { stop(); }

void SimNode::start() {
  if (impl_->running.exchange(true)) return;
  impl_->thread = std::thread([this] { impl_->run(); });
}

bool SimNode::restart_requested() const { return impl_->health.restart_requested(); }

void SimNode::stop() {
  if (!impl_ || !impl_->running.exchange(false)) return;
  if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace iwm::sim
