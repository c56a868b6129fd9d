#include "iwm/ugv/ugv_node.hpp"

#include <atomic>
#include <map>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "iwm/common/log.hpp"
#include "iwm/dds/cdr.hpp"
#include "iwm/dds/convert.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/health.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm::ugv {

namespace {

MissionType from_msg(msg::MissionType t) {
  switch (t) {
    case msg::MissionType::MISSION_RETURN:
      return MissionType::Return;
    case msg::MissionType::MISSION_IRRIGATE:
      return MissionType::Irrigate;
    default:
      return MissionType::Fetch;
  }
}

msg::MissionType to_msg(MissionType t) {
  switch (t) {
    case MissionType::Return:
      return msg::MissionType::MISSION_RETURN;
    case MissionType::Irrigate:
      return msg::MissionType::MISSION_IRRIGATE;
    default:
      return msg::MissionType::MISSION_FETCH;
  }
}

msg::MissionState to_msg(MissionState s) {
  switch (s) {
    case MissionState::Accepted:
      return msg::MissionState::MISSION_ACCEPTED;
    case MissionState::Active:
      return msg::MissionState::MISSION_ACTIVE;
    case MissionState::Succeeded:
      return msg::MissionState::MISSION_SUCCEEDED;
    case MissionState::Failed:
      return msg::MissionState::MISSION_FAILED;
    default:
      return msg::MissionState::MISSION_REJECTED;
  }
}

}  // namespace

struct UgvNode::Impl {
  Impl(std::unique_ptr<UgvCore> c, UgvNodeOptions o)
      : core(std::move(c)),
        options(std::move(o)),
        ledger(common::open_ledger(options.service.state, "ugv.db",
                                   "ugv/" + core->params().ugv_id + "/domain-" +
                                       std::to_string(options.domain))),
        participant(dds::ParticipantOptions{options.domain, "iwm_ugv", options.profile_file}),
        status_writer(participant, dds::topics::kUgvStatus),
        event_writer(participant, dds::topics::kIrrigationEvent),
        mission_reader(participant, dds::topics::kUgvMission,
                       [this](const msg::UgvMission& m) {
                         std::lock_guard<std::mutex> lock(inbox_mutex);
                         missions.push_back(m);
                       }),
        command_reader(participant, dds::topics::kIrrigationCommand,
                       [this](const msg::IrrigationCommand& cmd) {
                         std::lock_guard<std::mutex> lock(inbox_mutex);
                         commands.push_back(cmd);
                       }),
        health(participant) {
    dds::expect_matched(health, mission_reader, std::string("reader ") + dds::topics::kUgvMission.name,
                        "iwm_scheduler");
    dds::expect_matched(health, status_writer,
                        std::string("writer ") + dds::topics::kUgvStatus.name, "iwm_scheduler");
    dds::expect_matched(health, event_writer,
                        std::string("writer ") + dds::topics::kIrrigationEvent.name, "iwm_scheduler");
    health.rejects([this] { return rejects.load(); });
    health.counter("ledger.executed", [this] { return double(ledger->stats().executed); });
    health.counter("ledger.repeats", [this] { return double(ledger->stats().repeats); });
    health.counter("ledger.interrupted", [this] { return double(ledger->stats().interrupted); });
    health.counter("ledger.conflicts", [this] { return double(ledger->stats().conflicts); });
    health.counter("ledger.write_errors", [this] { return double(ledger->stats().write_errors); });
    health.counter("odometry_m", [this] { return odometry_m.load(); });
    health.counter("commands.for_other_ugvs", [this] { return double(for_other_ugvs.load()); });
    health.start();
  }

  msg::UgvStatus publish(const Status& s) {
    msg::UgvStatus m;
    m.ugv_id(s.ugv_id);
    m.header(dds::make_header(wall.now(), "greenhouse", status_seq));
    m.mission_id(s.mission_id);
    m.mission_type(to_msg(s.mission_type));
    m.mission_state(to_msg(s.mission_state));
    m.reason(s.reason);
    m.location(s.location);
    m.carrying(s.carrying);
    m.progress(s.progress);
    m.odometry_m(s.odometry_m);
    status_writer.write(m);
    return m;
  }

