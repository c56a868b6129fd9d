#pragma once
// The DDS side of iwm_arm. Threads: the control loop (1 kHz, owns the Sampler and the backend,
// never touches DDS), the publisher (ArmState, SampleFeedback, SampleResult, request
// bookkeeping: the command ledger, validation, the device's preparation of each job) and the DDS
// listener threads (only hand samples over). They meet in mutex-guarded boxes that are held
// for a copy at most; the control loop only ever try_locks.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "arm.h"
#include "greenhouse.h"
#include "iwm/arm/kinematics.hpp"
#include "iwm/arm/params.hpp"
#include "iwm/arm/sampler.hpp"
#include "iwm/arm/views.hpp"
#include "arm_device.hpp"
#include "iwm/common/ledger.hpp"
#include "iwm/common/workstation.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/health.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/ros2.hpp"

namespace iwm::arm {

/// Period statistics of the control loop, microseconds.
struct LoopStats {
  double p50_us = 0.0, p99_us = 0.0, max_us = 0.0;
  long ticks = 0, overruns = 0;
};

class ArmNode {
 public:
  ArmNode(const ArmConfig& config, const iwm::common::Workstation& ws,
          const iwm::dds::ParticipantOptions& participant, iwm::dds::Ros2Options ros2 = {});
  ~ArmNode();
  ArmNode(const ArmNode&) = delete;
  ArmNode& operator=(const ArmNode&) = delete;

  /// Starts the control and publisher threads and logs `ready`.
  void start();
  /// start(), then blocks until shutdown is requested, then stop().
  void run();
  void stop();
  LoopStats loop_stats() const;
  /// True when the health watchdog asked for a restart (main exits non-zero).
  bool restart_requested() const { return health_ && health_->restart_requested(); }

 private:
  struct Job {
    SampleRequest request;
    ArmDevice::Preparation prep;
  };
  struct Snapshot {
    ArmMeasurement m;
    Eigen::Vector3d x_c = Eigen::Vector3d::Zero();
    Phase phase = Phase::Idle;
    SampleFeedback feedback;
    std::string request_id, container_id;
    double approach_yaw_rad = 0.0;  ///< of the request being sampled
    bool busy = false;
  };

  void control_loop();
  void setup_realtime();
  void publisher_loop();
  void handle_request(const iwm::msg::SampleRequest& req);
  void publish_result(const SampleResult& r);
  iwm::msg::SampleResult to_msg_result(const SampleResult& r);
  void publish_rejected(const iwm::msg::SampleRequest& req, const std::string& status,
                        const std::string& reason);
  void publish_state(const Snapshot& s);
  /// A view request (publisher thread): refused while sampling, else the arm goes there.
  void handle_view(const iwm::msg::ViewRequest& req, bool busy);
  void publish_view_result(const iwm::msg::ViewRequest& req, const std::string& status,
                           const std::string& reason, const Eigen::Isometry3d& T_0_f);
  void publish_feedback(const Snapshot& s);
  std::optional<std::string> reachable(const SampleRequest& r) const;

  ArmConfig config_;
  iwm::common::Workstation ws_;
  PandaKinematics kin_;
  Eigen::Isometry3d observe_flange_;
  Eigen::Vector3d home_tip_;
  JointVector q_ = JointVector::Zero();

  std::unique_ptr<iwm::dds::Participant> participant_;
  std::unique_ptr<iwm::dds::Writer<iwm::msg::ArmState>> state_writer_;
  std::unique_ptr<iwm::dds::Writer<iwm::msg::SampleFeedback>> feedback_writer_;
  std::unique_ptr<iwm::dds::Writer<iwm::msg::SampleResult>> result_writer_;
  std::unique_ptr<iwm::dds::Reader<iwm::msg::SampleRequest>> request_reader_;
  std::unique_ptr<iwm::dds::Writer<iwm::msg::ViewResult>> view_result_writer_;
  std::unique_ptr<iwm::dds::Reader<iwm::msg::ViewRequest>> view_reader_;
  std::unique_ptr<ArmDevice> device_;
  std::unique_ptr<iwm::dds::Ros2JointStateMirror> ros2_;  // /joint_states, with ros2.enabled  // the backend (sim reads iwm/sim/truth itself)
  std::unique_ptr<iwm::dds::HealthReporter> health_;  // after the endpoints it watches
  std::atomic<std::uint64_t> rejects_{0};             // requests refused

  // listener -> publisher
  std::mutex inbox_mutex_;
  std::deque<iwm::msg::SampleRequest> inbox_;
  std::deque<iwm::msg::ViewRequest> view_inbox_;
  // publisher -> control
  std::mutex jobs_mutex_;
  std::deque<Job> jobs_;
  std::set<std::string> cancels_;
  // control -> publisher
  std::mutex snapshot_mutex_;
  Snapshot snapshot_;
  std::mutex results_mutex_;
  std::deque<SampleResult> results_out_;  // refused at start (rare)
  SampleResult result_slot_;              // a finished sampling, swapped in and out (no copy)
  bool result_slot_full_ = false;
  SampleResult result_taken_;  // publisher side of the swap: its buffers go back to the loop
  // publisher-only bookkeeping
  std::unique_ptr<iwm::common::CommandLedger> ledger_;  // every request id once, persistent
  std::deque<SampleResult> results_pending_;  // publisher thread only
  std::uint64_t seq_state_ = 0, seq_feedback_ = 0, seq_result_ = 0, seq_view_ = 0;
  // Multi-view capture (publisher thread only): the view the camera is at or moving to, the
  // planned views per K, and the answers of the last view requests (a repeat gets its answer).
  struct ActiveView {
    iwm::msg::ViewRequest request;
    PlannedView view;
    std::chrono::steady_clock::time_point arrive;
    bool arrived = false;
    /// The joint-linear move there (the one plan_views checked clear): from q_from at depart.
    JointVector q_from = JointVector::Zero();
    std::chrono::steady_clock::time_point depart;
  };
  std::optional<ActiveView> view_;
  std::map<std::uint32_t, std::vector<PlannedView>> view_plans_;
  std::deque<iwm::msg::ViewResult> view_answers_;

  // Period histogram of the control loop, 1 us bins (written lock-free by the loop).
  static constexpr int kPeriodBins = 20000;
  std::unique_ptr<std::atomic<std::uint32_t>[]> period_hist_;
  std::atomic<long> ticks_{0}, overruns_{0};
  std::atomic<double> max_period_us_{0.0};
  std::atomic<bool> running_{false};
  std::thread control_thread_, publisher_thread_;
};

}  // namespace iwm::arm
