#include "arm_node.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <vector>

#include "iwm/arm/pose.hpp"
#include "iwm/common/clock.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/dds/cdr.hpp"
#include "iwm/dds/convert.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm::arm {

namespace {
using Clock = std::chrono::steady_clock;
namespace msg = iwm::msg;

msg::SamplePhase to_msg(Phase p) {
  switch (p) {
    case Phase::Idle:
      return msg::SamplePhase::SAMPLE_PHASE_QUEUED;
    case Phase::Approach:
      return msg::SamplePhase::SAMPLE_PHASE_APPROACH;
    case Phase::Descend:
      return msg::SamplePhase::SAMPLE_PHASE_DESCEND;
    case Phase::Hold:
      return msg::SamplePhase::SAMPLE_PHASE_HOLD;
    case Phase::Retract:
      return msg::SamplePhase::SAMPLE_PHASE_RETRACT;
    case Phase::Done:
      return msg::SamplePhase::SAMPLE_PHASE_DONE;
  }
  return msg::SamplePhase::SAMPLE_PHASE_QUEUED;
}

SampleRequest from_msg(const msg::SampleRequest& m) {
  SampleRequest r;
  r.request_id = m.request_id();
  r.container_id = m.container_id();
  r.target = iwm::dds::from_msg(m.target());
  r.surface_normal = iwm::dds::from_msg(m.surface_normal());
  r.force_n = m.force_n();
  r.max_depth_m = m.max_depth_m();
  r.hold_s = m.hold_s();
  r.approach_yaw_rad = m.approach_yaw_rad();
  return r;
}

Eigen::Matrix3d blend(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, double w) {
  const Eigen::Quaterniond qa(a), qb(b);
  return qa.slerp(std::clamp(w, 0.0, 1.0), qb).toRotationMatrix();
}
}  // namespace

ArmNode::ArmNode(const ArmConfig& config, const iwm::common::Workstation& ws,
                 const iwm::dds::ParticipantOptions& participant, iwm::dds::Ros2Options ros2)
    : config_(config),
      ws_(ws),
      period_hist_(std::make_unique<std::atomic<std::uint32_t>[]>(kPeriodBins)) {
  for (int i = 0; i < kPeriodBins; ++i) period_hist_[i].store(0, std::memory_order_relaxed);
  observe_flange_ = observation_flange_pose(ws_);
  home_tip_ = tip_of(observe_flange_, config_.service.tool_length_m);
  const IkResult ik = kin_.inverse(observe_flange_, seed_towards(observe_flange_.translation()));
  if (!ik.converged) {
    IWM_LOG_WARN("observation_pose_ik",
                 "converged=false position_error_m={} orientation_error_rad={}", ik.position_error,
                 ik.orientation_error);
  }
  q_ = ik.q;

  ledger_ = iwm::common::open_ledger(config_.state, "arm.db",
                                     "arm/domain-" + std::to_string(participant.domain));
  seq_result_ = ledger_->counter("result_seq");
  participant_ = std::make_unique<iwm::dds::Participant>(participant);
  namespace t = iwm::dds::topics;
  state_writer_ = std::make_unique<iwm::dds::Writer<msg::ArmState>>(*participant_, t::kArmState);
  feedback_writer_ =
      std::make_unique<iwm::dds::Writer<msg::SampleFeedback>>(*participant_, t::kSampleFeedback);
  result_writer_ =
      std::make_unique<iwm::dds::Writer<msg::SampleResult>>(*participant_, t::kSampleResult);
  request_reader_ = std::make_unique<iwm::dds::Reader<msg::SampleRequest>>(
      *participant_, t::kSampleRequest, [this](const msg::SampleRequest& r) {
        std::lock_guard<std::mutex> lock(inbox_mutex_);
        inbox_.push_back(r);
      });
  view_result_writer_ =
      std::make_unique<iwm::dds::Writer<msg::ViewResult>>(*participant_, t::kViewResult);
  view_reader_ = std::make_unique<iwm::dds::Reader<msg::ViewRequest>>(
      *participant_, t::kViewRequest, [this](const msg::ViewRequest& r) {
        std::lock_guard<std::mutex> lock(inbox_mutex_);
        view_inbox_.push_back(r);
      });
  device_ = make_arm_device(config_, ws_, *participant_);
  ros2_ = iwm::dds::make_ros2_mirror<iwm::dds::Ros2JointStateMirror>(*participant_, ros2);
  IWM_LOG_INFO("arm_backend", "backend={}", device_->name());
  health_ = std::make_unique<iwm::dds::HealthReporter>(*participant_);
  iwm::dds::expect_matched(*health_, *request_reader_,
                           std::string("reader ") + t::kSampleRequest.name, "iwm_scheduler");
  iwm::dds::expect_matched(*health_, *result_writer_,
                           std::string("writer ") + t::kSampleResult.name, "iwm_scheduler");
  health_->rejects([this] { return rejects_.load(); });
  health_->counter("control.period_p99_us", [this] { return loop_stats().p99_us; });
  health_->counter("control.overruns", [this] { return double(loop_stats().overruns); });
  health_->counter("ledger.executed", [this] { return double(ledger_->stats().executed); });
  health_->counter("ledger.repeats", [this] { return double(ledger_->stats().repeats); });
  health_->counter("ledger.interrupted", [this] { return double(ledger_->stats().interrupted); });
  health_->counter("ledger.write_errors", [this] { return double(ledger_->stats().write_errors); });
}

