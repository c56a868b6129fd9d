#include "iwm/scheduler/scheduler_node.hpp"

#include "climate_convert.hpp"

#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <functional>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <utility>

#include "iwm/common/clock.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/dds/ros2.hpp"
#include "iwm/dds/convert.hpp"
#include "iwm/dds/health.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm::scheduler {

namespace t = iwm::dds::topics;
using Clock = std::chrono::steady_clock;

namespace {

double wall_s() {
  return std::chrono::duration<double>(Clock::now().time_since_epoch()).count();
}

// ---- msg -> visit events (the one place this service converts incoming samples)
MissionOutcome outcome_from(msg::MissionState s) {
  switch (s) {
    case msg::MissionState::MISSION_ACCEPTED: return MissionOutcome::Accepted;
    case msg::MissionState::MISSION_ACTIVE: return MissionOutcome::Active;
    case msg::MissionState::MISSION_SUCCEEDED: return MissionOutcome::Succeeded;
    case msg::MissionState::MISSION_FAILED: return MissionOutcome::Failed;
    case msg::MissionState::MISSION_REJECTED: return MissionOutcome::Rejected;
  }
  return MissionOutcome::Failed;
}

SurfaceEvent event_from(const msg::SoilSurface& s) {
  SurfaceEvent e;
  e.request_id = s.request_id();
  e.status = s.status();
  e.reason = s.reason();
  e.center = dds::from_msg(s.center());
  e.target = dds::from_msg(s.target());
  e.normal = Eigen::Vector3d(s.plane()[0], s.plane()[1], s.plane()[2]);
  if (!(e.normal.norm() > 0.5)) e.normal = Eigen::Vector3d::UnitZ();
  e.normal.normalize();
  e.lightness = s.soil_lightness();
  e.chroma = s.soil_chroma();
  e.reference_lightness = s.reference_lightness();
  e.soil_pixels = s.soil_pixels();
  e.inliers = s.inliers();
  e.approach_yaw_rad = std::isfinite(s.approach_yaw_rad()) ? s.approach_yaw_rad() : 0.0;
  return e;
}

SampleEvent event_from(const msg::SampleResult& r) {
  return {r.request_id(),        r.status(),           r.reason(),
          r.final_force_n(),     r.peak_force_n(),     r.insertion_depth_m(),
          r.compliance_m_per_n(), r.soil_compliance_m_per_n(), r.settling_time_s()};
}

ProbeEvent event_from(const msg::ProbeReading& p) {
  return {p.request_id(), p.quality(), p.reason(),    p.vwc(),
          p.vwc_std(),    p.raw(),     p.resistance_ohm(), p.temperature_c(),
          p.temperature_measured()};
}

const char* mission_kind_name(MissionKind k) {
  switch (k) {
    case MissionKind::Fetch: return "fetch";
    case MissionKind::Return: return "return";
    case MissionKind::Irrigate: return "irrigate";
  }
  return "?";
}

msg::MissionType mission_type(MissionKind k) {
  switch (k) {
    case MissionKind::Fetch: return msg::MissionType::MISSION_FETCH;
    case MissionKind::Return: return msg::MissionType::MISSION_RETURN;
    case MissionKind::Irrigate: return msg::MissionType::MISSION_IRRIGATE;
  }
  return msg::MissionType::MISSION_FETCH;
}

// A queue of visit events handed over by the DDS listener threads.
class EventQueue {
 public:
  void push(Event e) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back(std::move(e));
    }
    cv_.notify_one();
  }
  std::optional<Event> pop(std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!cv_.wait_for(lock, timeout, [this] { return !queue_.empty(); })) return std::nullopt;
    Event e = std::move(queue_.front());
    queue_.pop_front();
    return e;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Event> queue_;
};

}  // namespace

struct SchedulerNode::Impl {
  common::ServiceOptions opts;
  SchedulerParams params;
  std::string clock_kind;
  std::unique_ptr<Store> store;
  std::unique_ptr<Scheduler> scheduler;
  common::WallClock wall_clock;
  common::SimClockFollower sim_clock;
  std::string clock_source = "iwm_sim";
  std::atomic<std::uint64_t> clock_rejects{0};
  EventQueue events;
  std::uint64_t seq = 0;

  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::Writer<msg::UgvMission>> mission_w;
  std::unique_ptr<dds::Writer<msg::CaptureRequest>> capture_w;
  std::unique_ptr<dds::Writer<msg::SampleRequest>> sample_w;
  std::unique_ptr<dds::Writer<msg::ProbeRequest>> probe_w;
  std::unique_ptr<dds::Writer<msg::IrrigationCommand>> irrigation_w;
  std::unique_ptr<dds::Writer<msg::SoilAssessment>> assessment_w;
  std::unique_ptr<dds::Writer<msg::ContainerStatus>> status_w;
  std::unique_ptr<dds::Writer<msg::Plan>> plan_w;
  std::unique_ptr<dds::Ros2GreenhouseMirror> ros2;  // null unless ros2.enabled
  std::unique_ptr<dds::Reader<msg::UgvStatus>> ugv_r;
  std::unique_ptr<dds::Reader<msg::SoilSurface>> surface_r;
  std::unique_ptr<dds::Reader<msg::Canopy>> canopy_r;
  std::unique_ptr<dds::Reader<msg::SampleFeedback>> feedback_r;
  std::unique_ptr<dds::Reader<msg::SampleResult>> result_r;
  std::unique_ptr<dds::Reader<msg::ProbeReading>> probe_r;
  std::unique_ptr<dds::Reader<msg::IrrigationEvent>> irrigation_r;
  std::unique_ptr<dds::Reader<msg::SimClock>> clock_r;
  std::unique_ptr<dds::Reader<msg::ClimateSample>> climate_r;
  std::unique_ptr<dds::Reader<msg::ClimateForecast>> forecast_r;
  std::unique_ptr<dds::Reader<msg::DrainageSample>> drainage_r;
  std::unique_ptr<dds::Reader<msg::OperatorCommand>> operator_r;
  std::unique_ptr<dds::Writer<msg::OperatorEvent>> operator_w;
  // Operators' commands as they came in; the main loop takes them one by one (a command is
  // dropped from here only once the scheduler recorded it).
  std::mutex operator_mutex;
  std::deque<OperatorRow> operator_inbox;
  std::atomic<std::uint64_t> operator_rejects{0};
  // Canopies measured at visits as they came in; the main loop hands them to the scheduler.
  struct CanopyIn {
    std::string container_id, request_id;
    double cover_frac, height_m;
    unsigned views;
  };
  std::mutex canopy_mutex;
  std::vector<CanopyIn> canopy_inbox;
  // The drain gauge's readings as they came in; the main loop hands them to the scheduler.
  std::mutex drainage_mutex;
  std::vector<DrainageRow> drainage_inbox;
  std::atomic<std::uint64_t> drainage_rejects{0};
  // Climate samples and forecasts as they came in; the main loop hands them to the scheduler.
  std::mutex climate_mutex;
  std::vector<ClimateObs> climate_inbox;
  std::optional<std::pair<double, std::vector<ClimateObs>>> forecast_inbox;
  std::atomic<std::uint64_t> climate_rejects{0};
  std::uint64_t climate_taken = 0;
  std::atomic<double> eto_24h_mm{0.0}, measured_share_24h{0.0};

  std::unique_ptr<dds::HealthReporter> health;  // after the endpoints it watches

  // The UGVs (issue 16), fed by every UgvStatus, read by the main loop.
  std::mutex fleet_mutex;
  std::unique_ptr<UgvFleet> fleet;
  std::atomic<int> ugvs_answering{0};
  // Capacity (issue 16 item 4): the containers the one-visit-at-a-time queue cannot reach
  // before their belief reaches RAW, checked every simulated hour. Said when it turns short or
  // sufficient, and while short when the set changed, at most every 6 simulated hours (the
  // queue's tail shifts every hour).
  std::atomic<int> at_risk_count{0};
  std::set<std::string> at_risk_ids;
  double next_risk_check_s = -1.0;
  double last_risk_log_s = -1e300;

