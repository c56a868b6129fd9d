#include "iwm/dashboard/dashboard_node.hpp"

#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <mutex>
#include <random>

#include "iwm/common/clock.hpp"
#include "iwm/common/log.hpp"
#include "iwm/dds/convert.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/health.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm::dashboard {

namespace {
namespace t = dds::topics;

double seconds(const msg::Time& m) { return common::to_seconds(dds::from_msg_time(m)); }

const char* state_name(msg::MissionState s) {
  switch (s) {
    case msg::MissionState::MISSION_ACCEPTED: return "accepted";
    case msg::MissionState::MISSION_ACTIVE: return "active";
    case msg::MissionState::MISSION_SUCCEEDED: return "succeeded";
    case msg::MissionState::MISSION_FAILED: return "failed";
    default: return "rejected";
  }
}

std::string random_tag() {
  std::random_device rd;
  char b[16];
  std::snprintf(b, sizeof(b), "%08x", static_cast<unsigned>(rd()));
  return b;
}
}  // namespace

struct DashboardNode::Impl {
  Impl(const NodeOptions& o, LiveState& l)
      : live(l),
        participant(dds::ParticipantOptions{o.domain, "iwm_dashboard", o.profile_file}),
        command_w(participant, t::kOperatorCommand),
        status_r(participant, t::kContainerStatus,
                 [this](const msg::ContainerStatus& s) {
                   ContainerLive c;
                   c.id = s.container_id();
                   c.slot = s.slot();
                   c.texture = s.texture();
                   c.location = s.location();
                   c.depletion_mm = s.depletion_mm();
                   c.sigma_mm = s.depletion_sigma_mm();
                   c.taw_mm = s.taw_mm();
                   c.raw_mm = s.raw_mm();
                   c.available_water_pct = s.available_water_pct();
                   c.last_visit_s = s.visits() > 0 ? seconds(s.last_visit()) : -1.0;
                   c.next_due_s = seconds(s.next_visit_due());
                   if (c.next_due_s > 1e11) c.next_due_s = -1;  // "never" in the status
                   c.last_irrigation_l = s.last_irrigation_l();
                   c.visits = static_cast<int>(s.visits());
                   c.operator_hold = s.operator_hold();
                   c.stamp_s = seconds(s.header().stamp());
                   live.on_status(c);
                 }),
        assessment_r(participant, t::kSoilAssessment,
                     [this](const msg::SoilAssessment& s) {
                       AssessmentLive a;
                       a.container_id = s.container_id();
                       a.visit_id = s.visit_id();
                       a.band = s.band();
                       a.time_s = seconds(s.header().stamp());
                       a.available_water_pct = s.available_water_pct();
                       a.sigma_pct = s.sigma_pct();
                       a.confidence = s.confidence();
                       for (const auto& m : s.modalities()) {
                         a.modalities.push_back({m.modality(), m.valid(), m.available_water_pct(),
                                                 m.sigma_pct()});
                       }
                       live.on_assessment(a);
                     }),
        plan_r(participant, t::kPlan,
               [this](const msg::Plan& p) {
                 std::vector<PlannedLive> v;
                 for (const auto& x : p.visits()) {
                   v.push_back({x.container_id(), x.reason(), seconds(x.due())});
                 }
                 live.on_plan(v, p.paused(), seconds(p.header().stamp()));
               }),
        health_r(participant, t::kHealth,
                 [this](const msg::Health& m) {
                   HealthLive h;
                   h.service = m.service();
                   h.host = m.host();
                   h.state = m.state();
                   h.detail = m.detail();
                   h.pid = m.pid();
                   h.uptime_s = m.uptime_s();
                   h.loop_time_ms = m.loop_time_ms();
                   h.rejects = m.rejects();
                   h.resident_memory_bytes = m.resident_memory_bytes();
                   h.unmatched_peers = m.unmatched_peers();
                   h.received = std::chrono::system_clock::now();
                   live.on_health(std::move(h));
                 }),
        ugv_r(participant, t::kUgvStatus,
              [this](const msg::UgvStatus& s) {
                live.on_ugv({s.ugv_id(), s.mission_id(), state_name(s.mission_state()),
                             s.location(), s.carrying(), s.reason(), s.progress(), s.odometry_m()});
              }),
        irrigation_r(participant, t::kIrrigationEvent,
                     [this](const msg::IrrigationEvent& e) {
                       live.on_event({"irrigation", e.command_id(), e.container_id(), e.status(),
                                      e.reason(), "", e.volume_l(), seconds(e.header().stamp())});
                     }),
        operator_r(participant, t::kOperatorEvent,
                   [this](const msg::OperatorEvent& e) {
                     live.on_event({"operator", e.command_id(), e.container_id(), e.status(),
                                    e.reason(), e.action(), 0.0, seconds(e.header().stamp())});
                     std::lock_guard<std::mutex> lock(answers_mutex);
                     answers[e.command_id()] = {e.command_id(), e.status(), e.reason(), true};
                     answered.notify_all();
                   }),
        health(participant) {
    if (o.sim_truth) {
      truth_r = std::make_unique<dds::Reader<msg::SimTruth>>(
          participant, t::kSimTruth, [this](const msg::SimTruth& s) {
            live.on_truth({s.container_id(), seconds(s.header().stamp()), s.available_water_pct()});
          });
    }
    dds::expect_matched(health, command_w, std::string("writer ") + t::kOperatorCommand.name,
                        "iwm_scheduler");
    dds::expect_matched(health, status_r, std::string("reader ") + t::kContainerStatus.name,
                        "iwm_scheduler");
    health.counter("actions.sent", [this] { return static_cast<double>(sent.load()); });
    health.start();
  }