ArmNode::~ArmNode() { stop(); }

void ArmNode::start() {
  if (running_) return;
  running_ = true;
  control_thread_ = std::thread([this] { control_loop(); });
  publisher_thread_ = std::thread([this] { publisher_loop(); });
  health_->start();
  IWM_LOG_INFO("ready", "service={}", "arm");
}

void ArmNode::run() {
  start();
  while (!iwm::common::shutdown_requested()) {
    iwm::common::wait_for_shutdown(std::chrono::milliseconds(200));
  }
  stop();
  const LoopStats s = loop_stats();
  IWM_LOG_INFO("control_loop_stats",
               "ticks={} period_p50_us={:.1f} period_p99_us={:.1f} max_us={:.1f} overruns={}",
               s.ticks, s.p50_us, s.p99_us, s.max_us, s.overruns);
}

void ArmNode::stop() {
  running_ = false;
  if (control_thread_.joinable()) control_thread_.join();
  if (publisher_thread_.joinable()) publisher_thread_.join();
}

LoopStats ArmNode::loop_stats() const {
  LoopStats s;
  s.ticks = ticks_.load(std::memory_order_relaxed);
  s.overruns = overruns_.load(std::memory_order_relaxed);
  s.max_us = max_period_us_.load(std::memory_order_relaxed);
  long total = 0;
  for (int i = 0; i < kPeriodBins; ++i) total += period_hist_[i].load(std::memory_order_relaxed);
  if (total == 0) return s;
  const long at50 = (total - 1) / 2, at99 = (total - 1) * 99 / 100;
  long seen = 0;
  bool have50 = false;
  for (int i = 0; i < kPeriodBins; ++i) {
    seen += period_hist_[i].load(std::memory_order_relaxed);
    if (!have50 && seen > at50) {
      s.p50_us = i + 0.5;
      have50 = true;
    }
    if (seen > at99) {
      s.p99_us = i + 0.5;
      break;
    }
  }
  return s;
}

void ArmNode::setup_realtime() {
  if (config_.service.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
      IWM_LOG_WARN("realtime_unavailable", "what=mlockall error={}", std::strerror(errno));
    } else {
      IWM_LOG_INFO("realtime", "what=mlockall ok=true");
    }
  }
  const int prio = config_.service.realtime_priority;
  if (prio <= 0) return;
  sched_param sp{};
  sp.sched_priority = prio;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  if (rc != 0) {
    IWM_LOG_WARN("realtime_unavailable", "what=SCHED_FIFO priority={} error={}", prio,
                 std::strerror(rc));
  } else {
    IWM_LOG_INFO("realtime", "what=SCHED_FIFO priority={} ok=true", prio);
  }
}

namespace {
void add_ns(timespec& t, long ns) {
  t.tv_nsec += ns;
  while (t.tv_nsec >= 1000000000L) {
    t.tv_nsec -= 1000000000L;
    ++t.tv_sec;
  }
}
long diff_ns(const timespec& a, const timespec& b) {
  return (a.tv_sec - b.tv_sec) * 1000000000L + (a.tv_nsec - b.tv_nsec);
}
}  // namespace