  void check_capacity(const RunOptions& run, double now) {
    if (now < next_risk_check_s) return;
    next_risk_check_s = now + 3600.0;
    // One visit at a time holds the workstation and its UGV for the trip both ways and the
    // service.
    const auto risk = scheduler->at_risk(now, scheduler->visit_period_s());
    std::set<std::string> ids;
    for (const auto& a : risk) ids.insert(a.container_id);
    at_risk_count.store(static_cast<int>(ids.size()));
    if (ids == at_risk_ids) return;
    const bool turned = ids.empty() != at_risk_ids.empty();
    if (!turned && now - last_risk_log_s < 6 * 3600.0) return;  // the set kept for the next
    at_risk_ids = ids;
    last_risk_log_s = now;
    if (risk.empty()) {
      IWM_LOG_INFO("capacity_sufficient", "day={:.2f}", now / 86400.0);
      progress(run, "scheduler: capacity suffices again: every container is reached before RAW");
      return;
    }
    std::ostringstream os;
    os.precision(3);
    for (std::size_t i = 0; i < risk.size() && i < 8; ++i) {
      os << (i ? "; " : "") << risk[i].container_id << " reaches RAW at day "
         << risk[i].reaches_raw_s / 86400.0 << ", earliest visit day "
         << risk[i].earliest_visit_s / 86400.0;
    }
    if (risk.size() > 8) os << "; and " << risk.size() - 8 << " more";
    IWM_LOG_WARN("capacity_short", "day={:.2f} at_risk={} {}", now / 86400.0, risk.size(),
                 os.str());
    progress(run, "scheduler: capacity short: " + std::to_string(risk.size()) +
                      " container(s) at risk: " + os.str());
  }
  std::string visit_ugv;  // the UGV of the visit in progress (its missions and commands)
  double started_wall_s = wall_s();
  double last_no_ugv_log_s = wall_s();  // the first report 30 s in (time to hear the UGVs)
  // Unfinished visits, each waiting for its UGV to answer (a status since it last came back)
  // to go on from the record: after a restart of the scheduler, or when the UGV stopped
  // answering with the container on it. One per UGV (a UGV runs one visit at a time).
  struct Waiting {
    VisitRow row;
    std::string after;  // what interrupted it (the visit's log says)
    bool fetching = false;  // its record ends in the fetch (the UGV never had the container)
  };
  std::map<std::string, Waiting> waiting;
  common::Greenhouse greenhouse;    // the scheduler is rebuilt from it and the database
  // Irrigation reports refused (the scheduler's count, kept across open_state()), for the
  // health thread, which must not read the scheduler the main loop may rebuild.
  std::atomic<int> irrigation_rejects{0};
  int irrigation_rejects_before = 0;
  // A write the database refused (full disk, read-only file system): no command is sent and
  // no visit started until it takes writes again (probed every few seconds).
  std::string db_problem;
  double db_probe_wall_s = 0.0;
  std::atomic<bool> database_ok{true};
  double last_recovery_wall_s = -1e18;

  // Commands of the current visit, retired when it ends (see Writer::retire).
  std::vector<std::function<void()>> to_retire;

  void retire_commands() {
    for (auto& r : to_retire) r();
    to_retire.clear();
  }

  // Payloads of measurements as they came in, stored with the visit that asked for them.
  std::mutex raw_mutex;
  std::deque<std::tuple<std::string, std::string, std::string, std::string>> raw_measurements;

  const common::Clock& clock() const {
    if (clock_kind == "sim") return sim_clock;
    return wall_clock;
  }
  double now_s() const { return common::to_seconds(clock().now()); }

  void progress(const RunOptions& run, const std::string& line) {
    IWM_LOG_DEBUG("progress", "{}", line);
    if (run.progress) {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    }
  }

  void keep_raw(const std::string& kind, const std::string& request_id, const std::string& status,
                const std::string& payload) {
    std::lock_guard<std::mutex> lock(raw_mutex);
    raw_measurements.emplace_back(kind, request_id, status, payload);
  }

  /// The scheduler's state from the database, as on a start: the beliefs, learned models and
  /// the visit to go on with. Also after the database refused a write and takes them again:
  /// what is in memory may then be ahead of what is on record, and only the record counts.
  void open_state(const std::string& after = "a restart") {
    auto fresh = std::make_unique<Scheduler>(greenhouse, params, *store);  // may throw: kept
    if (scheduler) irrigation_rejects_before += scheduler->rejected_irrigation_reports();
    scheduler = std::move(fresh);
    waiting.clear();
    const auto unfinished = store->unfinished_visits();
    // One UGV runs one visit at a time: each UGV's newest unfinished visit goes on once that
    // UGV answers (run()); an older one of the same UGV can only be a leftover and is closed.
    // A visit recorded without its UGV (schema < 8) was the first fleet member's.
    for (auto it = unfinished.rbegin(); it != unfinished.rend(); ++it) {
      const std::string ugv = store->visit_ugv(it->id).value_or(params.fleet.ugvs.front());
      std::string why;
      if (!fleet->member(ugv)) {
        why = "its UGV '" + ugv + "' is not in scheduler.fleet.ugvs";
      } else if (waiting.count(ugv) != 0) {
        why = "superseded by a newer visit of " + ugv;
      } else {
        int generation = 1;
        const bool fetching = resume_point(summarise(*it, generation)).step == VisitStep::Fetch;
        waiting[ugv] = {*it, after, fetching};
        continue;
      }
      store->end_visit(it->id, it->started_s, "interrupted", why);
      IWM_LOG_WARN("visit_interrupted", "visit={} container={} why=\"{}\"", it->id,
                   it->container_id, why);
    }
  }

  bool waiting_for(const std::string& container_id) const {
    for (const auto& [ugv, w] : waiting) {
      if (w.row.container_id == container_id) return true;
    }
    return false;
  }

  // The workstation holds a container a UGV that does not answer left there: nothing else
  // is brought (one container per slot) until that visit goes on.
  std::optional<std::string> workstation_blocked_by() const {
    for (const auto& [ugv, w] : waiting) {
      if (scheduler->row(w.row.container_id).location == "workstation") return ugv;
    }
    return std::nullopt;
  }

  // What the fleet says since the last loop: UGVs that went silent or answer again (logged),
  // and the visit in progress if its UGV went silent: failed during the fetch (the container
  // is still in its slot and is re-planned), else it waits for that UGV with the container.
  void watch_fleet(const RunOptions& run, std::unique_ptr<Visit>& visit) {
    std::vector<UgvFleet::Change> changes;
    bool visit_ugv_answers = true;
    std::optional<UgvSighting> last;
    {
      std::lock_guard<std::mutex> lock(fleet_mutex);
      changes = fleet->update(wall_s());
      ugvs_answering = static_cast<int>(fleet->answering_ugvs().size());
      if (visit) {
        visit_ugv_answers = fleet->answering(visit_ugv);
        last = fleet->last(visit_ugv);
      }
    }
    for (const auto& c : changes) {
      char line[256];
      if (c.answering) {
        IWM_LOG_INFO("ugv_up", "ugv={} (in the plan)", c.ugv_id);
        std::snprintf(line, sizeof(line), "scheduler: UGV %s answers: in the plan",
                      c.ugv_id.c_str());
      } else {
        IWM_LOG_WARN("ugv_down", "ugv={} silent_s={:.1f} (out of the plan until it answers)",
                     c.ugv_id, c.silent_s);
        std::snprintf(line, sizeof(line),
                      "scheduler: UGV %s silent for %.0f s: out of the plan until it answers",
                      c.ugv_id.c_str(), c.silent_s);
      }
      progress(run, line);
    }
    give_up_waiting_fetches(run);
    if (!visit || visit_ugv_answers || visit->finished()) return;
    const std::string& cid = visit->container().id;
    if (visit->step() == VisitStep::Fetch) {
      IWM_LOG_WARN("visit_lost_ugv", "visit={} container={} ugv={} step=fetch", visit->id(), cid,
                   visit_ugv);
      visit->lose_vehicle("UGV " + visit_ugv + " stopped answering during the fetch (it had "
                          "not picked " + cid + " up): " + cid + " is re-planned");
      return;  // the loop ends the visit
    }
    // The container is on that UGV: at the workstation if it was last seen there.
    const bool at_ws = last && last->location == "workstation";
    scheduler->set_location(cid, at_ws ? "workstation" : "in_transit");
    for (const auto& v : store->unfinished_visits()) {
      if (v.id == visit->id()) waiting[visit_ugv] = {v, "UGV " + visit_ugv + " answered again", false};
    }
    IWM_LOG_WARN("visit_waits_for_ugv", "visit={} container={} ugv={} step={} location={}",
                 visit->id(), cid, visit_ugv, step_name(visit->step()),
                 at_ws ? "workstation" : "in_transit");
    progress(run, "[" + visit->id() + "] " + step_name(visit->step()) + ": UGV " + visit_ugv +
                      " stopped answering with " + cid + " (" +
                      (at_ws ? "at the workstation" : "in transit") +
                      "): the visit goes on when it answers again");
    publish_status(cid);
    store_raw(visit->id());  // what it measured so far is kept with it
    retire_commands();
    visit.reset();
  }