  msg::IrrigationEvent publish(const IrrigationEvent& e) {
    msg::IrrigationEvent m;
    m.command_id(e.command_id);
    m.header(dds::make_header(wall.now(), "greenhouse", event_seq));
    m.container_id(e.container_id);
    m.status(e.status);
    m.reason(e.reason);
    m.volume_l(e.volume_l);
    event_writer.write(m);
    IWM_LOG_INFO("irrigation_event", "command={} container={} status={} volume_l={:.3f} reason={}",
                 e.command_id, e.container_id, e.status, e.volume_l, e.reason);
    return m;
  }

  static bool terminal(MissionState st) {
    return st == MissionState::Succeeded || st == MissionState::Failed ||
           st == MissionState::Rejected;
  }

  /// Stores a command's answer; a failure to write is logged (the answer is still published).
  void finish(const std::string& key, const std::string& answer) {
    try {
      ledger->finish(key, answer);
    } catch (const common::LedgerError& e) {
      IWM_LOG_ERROR("ledger_write_failed", "id={} error=\"{}\"", key, e.what());
    }
  }

  /// Admits a command through the ledger; nullopt when the ledger cannot record it (then it
  /// is not run: refused, and the sender may send it again).
  std::optional<common::CommandLedger::Admission> admit(const std::string& key,
                                                        const std::string& signature) {
    try {
      return ledger->admit(key, signature);
    } catch (const common::LedgerError& e) {
      IWM_LOG_ERROR("ledger_write_failed", "id={} error=\"{}\"", key, e.what());
      return std::nullopt;
    }
  }

  void handle_mission(const msg::UgvMission& m) {
    using Action = common::CommandLedger::Action;
    const Mission mission{m.mission_id(), from_msg(m.type()), m.container_id(), m.slot(),
                          m.volume_l()};
    auto refuse = [&](MissionState state, const std::string& why) {
      Status s = core->status();
      s.mission_id = m.mission_id();
      s.mission_type = mission.type;
      s.mission_state = state;
      s.reason = why;
      s.progress = 0.0;
      IWM_LOG_WARN("mission_refused", "mission={} state={} reason=\"{}\"", m.mission_id(),
                   mission_state_name(state), why);
      return publish(s);
    };
    if (m.ugv_id() != core->params().ugv_id) {
      // A fleet shares the topic: a mission for another UGV is not this one's to answer.
      if (!m.ugv_id().empty()) {
        ++for_other_ugvs;
        return;
      }
      ++rejects;
      refuse(MissionState::Rejected,
             "ugv_id is empty: a mission names the UGV that runs it (in a fleet every UGV "
             "would run it)");
      return;
    }
    if (m.mission_id().empty()) {
      core->submit(mission);  // rejected by the core (empty id), status published below
      return;
    }
    const std::string key = "mission:" + m.mission_id();
    const auto a = admit(key, dds::signature_of(m));
    if (!a) {
      refuse(MissionState::Rejected, "cannot record the mission (ledger not writable)");
      ledger->forget(key);
      return;
    }
    switch (a->action) {
      case Action::Execute:
        break;
      case Action::Repeat: {
        // The mission's recorded end, with where the UGV is now.
        auto stored = dds::from_cdr<msg::UgvStatus>(a->entry.answer);
        const Status now = core->status();
        Status s = now;
        s.mission_id = m.mission_id();
        s.mission_type = mission.type;
        if (stored) {
          s.mission_state = MissionState::Succeeded;
          if (stored->mission_state() == msg::MissionState::MISSION_FAILED) {
            s.mission_state = MissionState::Failed;
          } else if (stored->mission_state() == msg::MissionState::MISSION_REJECTED) {
            s.mission_state = MissionState::Rejected;
          }
          s.reason = stored->reason();
          s.progress = stored->progress();
        }
        IWM_LOG_INFO("mission_duplicate", "mission={} state={}", m.mission_id(),
                     mission_state_name(s.mission_state));
        publish(s);
        return;
      }
      case Action::InProgress:
        if (auto st = core->mission_status(m.mission_id())) {
          IWM_LOG_INFO("mission_duplicate", "mission={} state={} (running)", m.mission_id(),
                       mission_state_name(st->mission_state));
          publish(*st);
        }
        return;
      case Action::Interrupted: {
        // A previous UGV process died with it accepted or running: never run it twice.
        const auto out = refuse(MissionState::Failed,
                                "interrupted by a restart of the UGV service; not run again");
        finish(key, dds::to_cdr(out));
        return;
      }
      case Action::Conflict:
        ++rejects;
        refuse(MissionState::Rejected, "mission_id reused for another mission");
        return;
    }
    const auto r = core->submit(mission);
    inflight_missions[m.mission_id()] = key;
    if (r.duplicate) {  // the core's own record of it (cannot happen past the ledger)
      publish(r.status);
    }
  }