void ArmNode::control_loop() {
  const double dt = config_.sampler.dt;
  ArmBackend& backend = device_->backend();
  backend.reset_to(home_tip_);
  Sampler sampler(config_.sampler);
  sampler.set_home(home_tip_);
  sampler.hold_at(home_tip_);
  ArmMeasurement m = backend.measure();

  setup_realtime();
  // steps control steps of dt simulated seconds per wall period (sim.time_scale; 1: one step
  // per dt of wall time, a real arm's loop).
  const int steps = std::max(1, static_cast<int>(std::lround(config_.service.time_scale)));
  const long period_ns =
      std::lround(dt * static_cast<double>(steps) / config_.service.time_scale * 1e9);
  // Absolute deadlines on CLOCK_MONOTONIC: a late wake-up does not shift the next deadline.
  timespec next{}, last{}, now{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  last = next;
  add_ns(next, period_ns);

  while (running_) {
    // Requests and cancels: take them if the box is free, never wait for it.
    if (std::unique_lock<std::mutex> lock(jobs_mutex_, std::try_to_lock); lock.owns_lock()) {
      if (sampler.busy() && cancels_.count(sampler.request().request_id) > 0) {
        cancels_.erase(sampler.request().request_id);
        sampler.cancel();
      }
      if (!sampler.busy() && sampler.phase() != Phase::Done && !jobs_.empty()) {
        Job job = std::move(jobs_.front());
        jobs_.pop_front();
        lock.unlock();
        if (job.prep.apply) job.prep.apply();
        std::string reason;
        if (!sampler.start(job.request, m, &reason)) {
          SampleResult r;
          r.request_id = job.request.request_id;
          r.container_id = job.request.container_id;
          r.status = "rejected";
          r.reason = reason;
          std::lock_guard<std::mutex> out(results_mutex_);
          results_out_.push_back(std::move(r));
        }
      }
    }

    Eigen::Vector3d x_c = sampler.step(m);
    m = backend.exchange(x_c, dt);
    for (int i = 1; i < steps && sampler.phase() != Phase::Done; ++i) {
      x_c = sampler.step(m);
      m = backend.exchange(x_c, dt);
    }

    if (sampler.phase() == Phase::Done) {
      if (std::unique_lock<std::mutex> lock(results_mutex_, std::try_to_lock);
          lock.owns_lock() && !result_slot_full_) {
        sampler.swap_result(result_slot_);
        result_slot_full_ = true;
        lock.unlock();
        sampler.acknowledge();
      }
    }
    if (std::unique_lock<std::mutex> lock(snapshot_mutex_, std::try_to_lock); lock.owns_lock()) {
      snapshot_.m = m;
      snapshot_.x_c = x_c;
      snapshot_.phase = sampler.phase();
      snapshot_.feedback = sampler.feedback();
      snapshot_.busy = sampler.busy();
      if (sampler.busy()) {
        snapshot_.request_id = sampler.request().request_id;
        snapshot_.container_id = sampler.request().container_id;
        snapshot_.approach_yaw_rad = sampler.request().approach_yaw_rad;
      }
    }

    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr) == EINTR) {
    }
    clock_gettime(CLOCK_MONOTONIC, &now);
    const double period_us = static_cast<double>(diff_ns(now, last)) * 1e-3;
    last = now;
    const int bin = std::clamp(static_cast<int>(period_us), 0, kPeriodBins - 1);
    period_hist_[bin].fetch_add(1, std::memory_order_relaxed);
    ticks_.fetch_add(1, std::memory_order_relaxed);
    if (period_us > max_period_us_.load(std::memory_order_relaxed)) {
      max_period_us_.store(period_us, std::memory_order_relaxed);
    }
    add_ns(next, period_ns);
    if (diff_ns(now, next) > 0) {  // a whole period late: skip ahead, no catch-up burst
      overruns_.fetch_add(1, std::memory_order_relaxed);
      next = now;
      add_ns(next, period_ns);
    }
  }
}

std::optional<std::string> ArmNode::reachable(const SampleRequest& r) const {
  const Eigen::Matrix3d R = probe_down_rotation(r.approach_yaw_rad);
  for (const double dz : {config_.sampler.safe_height_m, 0.0, -r.max_depth_m}) {
    const Eigen::Vector3d tip = r.target + Eigen::Vector3d(0, 0, dz);
    const Eigen::Isometry3d T = flange_for_tip(tip, R, config_.service.tool_length_m);
    const IkResult ik = kin_.inverse(T, seed_towards(tip));
    if (!ik.converged || ik.position_error > 1e-4) {
      return "probe-down pose at z " + std::to_string(tip.z()) + " m not reachable (IK error " +
             std::to_string(ik.position_error) + " m)";
    }
  }
  return std::nullopt;
}