  // A visit recorded before a restart still in its fetch, whose UGV does not answer once the
  // scheduler has had time to hear it: the UGV never had the container, so the visit fails and
  // the container is re-planned (as when the UGV goes silent during a fetch while running).
  void give_up_waiting_fetches(const RunOptions& run) {
    if (wall_s() - started_wall_s <= params.fleet.ugv_timeout_s) return;
    for (auto it = waiting.begin(); it != waiting.end();) {
      bool answers = false;
      {
        std::lock_guard<std::mutex> lock(fleet_mutex);
        answers = fleet->answering(it->first);
      }
      const VisitRow& v = it->second.row;
      if (answers || !it->second.fetching) {  // (the record does not change while it waits)
        ++it;
        continue;
      }
      const std::string why = "UGV " + it->first + " does not answer and had not picked " +
                              v.container_id + " up: " + v.container_id + " is re-planned";
      IWM_LOG_WARN("visit_lost_ugv", "visit={} container={} ugv={} step=fetch (recorded)", v.id,
                   v.container_id, it->first);
      scheduler->end_visit(v.id, v.container_id, now_s(), "failed", why, false);
      progress(run, "[" + v.id + "] visit failed: " + why);
      it = waiting.erase(it);
    }
  }

  // A waiting visit whose UGV answers (with a status since it came back), taken off the list.
  std::optional<std::pair<std::string, Waiting>> take_ready_waiting() {
    std::lock_guard<std::mutex> lock(fleet_mutex);
    for (auto it = waiting.begin(); it != waiting.end(); ++it) {
      if (!fleet->fresh(it->first)) continue;
      auto out = std::make_pair(it->first, it->second);
      if (const auto last = fleet->last(it->first); last && last->location == "workstation") {
        scheduler->set_location(out.second.row.container_id, "workstation");
      }
      waiting.erase(it);
      return out;
    }
    return std::nullopt;
  }

  // A waiting visit that will go on: its UGV answers, or the scheduler has just started and
  // may not have heard from it yet.
  bool waiting_goes_on() {
    std::lock_guard<std::mutex> lock(fleet_mutex);
    for (const auto& [ugv, w] : waiting) {
      if (fleet->answering(ugv) || wall_s() - started_wall_s < params.fleet.ugv_timeout_s) {
        return true;
      }
    }
    return false;
  }

  // A container recorded in its slot that a UGV's current status says it carries, with no
  // visit of its own (its visit gave the UGV up during the fetch, but the UGV was only out of
  // reach and finished it): recorded where that UGV is, so that it is brought home.
  void reconcile_carried(const RunOptions& run) {
    std::vector<UgvFleet::Load> loads;
    {
      std::lock_guard<std::mutex> lock(fleet_mutex);
      loads = fleet->loads();
    }
    for (const auto& l : loads) {
      if (scheduler->greenhouse().find(l.container_id) == nullptr) continue;
      if (scheduler->row(l.container_id).location != "slot" || waiting_for(l.container_id)) continue;
      const std::string where = l.at_workstation ? "workstation" : "in_transit";
      IWM_LOG_WARN("container_found_on_ugv", "container={} ugv={} location={}", l.container_id,
                   l.ugv_id, where);
      progress(run, "scheduler: " + l.container_id + " was recorded in its slot but " + l.ugv_id +
                        " carries it (" + where + "): bringing it home");
      scheduler->set_location(l.container_id, where);
      publish_status(l.container_id);
    }
  }

  // Where a container recorded off its slot with no visit is (a return failed, a crash came
  // between two steps, a UGV's visit was given up): the UGV carrying it, "" when none does (it
  // is in its slot), "?" while the fleet cannot tell (UgvFleet::whereabouts).
  std::string carrier_of(const std::string& container_id) {
    std::lock_guard<std::mutex> lock(fleet_mutex);
    const auto w = fleet->whereabouts(container_id);
    return w.known ? w.ugv : "?";
  }

  void create_health() {
    health = std::make_unique<dds::HealthReporter>(*participant);
    auto& h = *health;
    dds::expect_matched(h, *mission_w, std::string("writer ") + t::kUgvMission.name, "iwm_ugv");
    dds::expect_matched(h, *irrigation_w, std::string("writer ") + t::kIrrigationCommand.name,
                        "iwm_ugv");
    dds::expect_matched(h, *capture_w, std::string("writer ") + t::kCaptureRequest.name,
                        "iwm_camera");
    dds::expect_matched(h, *sample_w, std::string("writer ") + t::kSampleRequest.name, "iwm_arm");
    dds::expect_matched(h, *probe_w, std::string("writer ") + t::kProbeRequest.name, "iwm_probe");
    dds::expect_matched(h, *surface_r, std::string("reader ") + t::kSoilSurface.name,
                        "iwm_soil_surface");
    dds::expect_matched(h, *ugv_r, std::string("reader ") + t::kUgvStatus.name, "iwm_ugv");
    if (clock_kind == "sim") {
      dds::expect_matched(h, *clock_r, std::string("reader ") + t::kSimClock.name, clock_source);
    }
    h.rejects([this] {
      return clock_rejects.load() + climate_rejects.load() + drainage_rejects.load() +
             operator_rejects.load() + static_cast<std::uint64_t>(irrigation_rejects.load());
    });
    h.counter("rejects.operator", [this] { return static_cast<double>(operator_rejects.load()); });
    h.counter("rejects.drainage", [this] { return static_cast<double>(drainage_rejects.load()); });
    h.counter("rejects.climate", [this] { return static_cast<double>(climate_rejects.load()); });
    // The reference ET of the last 24 h as the water balance integrated it, and how much of
    // that day the station's samples covered (the rest: forecast or the configured ETo).
    h.counter("climate.eto_24h_mm", [this] { return eto_24h_mm.load(); });
    h.counter("climate.measured_share_24h", [this] { return measured_share_24h.load(); });
    h.counter("rejects.sim_clock", [this] { return static_cast<double>(clock_rejects.load()); });
    h.counter("rejects.irrigation_reports",
              [this] { return static_cast<double>(irrigation_rejects.load()); });
    h.counter("fleet.ugvs_answering", [this] { return static_cast<double>(ugvs_answering.load()); });
    h.counter("capacity.at_risk", [this] { return static_cast<double>(at_risk_count.load()); });
    h.counter("database.writable", [this] { return database_ok.load() ? 1.0 : 0.0; });
    h.start();
  }