  void handle_command(const msg::IrrigationCommand& c) {
    using Action = common::CommandLedger::Action;
    auto event = [&](const std::string& status, const std::string& why) {
      return publish(IrrigationEvent{c.command_id(), c.container_id(), status, why, c.volume_l()});
    };
    if (c.ugv_id() != core->params().ugv_id) {
      if (!c.ugv_id().empty()) {
        ++for_other_ugvs;
        return;
      }
      ++rejects;
      IWM_LOG_WARN("command_refused", "command={} reason=\"ugv_id is empty\"", c.command_id());
      event("rejected",
            "ugv_id is empty: an irrigation command names the UGV that applies it (in a fleet "
            "every UGV would apply it)");
      return;
    }
    if (c.command_id().empty()) {
      core->submit_irrigation(c.command_id(), c.container_id(), c.volume_l());
      return;
    }
    const std::string key = "irrigation:" + c.command_id();
    const auto a = admit(key, dds::signature_of(c));
    if (!a) {
      event("rejected", "cannot record the command (ledger not writable)");
      ledger->forget(key);
      return;
    }
    switch (a->action) {
      case Action::Execute:
        break;
      case Action::Repeat:
        if (auto stored = dds::from_cdr<msg::IrrigationEvent>(a->entry.answer)) {
          IWM_LOG_INFO("command_duplicate", "command={} status={} (the recorded event again)",
                       c.command_id(), stored->status());
          event_writer.write(*stored);
        } else {
          IWM_LOG_ERROR("ledger_answer_unreadable", "command={}", c.command_id());
        }
        return;
      case Action::InProgress:
        IWM_LOG_INFO("command_duplicate", "command={} (running)", c.command_id());
        return;
      case Action::Interrupted: {
        const auto out = event("failed",
                               "interrupted by a restart of the UGV service; how much was applied "
                               "is unknown; not run again");
        finish(key, dds::to_cdr(out));
        return;
      }
      case Action::Conflict:
        ++rejects;
        event("rejected", "command_id reused for another command");
        return;
    }
    inflight_commands[c.command_id()] = key;
    const auto r = core->submit_irrigation(c.command_id(), c.container_id(), c.volume_l());
    if (r.duplicate && r.event) publish(*r.event);
  }

  void handle_inputs() {
    std::vector<msg::UgvMission> ms;
    std::vector<msg::IrrigationCommand> cs;
    {
      std::lock_guard<std::mutex> lock(inbox_mutex);
      ms.swap(missions);
      cs.swap(commands);
    }
    for (const auto& m : ms) handle_mission(m);
    for (const auto& c : cs) handle_command(c);
  }

  /// Publishes a status change; a mission's end goes on record in the ledger first, with
  /// where the vehicle is now.
  void on_status(const Status& s) {
    auto it = inflight_missions.find(s.mission_id);
    const bool ends = it != inflight_missions.end() && terminal(s.mission_state);
    msg::UgvStatus m = publish(s);
    if (ends) {
      save_where();
      finish(it->second, dds::to_cdr(m));
      inflight_missions.erase(it);
    }
  }

  void save_where() {
    const auto w = core->where();
    nlohmann::json j;
    j["place"] = w.place;
    j["carrying"] = w.carrying;
    j["location"] = w.location;
    j["fetched_from"] = w.fetched_from;
    j["odometry_m"] = w.odometry_m;
    try {
      ledger->set_value("where", j.dump());
    } catch (const common::LedgerError& e) {
      IWM_LOG_ERROR("ledger_write_failed", "id=where error=\"{}\"", e.what());
    }
  }

  /// A restarted UGV goes on from where its last mission ended (not empty at home).
  void restore_where() {
    const auto text = ledger->value("where");
    if (!text) return;
    try {
      const auto j = nlohmann::json::parse(*text);
      UgvCore::Where w;
      w.place = j.at("place").get<std::string>();
      w.carrying = j.at("carrying").get<std::vector<std::string>>();
      w.location = j.at("location").get<std::map<std::string, std::string>>();
      w.fetched_from = j.at("fetched_from").get<std::map<std::string, std::string>>();
      w.odometry_m = j.at("odometry_m").get<double>();
      if (const auto why = core->restore(w)) {
        IWM_LOG_WARN("state_not_restored", "reason=\"{}\" (starting empty at home)", *why);
        return;
      }
      std::string carrying;
      for (const auto& c : w.carrying) carrying += (carrying.empty() ? "" : ",") + c;
      IWM_LOG_INFO("state_restored", "place={} carrying={} odometry_m={:.1f}", w.place, carrying,
                   w.odometry_m);
    } catch (const std::exception& e) {
      IWM_LOG_WARN("state_not_restored", "reason=\"unreadable: {}\" (starting empty at home)",
                   e.what());
    }
  }