void ArmNode::publish_rejected(const msg::SampleRequest& req, const std::string& status,
                               const std::string& reason) {
  SampleResult r;
  r.request_id = req.request_id();
  r.container_id = req.container_id();
  r.status = status;
  r.reason = reason;
  r.force_ref_n = req.force_n();
  ++rejects_;
  IWM_LOG_WARN("sample_refused", "request={} container={} status={} reason=\"{}\"", r.request_id,
               r.container_id, status, reason);
  publish_result(r);
}

void ArmNode::handle_request(const msg::SampleRequest& req) {
  const std::string& id = req.request_id();
  if (req.cancel()) {
    // A cancel names a running request: never admitted itself.
    const auto running = ledger_->find(id);
    if (!running || running->state != iwm::common::LedgerState::InProgress) {
      IWM_LOG_INFO("sample_cancel_ignored", "request={} reason=\"not running\"", id);
      return;
    }
    std::lock_guard<std::mutex> lock(jobs_mutex_);
    const auto it = std::find_if(jobs_.begin(), jobs_.end(),
                                 [&](const Job& j) { return j.request.request_id == id; });
    if (it != jobs_.end()) {
      jobs_.erase(it);
      SampleResult r;
      r.request_id = id;
      r.container_id = req.container_id();
      r.status = "cancelled";
      r.reason = "cancelled before it started";
      results_pending_.push_back(r);
    } else {
      cancels_.insert(id);
    }
    IWM_LOG_INFO("sample_cancel_requested", "request={}", id);
    return;
  }
  if (id.empty()) {
    publish_rejected(req, "rejected", "empty request_id");
    return;
  }
  using Action = iwm::common::CommandLedger::Action;
  iwm::common::CommandLedger::Admission a;
  try {
    a = ledger_->admit(id, iwm::dds::signature_of(req));
  } catch (const iwm::common::LedgerError& e) {
    // Not on record, so not run: the scheduler may send it again.
    IWM_LOG_ERROR("ledger_write_failed", "request={} error=\"{}\"", id, e.what());
    publish_rejected(req, "rejected", std::string("cannot record the request: ") + e.what());
    return;
  }
  switch (a.action) {
    case Action::Repeat:
      if (auto stored = iwm::dds::from_cdr<msg::SampleResult>(a.entry.answer)) {
        IWM_LOG_INFO("sample_duplicate", "request={} action=republish", id);
        result_writer_->write(*stored);
      } else {
        IWM_LOG_ERROR("ledger_answer_unreadable", "request={}", id);
      }
      return;
    case Action::InProgress:
      IWM_LOG_INFO("sample_duplicate", "request={} action=ignore_in_progress", id);
      return;
    case Action::Interrupted:
      // A previous arm process died while sampling it: the probe may have been in the soil
      // and the arm has been restarted since. Never run twice: answered as failed.
      publish_rejected(req, "failed",
                       "interrupted by a restart of the arm service; not run again");
      return;
    case Action::Conflict:
      IWM_LOG_WARN("sample_refused", "request={} reason=\"id reused for another request\"", id);
      result_writer_->write(to_msg_result([&] {
        SampleResult r;
        r.request_id = id;
        r.container_id = req.container_id();
        r.status = "rejected";
        r.reason = "request_id reused for another request";
        return r;
      }()));
      return;
    case Action::Execute:
      break;
  }
  const SampleRequest r = from_msg(req);
  Sampler validator(config_.sampler);
  if (auto why = validator.validate(r)) {
    publish_rejected(req, "rejected", *why);
    return;
  }
  if (auto why = reachable(r)) {
    publish_rejected(req, "rejected", *why);
    return;
  }
  Job job{r, device_->prepare(r)};
  IWM_LOG_INFO("sample_accepted",
               "request={} container={} target=({:.4f},{:.4f},{:.4f}) yaw_deg={:.0f} force_n={} "
               "device=\"{}\"",
               id, r.container_id, r.target.x(), r.target.y(), r.target.z(),
               r.approach_yaw_rad * 180.0 / M_PI, r.force_n, job.prep.log);
  std::lock_guard<std::mutex> lock(jobs_mutex_);
  jobs_.push_back(std::move(job));
}

