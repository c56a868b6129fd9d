#include "iwm/ugv/ugv_node.hpp"

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

#include "iwm/common/log.hpp"
#include "iwm/dds/convert.hpp"
#include "iwm/dds/endpoint.hpp"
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
                       }) {}

  void publish(const Status& s) {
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
  }

  void publish(const IrrigationEvent& e) {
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
  }

  void handle_inputs() {
    std::vector<msg::UgvMission> ms;
    std::vector<msg::IrrigationCommand> cs;
    {
      std::lock_guard<std::mutex> lock(inbox_mutex);
      ms.swap(missions);
      cs.swap(commands);
    }
    for (const auto& m : ms) {
      const Mission mission{m.mission_id(), from_msg(m.type()), m.container_id(), m.slot(),
                            m.volume_l()};
      const auto r = core->submit(mission);
      if (r.duplicate) {
        IWM_LOG_INFO("mission_duplicate", "mission={} state={}", m.mission_id(),
                     mission_state_name(r.status.mission_state));
        publish(r.status);
      }
    }
    for (const auto& c : cs) {
      const auto r = core->submit_irrigation(c.command_id(), c.container_id(), c.volume_l());
      if (r.duplicate) {
        IWM_LOG_INFO("command_duplicate", "command={}", c.command_id());
        if (r.event) publish(*r.event);
      }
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

      handle_inputs();
      core->step(wall_dt * options.service.time_scale);
      const auto changes = core->take_status_changes();
      for (const auto& s : changes) {
        IWM_LOG_INFO("mission_state",
                     "mission={} type={} state={} location={} carrying={} "
                     "odometry_m={:.1f} reason={}",
                     s.mission_id, mission_type_name(s.mission_type),
                     mission_state_name(s.mission_state), s.location, s.carrying, s.odometry_m,
                     s.reason);
        publish(s);
      }
      for (const auto& e : core->take_irrigation_events()) publish(e);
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
  common::WallClock wall;
  dds::Participant participant;
  dds::Writer<msg::UgvStatus> status_writer;
  dds::Writer<msg::IrrigationEvent> event_writer;
  std::mutex inbox_mutex;
  std::vector<msg::UgvMission> missions;
  std::vector<msg::IrrigationCommand> commands;
  dds::Reader<msg::UgvMission> mission_reader;
  dds::Reader<msg::IrrigationCommand> command_reader;
  std::uint64_t status_seq = 0;
  std::uint64_t event_seq = 0;
  std::atomic<bool> running{false};
  std::thread thread;
};

UgvNode::UgvNode(std::unique_ptr<UgvCore> core, UgvNodeOptions options)
    : impl_(std::make_unique<Impl>(std::move(core), std::move(options))) {
  impl_->publish(impl_->core->status());
  IWM_LOG_INFO("ready", "service={} ugv_id={} time_scale={}", "ugv", impl_->core->params().ugv_id,
               impl_->options.service.time_scale);
}

UgvNode::~UgvNode() { stop(); }

void UgvNode::start() {
  if (impl_->running.exchange(true)) return;
  impl_->thread = std::thread([this] { impl_->run(); });
}

void UgvNode::stop() {
  if (!impl_ || !impl_->running.exchange(false)) return;
  if (impl_->thread.joinable()) impl_->thread.join();
}

}  // namespace iwm::ugv