  LiveState& live;
  dds::Participant participant;
  dds::Writer<msg::OperatorCommand> command_w;
  dds::Reader<msg::ContainerStatus> status_r;
  dds::Reader<msg::SoilAssessment> assessment_r;
  dds::Reader<msg::Plan> plan_r;
  dds::Reader<msg::Health> health_r;
  dds::Reader<msg::UgvStatus> ugv_r;
  dds::Reader<msg::IrrigationEvent> irrigation_r;
  dds::Reader<msg::OperatorEvent> operator_r;
  std::unique_ptr<dds::Reader<msg::SimTruth>> truth_r;
  dds::HealthReporter health;  // after the endpoints it watches

  std::mutex answers_mutex;
  std::condition_variable answered;
  std::map<std::string, ActionResult> answers;
  const std::string tag = random_tag();
  std::atomic<std::uint64_t> sent{0};
  std::uint64_t seq = 0;
  std::mutex send_mutex;
};

DashboardNode::DashboardNode(const NodeOptions& o, LiveState& live)
    : impl_(std::make_unique<Impl>(o, live)) {}

DashboardNode::~DashboardNode() = default;

bool DashboardNode::restart_requested() const { return impl_->health.restart_requested(); }

ActionResult DashboardNode::send(const OperatorAction& a, std::chrono::milliseconds wait) {
  auto& m = *impl_;
  msg::OperatorCommand c;
  {
    std::lock_guard<std::mutex> lock(m.send_mutex);
    const std::uint64_t n = ++m.sent;
    // Unique across dashboards and restarts: the scheduler executes an id once.
    c.command_id("op-" + m.tag + "-" + std::to_string(n));
    c.header(dds::make_header(common::WallClock().now(), "greenhouse", m.seq));
  }
  c.action(a.action);
  c.container_id(a.container_id);
  c.volume_ml(a.volume_ml);
  c.hours(a.hours);
  c.source(a.source);
  ActionResult r{c.command_id(), "sent", "", false};
  if (!m.command_w.write(c)) {
    r.reason = "the command could not be written to DDS";
    return r;
  }
  IWM_LOG_INFO("operator_action", "command={} action={} container={} source=\"{}\"",
               c.command_id(), a.action, a.container_id, a.source);
  std::unique_lock<std::mutex> lock(m.answers_mutex);
  m.answered.wait_for(lock, wait, [&] { return m.answers.count(c.command_id()) != 0; });
  const auto it = m.answers.find(c.command_id());
  if (it != m.answers.end()) {
    r = it->second;
    m.answers.erase(it);
  }
  if (m.answers.size() > 1000) m.answers.clear();  // answers to commands nobody waits for
  return r;
}

}  // namespace iwm::dashboard