msg::SampleResult ArmNode::to_msg_result(const SampleResult& r) {
  msg::SampleResult m;
  m.request_id(r.request_id);
  m.header(iwm::dds::make_header(iwm::common::WallClock().now(), "base", seq_result_));
  m.container_id(r.container_id);
  m.status(r.status);
  m.reason(r.reason);
  m.final_force_n(r.final_force_n);
  m.peak_force_n(r.peak_force_n);
  m.insertion_depth_m(r.insertion_depth_m);
  m.settling_time_s(r.settling_time_s);
  m.compliance_m_per_n(r.kappa_total_m_per_n);
  m.soil_compliance_m_per_n(r.soil_compliance_m_per_n);
  m.surface_offset_m(r.surface_offset_m);
  const double dt = config_.sampler.dt;
  const std::size_t every = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::lround(1.0 / (config_.service.trace_rate_hz * dt))));
  std::vector<msg::SampleTracePoint> trace;
  trace.reserve(r.trace.size() / every + 1);
  for (std::size_t i = 0; i < r.trace.size(); i += every) {
    const auto& p = r.trace[i];
    msg::SampleTracePoint tp;
    tp.t(p.t);
    tp.force_n(p.force_n);
    tp.force_ref_n(p.force_ref_n);
    tp.x_c(p.x_c);
    tp.x_r(p.x_r);
    tp.compliance_m_per_n(p.kappa);
    trace.push_back(tp);
  }
  m.trace(std::move(trace));
  return m;
}

void ArmNode::publish_result(const SampleResult& r) {
  const msg::SampleResult m = to_msg_result(r);
  if (!r.request_id.empty()) {
    try {  // on record before it is published: a repeat seen right after finds it
      ledger_->finish(r.request_id, iwm::dds::to_cdr(m));
      ledger_->set_counter("result_seq", seq_result_);
    } catch (const iwm::common::LedgerError& e) {
      IWM_LOG_ERROR("ledger_write_failed", "request={} error=\"{}\"", r.request_id, e.what());
    }
  }
  if (!result_writer_->write(m)) {
    IWM_LOG_ERROR("write_failed", "topic=sample_result request={}", r.request_id);
  }
  IWM_LOG_INFO("sample_result",
               "request={} container={} status={} reason=\"{}\" final_force_n={:.3f} "
               "peak_force_n={:.3f} depth_m={:.4f} settling_s={:.3f} kappa_m_per_n={:.4g} "
               "soil_compliance_m_per_n={:.4g} surface_offset_m={:.4f}",
               r.request_id, r.container_id, r.status, r.reason, r.final_force_n, r.peak_force_n,
               r.insertion_depth_m, r.settling_time_s, r.kappa_total_m_per_n,
               r.soil_compliance_m_per_n, r.surface_offset_m);
}
void ArmNode::publish_state(const Snapshot& s) {
  // Orientation: observation pose at home, probe down above the target, blended in between.
  const Eigen::Vector3d tip = s.m.position;
  const Eigen::Matrix3d R_obs = observe_flange_.linear();
  double w = 0.0;
  if (s.busy) {
    const double span = std::max(1e-3, (home_tip_ - s.x_c).norm());
    w = std::clamp((tip - home_tip_).norm() / std::max(span, 0.05), 0.0, 1.0);
    if (s.phase == Phase::Descend || s.phase == Phase::Hold) w = 1.0;
  }
  const Eigen::Matrix3d R = blend(R_obs, probe_down_rotation(s.approach_yaw_rad), w);
  const Eigen::Isometry3d T_0_f = (w == 0.0 && (tip - home_tip_).norm() < 1e-4)
                                      ? observe_flange_
                                      : flange_for_tip(tip, R, config_.service.tool_length_m);
  // At a view of a multi-view capture the camera is where the view planner put it (its own
  // joint angles); while moving there the last pose stands.
  const bool at_view = !s.busy && view_ && view_->arrived;
  JointVector q_next;
  if (at_view) {
    q_next = view_->view.q;
  } else {
    IkOptions opt;
    opt.max_iterations = 50;
    q_next = kin_.inverse(T_0_f, q_, opt).q;
  }
  const bool moving_to_view = !s.busy && view_ && !view_->arrived;
  if (moving_to_view) {
    // Along the joint-linear move the view planner checked clear of the workstation.
    const double span = std::chrono::duration<double>(view_->arrive - view_->depart).count();
    const double done = std::chrono::duration<double>(Clock::now() - view_->depart).count();
    const double f = span > 0.0 ? std::clamp(done / span, 0.0, 1.0) : 1.0;
    q_next = view_->q_from + (view_->view.q - view_->q_from) * f;
  }
  const JointVector dq = (q_next - q_) * config_.service.state_rate_hz;
  q_ = q_next;
  const Eigen::Isometry3d T_fk = kin_.forward(q_);

  msg::ArmState m;
  m.arm_id(ws_.arm_id);
  m.header(iwm::dds::make_header(iwm::common::WallClock().now(), "base", seq_state_));
  std::array<double, 7> qa{}, dqa{};
  for (int i = 0; i < 7; ++i) {
    qa[static_cast<std::size_t>(i)] = q_(i);
    dqa[static_cast<std::size_t>(i)] = dq(i);
  }
  m.q(qa);
  m.dq(dqa);
  m.T_base_flange(iwm::dds::to_msg(T_fk));
  m.force(iwm::dds::to_msg(s.m.force));
  m.torque(iwm::dds::to_msg(Eigen::Vector3d::Zero()));
  m.mode(!s.m.valid ? "fault"
         : s.busy
             ? (s.phase == Phase::Approach || s.phase == Phase::Retract ? "moving" : "sampling")
         : at_view        ? "viewing"
         : moving_to_view ? "moving"
                          : "idle");
  m.active_request_id(s.busy ? s.request_id : view_ ? view_->request.request_id() : "");
  state_writer_->write(m);
  if (ros2_) ros2_->publish(m);
}