  void create_entities() {
    dds::ParticipantOptions po;
    po.domain = opts.domain;
    po.name = "iwm_scheduler";
    po.profile_file = opts.profile_file;
    participant = std::make_unique<dds::Participant>(po);
    auto& p = *participant;
    mission_w = std::make_unique<dds::Writer<msg::UgvMission>>(p, t::kUgvMission);
    capture_w = std::make_unique<dds::Writer<msg::CaptureRequest>>(p, t::kCaptureRequest);
    sample_w = std::make_unique<dds::Writer<msg::SampleRequest>>(p, t::kSampleRequest);
    probe_w = std::make_unique<dds::Writer<msg::ProbeRequest>>(p, t::kProbeRequest);
    irrigation_w = std::make_unique<dds::Writer<msg::IrrigationCommand>>(p, t::kIrrigationCommand);
    assessment_w = std::make_unique<dds::Writer<msg::SoilAssessment>>(p, t::kSoilAssessment);
    status_w = std::make_unique<dds::Writer<msg::ContainerStatus>>(p, t::kContainerStatus);
    plan_w = std::make_unique<dds::Writer<msg::Plan>>(p, t::kPlan);
    ros2 = dds::make_ros2_mirror<dds::Ros2GreenhouseMirror>(p, dds::load_ros2_options(opts.config_file));

    ugv_r = std::make_unique<dds::Reader<msg::UgvStatus>>(p, t::kUgvStatus, [this](const msg::UgvStatus& s) {
      {
        using MS = msg::MissionState;
        const bool running = s.mission_state() == MS::MISSION_ACCEPTED ||
                             s.mission_state() == MS::MISSION_ACTIVE;
        std::lock_guard<std::mutex> lock(fleet_mutex);
        fleet->observe({s.ugv_id(), s.location(), s.carrying(), s.mission_id(), running}, wall_s());
      }
      events.push(MissionEvent{s.mission_id(), outcome_from(s.mission_state()), s.reason()});
    });
    surface_r = std::make_unique<dds::Reader<msg::SoilSurface>>(p, t::kSoilSurface, [this](const msg::SoilSurface& s) {
      nlohmann::json j{{"container_id", s.container_id()}, {"status", s.status()}, {"reason", s.reason()},
                       {"center", {s.center().x(), s.center().y(), s.center().z()}},
                       {"g_min", {s.g_min().x(), s.g_min().y(), s.g_min().z()}},
                       {"target", {s.target().x(), s.target().y(), s.target().z()}},
                       {"approach_yaw_rad", s.approach_yaw_rad()},
                       {"plane", s.plane()}, {"inliers", s.inliers()}, {"residual_m", s.residual_m()},
                       {"tilt_deg", s.tilt_deg()}, {"soil_lightness", s.soil_lightness()},
                       {"soil_chroma", s.soil_chroma()},
                       {"reference_lightness", s.reference_lightness()},
                       {"soil_pixels", s.soil_pixels()}};
      keep_raw("soil_surface", s.request_id(), s.status(), j.dump());
      events.push(event_from(s));
    });
    // The canopy and the probe path of a multi-view capture: in the visit's history.
    canopy_r = std::make_unique<dds::Reader<msg::Canopy>>(p, t::kCanopy, [this](const msg::Canopy& c) {
      nlohmann::json j{{"container_id", c.container_id()}, {"views", c.views()},
                       {"height_m", c.height_m()}, {"cover_frac", c.cover_frac()},
                       {"volume_m3", c.volume_m3()}, {"soil_seen_frac", c.soil_seen_frac()},
                       {"view_soil_seen_frac", c.view_soil_seen_frac()},
                       {"clearance_m", c.clearance_m()}, {"path_status", c.path_status()},
                       {"path_reason", c.path_reason()}};
      keep_raw("canopy", c.request_id(), c.path_status(), j.dump());
      std::lock_guard<std::mutex> lock(canopy_mutex);
      canopy_inbox.push_back({c.container_id(), c.request_id(), c.cover_frac(), c.height_m(),
                              c.views()});
    });
    feedback_r = std::make_unique<dds::Reader<msg::SampleFeedback>>(p, t::kSampleFeedback, [this](const msg::SampleFeedback& f) {
      if (f.phase() == msg::SamplePhase::SAMPLE_PHASE_HOLD) events.push(HoldEvent{f.request_id(), f.depth_m()});
    });
    result_r = std::make_unique<dds::Reader<msg::SampleResult>>(p, t::kSampleResult, [this](const msg::SampleResult& r) {
      nlohmann::json j{{"container_id", r.container_id()}, {"status", r.status()}, {"reason", r.reason()},
                       {"final_force_n", r.final_force_n()}, {"peak_force_n", r.peak_force_n()},
                       {"insertion_depth_m", r.insertion_depth_m()}, {"settling_time_s", r.settling_time_s()},
                       {"compliance_m_per_n", r.compliance_m_per_n()},
                       {"soil_compliance_m_per_n", r.soil_compliance_m_per_n()},
                       {"surface_offset_m", r.surface_offset_m()}, {"trace_points", r.trace().size()}};
      keep_raw("sample", r.request_id(), r.status(), j.dump());
      events.push(event_from(r));
    });
    probe_r = std::make_unique<dds::Reader<msg::ProbeReading>>(p, t::kProbeReading, [this](const msg::ProbeReading& r) {
      nlohmann::json j{{"container_id", r.container_id()}, {"quality", r.quality()}, {"reason", r.reason()},
                       {"raw", r.raw()}, {"resistance_ohm", r.resistance_ohm()}, {"vwc", r.vwc()},
                       {"vwc_std", r.vwc_std()}, {"samples", r.samples()}, {"texture", r.texture()},
                       {"temperature_c", r.temperature_c()},
                       {"temperature_measured", r.temperature_measured()}};
      keep_raw("probe", r.request_id(), r.quality(), j.dump());
      events.push(event_from(r));
    });
    irrigation_r = std::make_unique<dds::Reader<msg::IrrigationEvent>>(p, t::kIrrigationEvent, [this](const msg::IrrigationEvent& e) {
      events.push(IrrigationEvent{e.command_id(), e.status(), e.reason(), e.volume_l()});
    });
    drainage_r = std::make_unique<dds::Reader<msg::DrainageSample>>(
        p, t::kDrainage, [this](const msg::DrainageSample& d) {
          std::lock_guard<std::mutex> lock(drainage_mutex);
          if (drainage_inbox.size() < 10000) {
            drainage_inbox.push_back({d.command_id(), d.container_id(), d.drained_l(), d.sigma_l(),
                                      false, climate_seconds(d.header().stamp())});
          }
        });
    if (params.climate.enabled) {
      climate_r = std::make_unique<dds::Reader<msg::ClimateSample>>(
          p, t::kClimate, [this](const msg::ClimateSample& c) {
            std::lock_guard<std::mutex> lock(climate_mutex);
            if (climate_inbox.size() < 10000) climate_inbox.push_back(climate_obs_from(c));
          });
      forecast_r = std::make_unique<dds::Reader<msg::ClimateForecast>>(
          p, t::kClimateForecast, [this](const msg::ClimateForecast& f) {
            auto hours = forecast_hours_from(f);
            std::lock_guard<std::mutex> lock(climate_mutex);
            forecast_inbox = {climate_seconds(f.header().stamp()), std::move(hours)};
          });
    }
    operator_w = std::make_unique<dds::Writer<msg::OperatorEvent>>(p, t::kOperatorEvent);
    operator_r = std::make_unique<dds::Reader<msg::OperatorCommand>>(
        p, t::kOperatorCommand, [this](const msg::OperatorCommand& c) {
          OperatorRow r;
          r.command_id = c.command_id();
          r.action = c.action();
          r.container_id = c.container_id();
          r.volume_l = c.volume_ml() / 1000.0;
          r.hours = c.hours();
          r.source = c.source();
          std::lock_guard<std::mutex> lock(operator_mutex);
          if (operator_inbox.size() < 1000) {
            operator_inbox.push_back(std::move(r));
          } else {
            operator_rejects.fetch_add(1);  // a flood: refused, said in the health's rejects
          }
        });
    clock_r = dds::Reader<msg::SimClock>::with_info(
        p, t::kSimClock, [this](const msg::SimClock& c, const eprosima::fastdds::dds::SampleInfo& info) {
          on_clock(c, info);
        });
  }

  void publish_operator_event(const OperatorRow& r, const std::string& status,
                              const std::string& reason) {
    msg::OperatorEvent e;
    e.command_id(r.command_id);
    e.header(dds::make_header(clock().now(), "greenhouse", seq));
    e.action(r.action);
    e.container_id(r.container_id);
    e.status(status);
    e.reason(reason);
    operator_w->write(e);
    IWM_LOG_INFO("operator_command", "command={} action={} container={} source=\"{}\" status={} "
                 "reason=\"{}\"", r.command_id, r.action, r.container_id, r.source, status, reason);
  }