  void on_event(const IrrigationEvent& e) {
    msg::IrrigationEvent m = publish(e);
    if (auto it = inflight_commands.find(e.command_id); it != inflight_commands.end()) {
      finish(it->second, dds::to_cdr(m));
      inflight_commands.erase(it);
    }
  }

  void run() {
    using clock = std::chrono::steady_clock;
    const auto period = std::chrono::duration<double>(options.service.wall_period_s);
    auto last = clock::now();
    auto next = last;
    double since_status = 1e9;
    while (running.load()) {
      next += std::chrono::duration_cast<clock::duration>(period);
      std::this_thread::sleep_until(next);
      const auto now = clock::now();
      const double wall_dt = std::min(std::chrono::duration<double>(now - last).count(),
                                      5.0 * options.service.wall_period_s);
      last = now;
      if (now - next > std::chrono::seconds(1)) next = now;

      health.loop_tick(wall_dt * 1e3);
      handle_inputs();
      core->step(wall_dt * options.service.time_scale);
      odometry_m.store(core->odometry_m());
      const auto changes = core->take_status_changes();
      for (const auto& s : changes) {
        IWM_LOG_INFO("mission_state",
                     "mission={} type={} state={} location={} carrying={} "
                     "odometry_m={:.1f} reason={}",
                     s.mission_id, mission_type_name(s.mission_type),
                     mission_state_name(s.mission_state), s.location, s.carrying, s.odometry_m,
                     s.reason);
        on_status(s);
      }
      for (const auto& e : core->take_irrigation_events()) on_event(e);
      since_status += wall_dt;
      if (!changes.empty()) since_status = 0.0;
      if (since_status >= 1.0 / options.service.status_rate_hz) {
        since_status = 0.0;
        publish(core->status());
      }
    }
  }

  std::unique_ptr<UgvCore> core;
  UgvNodeOptions options;
  std::unique_ptr<common::CommandLedger> ledger;
  std::map<std::string, std::string> inflight_missions;  // mission id -> ledger key
  std::map<std::string, std::string> inflight_commands;  // command id -> ledger key
  common::WallClock wall;
  dds::Participant participant;
  dds::Writer<msg::UgvStatus> status_writer;
  dds::Writer<msg::IrrigationEvent> event_writer;
  std::mutex inbox_mutex;
  std::vector<msg::UgvMission> missions;
  std::vector<msg::IrrigationCommand> commands;
  dds::Reader<msg::UgvMission> mission_reader;
  dds::Reader<msg::IrrigationCommand> command_reader;
  std::atomic<std::uint64_t> rejects{0};  // commands refused (conflicts, unwritable ledger)
  std::atomic<double> odometry_m{0.0};
  std::atomic<std::uint64_t> for_other_ugvs{0};  // missions and commands addressed to another UGV
  dds::HealthReporter health;  // after the endpoints it watches
  std::uint64_t status_seq = 0;
  std::uint64_t event_seq = 0;
  std::atomic<bool> running{false};
  std::thread thread;
};

UgvNode::UgvNode(std::unique_ptr<UgvCore> core, UgvNodeOptions options)
    : impl_(std::make_unique<Impl>(std::move(core), std::move(options))) {
  impl_->restore_where();
  impl_->publish(impl_->core->status());
  IWM_LOG_INFO("ready", "service={} ugv_id={} time_scale={}", "ugv", impl_->core->params().ugv_id,
               impl_->options.service.time_scale);
}

UgvNode::~UgvNode() { stop(); }

bool UgvNode::restart_requested() const { return impl_->health.restart_requested(); }

void UgvNode::start() {
  if (impl_->running.exchange(true)) return;
  impl_->thread = std::thread([this] { impl_->run(); });
}

void UgvNode::stop() {
  if (!impl_ || !impl_->running.exchange(false)) return;
  if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace iwm::ugv