void ArmNode::publish_feedback(const Snapshot& s) {
  msg::SampleFeedback m;
  m.header(iwm::dds::make_header(iwm::common::WallClock().now(), "base", seq_feedback_));
  m.request_id(s.request_id);
  m.container_id(s.container_id);
  m.phase(to_msg(s.phase));
  m.force_n(s.feedback.force_n);
  m.force_ref_n(s.feedback.force_ref_n);
  m.x_c(s.feedback.x_c);
  m.x_r(s.feedback.x_r);
  m.compliance_m_per_n(s.feedback.compliance_m_per_n);
  m.depth_m(s.feedback.depth_m);
  feedback_writer_->write(m);
}

void ArmNode::publish_view_result(const msg::ViewRequest& req, const std::string& status,
                                  const std::string& reason, const Eigen::Isometry3d& T_0_f) {
  msg::ViewResult m;
  m.request_id(req.request_id());
  m.header(iwm::dds::make_header(iwm::common::WallClock().now(), "base", seq_view_));
  m.container_id(req.container_id());
  m.status(status);
  m.reason(reason);
  m.view_index(req.view_index());
  m.views(req.views());
  m.T_base_flange(iwm::dds::to_msg(T_0_f));
  view_answers_.push_back(m);
  while (view_answers_.size() > 64) view_answers_.pop_front();
  if (status != "ok") ++rejects_;
  IWM_LOG_INFO("view_result", "request={} container={} view={}/{} status={} reason=\"{}\"",
               req.request_id(), req.container_id(), req.view_index(), req.views(), status,
               reason);
  if (!view_result_writer_->write(m)) {
    IWM_LOG_ERROR("write_failed", "topic=view_result request={}", req.request_id());
  }
}