  // Operators' commands since the last loop, each recorded and answered; then what the visits
  // did with earlier ones.
  void drain_operator(const RunOptions& run, double now) {
    for (;;) {
      OperatorRow r;
      {
        std::lock_guard<std::mutex> lock(operator_mutex);
        if (operator_inbox.empty()) break;
        r = operator_inbox.front();
      }
      const auto answer = scheduler->take_operator_command(r, now);  // may throw StoreError
      {
        std::lock_guard<std::mutex> lock(operator_mutex);
        operator_inbox.pop_front();
      }
      if (answer.status == "rejected") operator_rejects.fetch_add(1);
      publish_operator_event(r, answer.status, answer.reason);
      progress(run, "scheduler: operator " + r.action +
                        (r.container_id.empty() ? "" : " " + r.container_id) + " (" +
                        r.command_id + "): " + answer.status + ": " + answer.reason);
      if (!r.container_id.empty() && scheduler->greenhouse().find(r.container_id) != nullptr) {
        publish_status(r.container_id);
      }
      publish_plan(now);
    }
    for (const auto& u : scheduler->take_operator_updates()) {
      publish_operator_event(u, u.status, u.reason);
      if (scheduler->greenhouse().find(u.container_id) != nullptr) publish_status(u.container_id);
    }
  }

  // The canopies since the last loop: each one's cover sets its container's crop coefficient.
  void drain_canopy() {
    std::vector<CanopyIn> in;
    {
      std::lock_guard<std::mutex> lock(canopy_mutex);
      in.swap(canopy_inbox);
    }
    for (const auto& c : in) {
      const std::string why =
          scheduler->record_canopy(c.container_id, c.request_id, c.cover_frac, c.height_m,
                                   c.views, now_s());
      if (why.empty()) {
        const auto& b = scheduler->belief(c.container_id);
        IWM_LOG_INFO("crop_coefficient", "container={} request={} cover={:.3f} height_m={:.3f} kc={:.3f}",
                     c.container_id, c.request_id, c.cover_frac, c.height_m, b.canopy()->kc);
      } else {
        IWM_LOG_INFO("canopy_not_used", "container={} request={} why=\"{}\"", c.container_id,
                     c.request_id, why);
      }
    }
  }

  // The drain gauge's readings since the last loop, into the filter (after their irrigation's
  // report: one that comes first waits for it in the scheduler); refusals logged and counted.
  void drain_drainage() {
    std::vector<DrainageRow> in;
    {
      std::lock_guard<std::mutex> lock(drainage_mutex);
      in.swap(drainage_inbox);
    }
    for (auto& d : in) {
      if (!std::isfinite(d.time_s)) d.time_s = now_s();
      const auto intake = scheduler->record_drainage(d);
      using Intake = Scheduler::DrainageIntake;
      if (intake == Intake::UnknownCommand || intake == Intake::BadValue) {
        const auto n = ++drainage_rejects;
        if (n <= 10 || n % 100 == 0) {
          IWM_LOG_WARN("drainage_refused", "count={} command={} container={} drained_l={} why={}", n,
                       d.command_id, d.container_id, d.drained_l, to_string(intake));
        }
      } else {
        IWM_LOG_INFO("drainage", "command={} container={} drained_l={:.4f} intake={}", d.command_id,
                     d.container_id, d.drained_l, to_string(intake));
      }
    }
  }

  // The climate that came in since the last loop, into the scheduler's record (the water
  // balance's ETo); refusals logged (rate-limited) and counted.
  void drain_climate() {
    std::vector<ClimateObs> samples;
    std::optional<std::pair<double, std::vector<ClimateObs>>> forecast;
    {
      std::lock_guard<std::mutex> lock(climate_mutex);
      samples.swap(climate_inbox);
      forecast.swap(forecast_inbox);
    }
    const auto refused = [this](const char* what, const std::string& why) {
      const auto n = ++climate_rejects;
      if (n <= 10 || n % 100 == 0) IWM_LOG_WARN("climate_refused", "count={} {} reason=\"{}\"", n, what, why);
    };
    for (const auto& s : samples) {
      const std::string why = scheduler->offer_climate(s);
      if (!why.empty()) {
        refused("sample", why);
      } else if (++climate_taken == 1) {
        IWM_LOG_INFO("climate", "first station sample at {:.0f} s: ETo from the climate from now on", s.t_s);
      }
    }
    if (forecast) {
      const std::string why = scheduler->set_climate_forecast(forecast->first, forecast->second);
      if (!why.empty()) refused("forecast", why);
    }
    // The health's last-24-h figures, only when something came in (not every loop).
    if (samples.empty() && !forecast) return;
    const double now = now_s();
    ClimateRecord::Coverage c;
    eto_24h_mm.store(scheduler->climate().accumulate(now - 86400.0, now, c));
    measured_share_24h.store(c.measured_s / 86400.0);
  }

  // The simulated clock moves only with samples of the configured participant that are
  // plausible (common::SimClockFollower::offer); the rest is refused, logged (rate-limited)
  // and counted.
  void on_clock(const msg::SimClock& c, const eprosima::fastdds::dds::SampleInfo& info) {
    const auto who = participant->participant_name(info.sample_identity.writer_guid().guidPrefix);
    std::string why;
    if (!who || *who != clock_source) {
      why = "from participant '" + who.value_or("?") + "', not '" + clock_source + "'";
    } else {
      const auto& g = info.sample_identity.writer_guid();
      std::ostringstream source;
      source << g;
      const auto o =
          sim_clock.offer(dds::from_msg_time(c.sim_time()), c.speedup(), c.paused(), source.str());
      if (o != common::ClockOffer::Accepted && o != common::ClockOffer::Pending) {
        why = std::string(common::to_string(o)) + " (sim_time " +
              std::to_string(common::to_seconds(dds::from_msg_time(c.sim_time()))) +
              " s, speedup " + std::to_string(c.speedup()) + ")";
      }
    }
    if (why.empty()) return;
    const auto n = ++clock_rejects;
    if (n <= 10 || n % 100 == 0) {
      IWM_LOG_WARN("sim_clock_refused", "count={} reason=\"{}\"", n, why);
    }
  }

  // Writes a command to the store first, then to DDS: what was sent is always on record.
  void send(const Command& c, const std::string& visit_id) {
    const auto stamp = clock().now();
    if (const auto* m = std::get_if<MissionCommand>(&c)) {
      store->upsert_mission(m->mission_id, visit_id, mission_kind_name(m->kind), m->container_id, "sent", "");
      msg::UgvMission out;
      out.mission_id(m->mission_id);
      out.header(dds::make_header(stamp, "greenhouse", seq));
      out.type(mission_type(m->kind));
      out.container_id(m->container_id);
      out.slot(m->slot);
      out.volume_l(m->volume_l);
      out.ugv_id(visit_ugv);
      mission_w->write(out);
      to_retire.push_back([this, out] { mission_w->retire(out); });
    } else if (const auto* cap = std::get_if<CaptureCommand>(&c)) {
      msg::CaptureRequest out;
      out.request_id(cap->request_id);
      out.header(dds::make_header(stamp, "base", seq));
      out.container_id(cap->container_id);
      out.frames(static_cast<uint32_t>(cap->frames));
      out.pot_height_m(cap->pot_height_m);
      out.pot_top_diameter_m(cap->pot_top_diameter_m);
      out.views(static_cast<uint32_t>(std::max(1, cap->views)));
      capture_w->write(out);
      to_retire.push_back([this, out] { capture_w->retire(out); });
    } else if (const auto* s = std::get_if<SampleCommand>(&c)) {
      msg::SampleRequest out;
      out.request_id(s->request_id);
      out.header(dds::make_header(stamp, "base", seq));
      out.container_id(s->container_id);
      out.target(dds::to_msg(s->target));
      out.surface_normal(dds::to_msg(s->normal));
      out.force_n(s->force_n);
      out.max_depth_m(s->max_depth_m);
      out.hold_s(s->hold_s);
      out.approach_yaw_rad(s->approach_yaw_rad);
      out.cancel(false);
      sample_w->write(out);
      to_retire.push_back([this, out] { sample_w->retire(out); });
    } else if (const auto* pr = std::get_if<ProbeCommand>(&c)) {
      msg::ProbeRequest out;
      out.request_id(pr->request_id);
      out.header(dds::make_header(stamp, "base", seq));
      out.container_id(pr->container_id);
      out.insertion_depth_m(pr->insertion_depth_m);
      out.window_s(pr->window_s);
      probe_w->write(out);
      to_retire.push_back([this, out] { probe_w->retire(out); });
    } else if (const auto* ir = std::get_if<IrrigateCommand>(&c)) {
      store->upsert_irrigation({ir->command_id, visit_id, ir->container_id, ir->volume_l,
                                "commanded", "", now_s()});
      msg::IrrigationCommand out;
      out.command_id(ir->command_id);
      out.header(dds::make_header(stamp, "greenhouse", seq));
      out.container_id(ir->container_id);
      out.volume_l(ir->volume_l);
      out.ugv_id(visit_ugv);
      irrigation_w->write(out);
      to_retire.push_back([this, out] { irrigation_w->retire(out); });
    }
  }