void ArmNode::handle_view(const msg::ViewRequest& req, bool busy) {
  const std::string& id = req.request_id();
  for (const auto& a : view_answers_) {
    if (a.request_id() == id) {  // a repeat: the same answer, no second motion
      view_result_writer_->write(a);
      return;
    }
  }
  if (view_ && view_->request.request_id() == id) return;  // on its way there
  if (id.empty()) return publish_view_result(req, "rejected", "empty request_id", observe_flange_);
  if (busy) return publish_view_result(req, "busy", "the arm is sampling", observe_flange_);
  if (req.views() == 0 || req.views() > 8 || req.view_index() >= req.views()) {
    return publish_view_result(req, "rejected", "view_index must be below views (1..8)",
                               observe_flange_);
  }
  if (req.view_index() > 0 && !device_->moves_between_views()) {
    // Never report a view the arm did not go to: the camera skips it and captures one view.
    return publish_view_result(req, "unreachable",
                               std::string("arm.backend ") + device_->name() +
                                   " does not move between views (only the observation pose)",
                               observe_flange_);
  }
  auto it = view_plans_.find(req.views());
  if (it == view_plans_.end()) {
    ViewPlanSettings vs;
    vs.views = static_cast<int>(req.views());
    std::string why;
    it = view_plans_.emplace(req.views(), plan_views(ws_, kin_, vs, &why)).first;
    IWM_LOG_INFO("views_planned", "views={} reachable={} {}", req.views(), it->second.size(), why);
  }
  if (req.view_index() >= it->second.size()) {
    return publish_view_result(req, "unreachable",
                               "only " + std::to_string(it->second.size()) + " of " +
                                   std::to_string(req.views()) +
                                   " views are reachable clear of the workstation",
                               observe_flange_);
  }
  const PlannedView& v = it->second[req.view_index()];
  // Travel time of the camera from where it is (simulated motion; a real arm reports arrival).
  const Eigen::Vector3d from =
      (view_ ? view_->view.T_base_camera : observe_flange_ * ws_.T_flange_camera).translation();
  const double dist = (v.T_base_camera.translation() - from).norm();
  const double scale = std::max(1.0, config_.service.time_scale);
  const double move_s = dist / config_.service.view_speed_m_s / scale;
  const auto now = Clock::now();
  view_ = ActiveView{req, v,
                     now + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(move_s)),
                     false, q_, now};
  IWM_LOG_INFO("view_move", "request={} container={} view={}/{} distance_m={:.3f} move_s={:.2f}",
               id, req.container_id(), req.view_index(), req.views(), dist, move_s);
}

void ArmNode::publisher_loop() {
  const auto state_period =
      std::chrono::nanoseconds(static_cast<long>(1e9 / config_.service.state_rate_hz));
  const auto feedback_period =
      std::chrono::nanoseconds(static_cast<long>(1e9 / config_.service.feedback_rate_hz));
  auto next_state = Clock::now(), next_feedback = Clock::now();
  bool was_busy = false;
  auto last_iteration = Clock::now();
  while (running_) {
    {
      const auto now = Clock::now();
      health_->loop_tick(std::chrono::duration<double, std::milli>(now - last_iteration).count());
      last_iteration = now;
    }
    std::deque<msg::SampleRequest> requests;
    std::deque<msg::ViewRequest> view_requests;
    {
      std::lock_guard<std::mutex> lock(inbox_mutex_);
      requests.swap(inbox_);
      view_requests.swap(view_inbox_);
    }
    // A sample starts from the observation pose: the arm leaves any view for it.
    if (!requests.empty()) view_.reset();
    for (const auto& r : requests) handle_request(r);
    if (!view_requests.empty()) {
      bool busy;
      {
        std::lock_guard<std::mutex> lock(snapshot_mutex_);
        busy = snapshot_.busy;
      }
      {
        std::lock_guard<std::mutex> lock(jobs_mutex_);
        busy = busy || !jobs_.empty();
      }
      for (const auto& r : view_requests) handle_view(r, busy);
    }
    if (view_ && !view_->arrived && Clock::now() >= view_->arrive) {
      view_->arrived = true;
      publish_view_result(view_->request, "ok", "", view_->view.T_base_flange);
    }
    while (!results_pending_.empty()) {
      publish_result(results_pending_.front());
      results_pending_.pop_front();
    }

    std::deque<SampleResult> results;
    bool finished = false;
    {
      std::lock_guard<std::mutex> lock(results_mutex_);
      results.swap(results_out_);
      if (result_slot_full_) {
        std::swap(result_taken_, result_slot_);
        result_slot_full_ = false;
        finished = true;
      }
    }
    Snapshot s;
    {
      std::lock_guard<std::mutex> lock(snapshot_mutex_);
      s = snapshot_;
    }
    const auto now = Clock::now();
    if (now >= next_state) {
      publish_state(s);
      next_state += state_period;
      if (next_state < now) next_state = now + state_period;
    }
    if (now >= next_feedback) {
      if (s.busy || was_busy) publish_feedback(s);
      was_busy = s.busy;
      next_feedback += feedback_period;
      if (next_feedback < now) next_feedback = now + feedback_period;
    }
    for (const auto& r : results) publish_result(r);
    if (finished) publish_result(result_taken_);
    std::this_thread::sleep_until(std::min(next_state, next_feedback));
  }
}

}  // namespace iwm::arm