  void publish_assessment(const std::string& visit_id, const std::string& container_id,
                          const VisitRecord& rec, const VisitFindings& f) {
    msg::SoilAssessment out;
    out.container_id(container_id);
    out.header(dds::make_header(clock().now(), "greenhouse", seq));
    out.visit_id(visit_id);
    out.available_water_pct(rec.assessment.available_water_pct);
    out.sigma_pct(rec.assessment.sigma_pct);
    out.band(rec.assessment.band);
    out.band_description(rec.assessment.band_description);
    out.confidence(rec.assessment.confidence);
    for (const auto& m : rec.assessment.modalities) {
      msg::ModalityEstimate e;
      e.modality(m.modality);
      e.valid(m.valid);
      e.available_water_pct(m.available_water_pct);
      e.sigma_pct(m.sigma_pct);
      e.note(m.note);
      out.modalities().push_back(e);
    }
    out.vwc(f.probe ? f.probe->vwc : 0.0);
    out.compliance_m_per_n(f.sample ? f.sample->soil_compliance_m_per_n : 0.0);
    out.lightness(f.surface ? f.surface->lightness : 0.0);
    assessment_w->write(out);
    if (ros2) ros2->publish(out);
  }

  void publish_status(const std::string& id) {
    const auto& spec = *scheduler->greenhouse().find(id);
    const auto& b = scheduler->belief(id);
    const auto& r = scheduler->row(id);
    msg::ContainerStatus s;
    s.container_id(id);
    s.header(dds::make_header(clock().now(), "greenhouse", seq));
    s.slot(spec.slot);
    s.texture(common::texture_name(spec.texture));
    s.location(r.location);
    s.depletion_mm(b.state().depletion_mm);
    s.depletion_sigma_mm(b.sigma_mm());
    s.taw_mm(spec.taw_mm());
    s.raw_mm(spec.raw_mm());
    s.available_water_pct(b.available_water_pct());
    s.last_visit(dds::to_msg_time(common::from_seconds(std::max(0.0, r.last_visit_s))));
    s.next_visit_due(dds::to_msg_time(common::from_seconds(
        std::min(1e12, b.time_reaching_raw_s(params.planner.k_sigma)))));
    s.last_irrigation_l(r.last_irrigation_l);
    s.visits(static_cast<uint32_t>(r.visits));
    s.operator_hold(scheduler->operator_hold(id, now_s()));
    status_w->write(s);
    if (ros2) ros2->publish(s);
  }

  void publish_plan(double now) {
    msg::Plan p;
    p.header(dds::make_header(clock().now(), "greenhouse", seq));
    for (const auto& v : scheduler->plan(now, 2 * 86400.0)) {
      msg::PlannedVisit pv;
      pv.container_id(v.container_id);
      pv.due(dds::to_msg_time(common::from_seconds(v.start_s)));
      pv.priority(v.priority);
      pv.reason(v.reason);
      p.visits().push_back(pv);
    }
    p.paused(scheduler->schedule_paused());
    plan_w->write(p);
  }

  // A visit of `container_id` whose decision is the assessment of its findings.
  std::unique_ptr<Visit> make_visit(const std::string& visit_id, const std::string& container_id) {
    const auto& spec = *scheduler->greenhouse().find(container_id);
    auto v = std::make_unique<Visit>(
        visit_id, spec, params.visit, [this, visit_id, container_id](const VisitFindings& f) {
          const double t_now = now_s();
          store_raw(visit_id);
          VisitRecord rec;
          try {
            rec = scheduler->assess_and_decide(visit_id, container_id, f, t_now);
          } catch (const std::exception& e) {
            IWM_LOG_ERROR("assessment_failed", "visit={} error={}", visit_id, e.what());
            return Decision{0.0, std::string("assessment failed: ") + e.what()};
          }
          publish_assessment(visit_id, container_id, rec, f);
          IWM_LOG_INFO("assessment", "visit={} aw_pct={:.1f} band={} confidence={:.2f}", visit_id,
                       rec.assessment.available_water_pct, rec.assessment.band,
                       rec.assessment.confidence);
          char line[160];
          std::snprintf(line, sizeof(line),
                        "assessment %.1f %% available water (band %s, confidence %.2f); ",
                        rec.assessment.available_water_pct, rec.assessment.band.c_str(),
                        rec.assessment.confidence);
          rec.decision.reason = line + rec.decision.reason;
          return rec.decision;
        });
    v->set_instance_tag(store->instance_tag());
    return v;
  }

  // What the database says of a visit, for resume_point(); and the next id generation.
  VisitRecordSummary summarise(const VisitRow& v, int& generation) const {
    VisitRecordSummary r;
    generation = 1;
    auto note_generation = [&generation](const std::string& id) {
      const auto slash = id.find("/r");
      const auto dot = id.find('.', slash == std::string::npos ? 0 : slash);
      if (slash == std::string::npos || dot == std::string::npos) return;
      try {
        generation = std::max(generation, std::stoi(id.substr(slash + 2, dot - slash - 2)) + 1);
      } catch (const std::exception&) {
      }
    };
    for (const auto& m : store->missions(v.id)) {
      r.missions.push_back({m.id, m.type, m.state});
      note_generation(m.id);
    }
    for (const auto& i : store->visit_irrigations(v.id)) {
      r.irrigations.push_back({i.command_id, i.status, i.volume_l});
      note_generation(i.command_id);
    }
    if (auto d = store->decision(v.id)) r.decided_volume_l = d->irrigate ? d->volume_l : 0.0;
    r.at_workstation = scheduler->row(v.container_id).location == "workstation";
    return r;
  }

  void store_raw(const std::string& visit_id) {
    std::deque<std::tuple<std::string, std::string, std::string, std::string>> batch;
    {
      std::lock_guard<std::mutex> lock(raw_mutex);
      batch.swap(raw_measurements);
    }
    for (const auto& [kind, request_id, status, payload] : batch) {
      // Only what this visit asked for belongs to it (ids start with the visit id).
      if (request_id.rfind(visit_id + "/", 0) != 0) continue;
      store->add_measurement(visit_id, kind, request_id, status, now_s(), payload);
    }
  }
};

SchedulerNode::SchedulerNode(const common::ServiceOptions& opts, const common::Params& params,
                             common::Greenhouse gh)
    : impl_(std::make_unique<Impl>()) {
  impl_->opts = opts;
  impl_->params = scheduler_params_from(params);
  impl_->clock_kind = params.get_string("clock");
  impl_->clock_source = params.get_string("sim_clock.source");
  impl_->sim_clock.set_limits(
      {params.get_double("sim_clock.max_speedup"), params.get_double("sim_clock.max_jump_s")});
  impl_->store = std::make_unique<Store>(params.get_string("database"));
  impl_->greenhouse = std::move(gh);
  impl_->fleet = std::make_unique<UgvFleet>(impl_->greenhouse, impl_->params.fleet);
  impl_->open_state();
  impl_->create_entities();
  impl_->create_health();
}

SchedulerNode::~SchedulerNode() = default;

bool SchedulerNode::restart_requested() const {
  return impl_->health && impl_->health->restart_requested();
}

RunSummary SchedulerNode::run(const RunOptions& run) {
  auto& m = *impl_;
  RunSummary summary;
  IWM_LOG_INFO("ready", "service=scheduler domain={} containers={}", m.opts.domain,
               m.scheduler->greenhouse().containers.size());

  // Wait for the executors and, with the simulated clock, for time.
  const auto wait_until = Clock::now() + std::chrono::milliseconds(static_cast<int>(run.wait_for_graph_s * 1000));
  auto matched = [&] {
    return m.mission_w->matched() > 0 && m.capture_w->matched() > 0 && m.sample_w->matched() > 0 &&
           m.probe_w->matched() > 0 && m.irrigation_w->matched() > 0 &&
           (m.clock_kind != "sim" || m.sim_clock.has_time());
  };
  while (!matched() && Clock::now() < wait_until && !common::shutdown_requested()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (!matched()) {
    std::ostringstream os;
    os << "graph not ready after " << run.wait_for_graph_s << " s: ugv " << m.mission_w->matched()
       << ", camera " << m.capture_w->matched() << ", arm " << m.sample_w->matched() << ", probe "
       << m.probe_w->matched() << ", irrigation " << m.irrigation_w->matched()
       << (m.clock_kind == "sim" ? (m.sim_clock.has_time() ? ", sim clock ok" : ", no sim clock") : "");
    summary.first_failure = os.str();
    m.progress(run, "scheduler: " + os.str());
    return summary;
  }
  m.progress(run, "scheduler: graph ready (ugv, camera, soil surface, arm, probe" +
                      std::string(m.clock_kind == "sim" ? ", sim clock)" : ")"));

  std::unique_ptr<Visit> visit;
  double last_status = 0;
  double last_water_log = -1e18;
  double last_idle_note = wall_s();
  int visit_serial = static_cast<int>(m.store->visits().size());
  auto loop_started = Clock::now();
  while (!common::shutdown_requested()) {
    {
      const auto t = Clock::now();
      m.health->loop_tick(std::chrono::duration<double, std::milli>(t - loop_started).count());
      loop_started = t;
    }
    if (!m.db_problem.empty()) {
      // The database refuses writes: send nothing that could not be recorded; events wait in
      // their queue. When it takes a write again, go on from what it has on record (the
      // visit in progress is resumed as after a restart; the executors answer what they did
      // from their ledgers).
      if (wall_s() - m.db_probe_wall_s >= 2.0) {
        m.db_probe_wall_s = wall_s();
        if (m.store->writable()) {
          try {
            visit.reset();
            m.open_state("the database took writes again");
            visit_serial = std::max(visit_serial, static_cast<int>(m.store->visits().size()));
            IWM_LOG_INFO("database_writable", "the database takes writes again after: {}",
                         m.db_problem);
            m.progress(run, "scheduler: the database takes writes again: resuming from its record");
            m.db_problem.clear();
            m.database_ok = true;
            m.health->set_problem("");
          } catch (const StoreError& e) {
            m.db_problem = e.what();  // refused again: still holding
          }
        }
      }
      if (!m.db_problem.empty()) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        continue;
      }
    }
    try {
      m.irrigation_rejects =
          m.irrigation_rejects_before + m.scheduler->rejected_irrigation_reports();
      const double now = m.now_s();
      if (m.params.climate.enabled) m.drain_climate();
      m.drain_drainage();
      m.drain_canopy();
      m.drain_operator(run, now);
      m.scheduler->advance(now);
      m.watch_fleet(run, visit);
      // The end of a run waits for loose ends: an interrupted visit to go on with and any
      // container recorded off its slot to bring home (a scheduler restarted after its last
      // day must not leave them); not for a UGV that does not answer.
      const bool loose_ends = visit || m.waiting_goes_on() || [&] {
        for (const auto& c : m.scheduler->greenhouse().containers) {
          const auto& loc = m.scheduler->row(c.id).location;
          if (loc != "workstation" && loc != "in_transit") continue;
          if (m.waiting_for(c.id)) continue;
          if (m.carrier_of(c.id) != "?") return true;
        }
        return false;
      }();
      const bool run_over = (run.max_sim_days > 0 && now / 86400.0 >= run.max_sim_days) ||
                            (run.max_visits > 0 && summary.visits >= run.max_visits);
      if (run_over && !loose_ends) break;

      if (!visit) {
        if (auto w = m.take_ready_waiting()) {
          // Go on with an interrupted visit, from what the database says was confirmed.
          const VisitRow v = w->second.row;
          const std::string& after = w->second.after;
          m.visit_ugv = w->first;
          int generation = 1;
          const ResumePoint p = resume_point(m.summarise(v, generation));
          IWM_LOG_WARN("visit_resumed", "visit={} container={} ugv={} step={} resend={} why={}",
                       v.id, v.container_id, m.visit_ugv, step_name(p.step), p.resend_id, p.why);
          if (p.step == VisitStep::Done) {
            m.scheduler->set_location(v.container_id, "slot");
            m.scheduler->end_visit(v.id, v.container_id, now, p.outcome,
                                   p.outcome == "completed" ? "" : "resumed: " + p.why);
            m.progress(run, "[" + v.id + "] visit " + p.outcome + " (closed after " + after +
                                ": " + p.why + ")");
          } else {
            visit = m.make_visit(v.id, v.container_id);
            for (const auto& c : visit->resume(p, generation, wall_s(), after)) m.send(c, v.id);
          }
        }
      }

      if (!visit) m.reconcile_carried(run);
      if (!visit && wall_s() - m.last_recovery_wall_s > 60.0) {
        // A container recorded off its slot with no visit (its return failed, a crash came
        // between two steps, its UGV's visit was given up): the UGV carrying it brings it
        // home before anything else is fetched; carried by none, it is in its slot.
        for (const auto& c : m.scheduler->greenhouse().containers) {
          const auto& loc = m.scheduler->row(c.id).location;
          if ((loc != "workstation" && loc != "in_transit") || m.waiting_for(c.id)) continue;
          const std::string carrier = m.carrier_of(c.id);
          if (carrier == "?") continue;  // a UGV that may carry it does not answer
          if (carrier.empty()) {
            IWM_LOG_WARN("container_accounted", "container={} recorded={} (no UGV carries it: "
                         "in its slot)", c.id, loc);
            m.progress(run, "scheduler: " + c.id + " was recorded " + loc +
                                "; no UGV carries it: it is in its slot");
            m.scheduler->set_location(c.id, "slot");
            m.publish_status(c.id);
            continue;
          }
          m.last_recovery_wall_s = wall_s();
          char vid[64];
          std::snprintf(vid, sizeof(vid), "v%05d-%s", ++visit_serial, c.id.c_str());
          m.scheduler->begin_visit(vid, c.id, now);
          m.visit_ugv = carrier;
          m.store->set_visit_ugv(vid, carrier);
          visit = m.make_visit(vid, c.id);
          ResumePoint p;
          p.step = VisitStep::Return;
          p.why = c.id + " is recorded " + loc + " with no visit running: " + carrier +
                  " returns it";
          IWM_LOG_WARN("container_recovery", "visit={} container={} ugv={}", vid, c.id, carrier);
          for (const auto& cmd : visit->resume(p, 1, wall_s())) m.send(cmd, vid);
          break;
        }
      }

      if (!visit && !run_over) {
        const auto blocked = m.workstation_blocked_by();
        // A container with a visit waiting for its UGV is that visit's, not a new one's.
        const auto free = [&m](const std::string& id) { return !m.waiting_for(id); };
        if (auto id = blocked ? std::nullopt : m.scheduler->due_now(now, free)) {
          std::optional<std::string> ugv;
          bool hearing = false;  // the fleet's first moments: not every member heard yet
          {
            std::lock_guard<std::mutex> lock(m.fleet_mutex);
            hearing = m.fleet->answering_ugvs().size() < m.params.fleet.ugvs.size() &&
                      wall_s() - m.started_wall_s < m.params.fleet.ugv_timeout_s;
            // At the start every member has ugv_timeout_s to be heard, so the first visit
            // goes by the fleet's order and distances, not by whose status arrived first.
            if (!hearing) ugv = m.fleet->choose(m.scheduler->greenhouse().find(*id)->slot);
          }
          if (hearing) {
            // waiting for the rest of the fleet (logged below only once that is over)
          } else if (!ugv) {
            if (wall_s() - m.last_no_ugv_log_s > 30.0) {
              m.last_no_ugv_log_s = wall_s();
              IWM_LOG_WARN("no_ugv_free", "container={} due; no fleet UGV answers free", *id);
              m.progress(run, "scheduler: " + *id + " is due; no UGV of the fleet answers free");
            }
          } else {
            char vid[64];
            std::snprintf(vid, sizeof(vid), "v%05d-%s", ++visit_serial, id->c_str());
            const std::string visit_id = vid;
            visit = m.make_visit(visit_id, *id);
            m.scheduler->begin_visit(visit_id, *id, now);
            m.visit_ugv = *ugv;
            m.store->set_visit_ugv(visit_id, *ugv);
            m.progress(run, "[" + visit_id + "] visit starts (day " +
                                std::to_string(now / 86400.0).substr(0, 5) + ", " + *ugv + ")");
            for (const auto& c : visit->start(wall_s())) m.send(c, visit_id);
          }
        } else if (blocked && wall_s() - m.last_no_ugv_log_s > 30.0) {
          m.last_no_ugv_log_s = wall_s();
          IWM_LOG_WARN("workstation_blocked", "ugv={} (holds a container there, silent)", *blocked);
          m.progress(run, "scheduler: the workstation holds the container of silent UGV " +
                              *blocked + ": no visit until it answers");
        }
      }

      m.check_capacity(run, now);
      if (!visit && wall_s() - last_idle_note > 20.0) {
        // Between visits the sim clock runs on: say where the season is and what comes next.
        const auto next = m.scheduler->plan(now, 7 * 86400.0);
        char line[256];
        if (next.empty()) {
          std::snprintf(line, sizeof(line), "scheduler: day %.2f, no visit due within 7 days",
                        now / 86400.0);
        } else {
          std::snprintf(line, sizeof(line), "scheduler: day %.2f, next visit %s at day %.2f (%s)",
                        now / 86400.0, next.front().container_id.c_str(),
                        next.front().start_s / 86400.0, next.front().reason.c_str());
        }
        m.progress(run, std::string(line) +
                            (m.scheduler->schedule_paused() ? " (schedule paused by an operator)"
                                                            : ""));
        last_idle_note = wall_s();
      }

      auto ev = m.events.pop(std::chrono::milliseconds(50));
      if (visit) {
        std::vector<Command> cmds;
        if (ev) {
          if (const auto* me = std::get_if<MissionEvent>(&*ev)) {
            // The UGV also reports an irrigation command as a mission of its own; that is on
            // record as an irrigation (IrrigationEvent below), not as a fetch/return, and must
            // not move the container.
            const std::string prefix = visit->id() + "/";
            const bool ours = me->mission_id.rfind(prefix, 0) == 0;
            const std::string tail = ours ? me->mission_id.substr(prefix.size()) : std::string();
            const bool is_fetch = tail.find("fetch-") != std::string::npos;
            const bool is_return = tail.find("return-") != std::string::npos;
            if (ours && (is_fetch || is_return)) {
              const char* state = me->outcome == MissionOutcome::Succeeded  ? "succeeded"
                                  : me->outcome == MissionOutcome::Failed   ? "failed"
                                  : me->outcome == MissionOutcome::Rejected ? "rejected"
                                                                            : "active";
              m.store->upsert_mission(me->mission_id, visit->id(), is_fetch ? "fetch" : "return",
                                      visit->container().id, state, me->reason);
              // Only the outstanding mission moves the container (a late status of an earlier
              // mission of this visit, republished after a restart, does not).
              if (me->outcome == MissionOutcome::Succeeded &&
                  me->mission_id == visit->pending_id()) {
                m.scheduler->set_location(visit->container().id, is_fetch ? "workstation" : "slot");
              }
            }
          }
          bool deliver = true;  // a refused irrigation report never reaches the visit
          if (const auto* ie = std::get_if<IrrigationEvent>(&*ev)) {
            if (ie->command_id.rfind(visit->id() + "/", 0) == 0) {
              const auto intake = m.scheduler->record_irrigation(
                  {ie->command_id, visit->id(), visit->container().id, ie->volume_l, ie->status,
                   ie->reason, m.now_s()});
              using Intake = Scheduler::IrrigationIntake;
              if (intake == Intake::UnknownCommand || intake == Intake::BadVolume) {
                IWM_LOG_WARN("irrigation_report_refused",
                             "command={} status={} volume_l={} why={} refused_total={}",
                             ie->command_id, ie->status, ie->volume_l, to_string(intake),
                             m.scheduler->rejected_irrigation_reports());
                deliver = false;  // the visit waits for a valid report or times out
              }
              if (intake == Intake::Duplicate) {
                IWM_LOG_INFO("irrigation_report_duplicate", "command={} (counted once)",
                             ie->command_id);
              }
            }
          }
          if (deliver) cmds = visit->on_event(*ev, wall_s());
        }
        auto tick = visit->on_tick(wall_s());
        cmds.insert(cmds.end(), tick.begin(), tick.end());
        for (const auto& n : visit->take_notes()) {
          m.progress(run, "[" + visit->id() + "] " + step_name(n.step) + ": " + n.text);
        }
        for (const auto& c : cmds) m.send(c, visit->id());
        // Every measurement is on record as soon as it arrives, not only when the visit decides.
        m.store_raw(visit->id());
        if (visit->finished()) {
          m.store_raw(visit->id());
          const double t_end = m.now_s();
          // A visit whose UGV was lost during the fetch never had the container: it is
          // re-planned at once (another UGV), not held off as a visit.
          m.scheduler->end_visit(visit->id(), visit->container().id, t_end, visit->outcome(),
                                 visit->outcome_reason(), !visit->vehicle_lost());
          ++summary.visits;
          if (visit->outcome() == "completed") {
            ++summary.completed;
          } else {
            ++summary.failed;
            if (summary.first_failure.empty())
              summary.first_failure = visit->id() + ": " + visit->outcome_reason();
          }
          summary.water_l += visit->irrigated_l();
          char line[256];
          std::snprintf(line, sizeof(line), "[%s] visit %s%s%s (irrigated %.3f l)",
                        visit->id().c_str(), visit->outcome().c_str(),
                        visit->outcome_reason().empty() ? "" : ": ",
                        visit->outcome_reason().c_str(), visit->irrigated_l());
          m.progress(run, line);
          m.publish_status(visit->container().id);
          m.publish_plan(t_end);
          m.retire_commands();
          visit.reset();
        }
      }
      if (now - last_water_log >= 1800.0) {
        // The belief every half simulated hour, for the report's plots.
        for (const auto& c : m.scheduler->greenhouse().containers) {
          const auto& b = m.scheduler->belief(c.id);
          m.store->add_water_sample(c.id, {now, b.state().depletion_mm, b.sigma_mm()});
        }
        last_water_log = now;
      }
      if (wall_s() - last_status > 5.0) {
        for (const auto& c : m.scheduler->greenhouse().containers) m.publish_status(c.id);
        m.publish_plan(m.now_s());
        last_status = wall_s();
      }
    } catch (const StoreError& e) {
      m.db_problem = e.what();
      m.db_probe_wall_s = wall_s();
      m.database_ok = false;
      IWM_LOG_ERROR("database_unwritable",
                    "{}; no command is sent and no visit started until it takes writes again",
                    e.what());
      m.health->set_problem(std::string("database refuses writes (") + e.what() +
                            "): no command sent until it takes them");
      m.progress(run, std::string("scheduler: the database refuses writes (") + e.what() +
                          "): holding every command until it takes them");
    }
  }
  // Let reliable readers get the last status before the participant goes.
  for (const auto& c : m.scheduler->greenhouse().containers) m.publish_status(c.id);
  m.status_w->wait_for_acknowledgments(std::chrono::milliseconds(2000));
  m.assessment_w->wait_for_acknowledgments(std::chrono::milliseconds(2000));
  return summary;
}

}  // namespace iwm::scheduler
