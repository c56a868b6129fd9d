#pragma once
// The camera DDS node: publishes CameraInfo (transient local); on each CaptureRequest captures
// `frames` frames from the arm's current pose (T_0^c = ArmState.T_base_flange * T_f^c) and
// publishes PointCloud + Image tagged with request_id and container_id. Optionally streams.
// A repeated request id is never captured again: the last few requests' frames are
// republished, older ones are only logged (the command ledger, iwm/common/ledger.hpp).

#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <utility>

#include "iwm/camera/backend.hpp"
#include "iwm/camera/camera_config.hpp"
#include "iwm/common/ledger.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/health.hpp"
#include "sim_scene_feed.hpp"

namespace iwm::camera {

class CameraNode {
 public:
  /// `scenes`: the world's truth per container, for the simulated backend only (nullptr for a
  /// device).
  CameraNode(dds::Participant& participant, CameraConfig config, common::Workstation ws,
             std::unique_ptr<CameraBackend> backend,
             std::unique_ptr<SimSceneFeed> scenes = nullptr);
  ~CameraNode();
  CameraNode(const CameraNode&) = delete;
  CameraNode& operator=(const CameraNode&) = delete;
  void stop();
  /// Frames captured and handed to the writers (counted just before the write; a repeated
  /// request's republished frame is not counted).
  std::size_t frames_published() const;
  /// True when the health watchdog asked for a restart (main exits non-zero).
  bool restart_requested() const { return restart_.load(); }

 private:
  struct ArmPose {
    Eigen::Isometry3d T_base_flange;
    std::vector<double> q;
    std::string mode, active_request_id;
  };
  /// What each recent request got: its last frame (republished for a repeated id) or why it
  /// was refused. Bounded: the last kRemembered answered requests keep their frame.
  struct Answer {
    std::optional<std::pair<msg::Image, msg::PointCloud>> frame;
    std::string refused;
  };
  void on_request(const msg::CaptureRequest& r);
  void on_arm(const msg::ArmState& a);
  void worker();
  void handle(const msg::CaptureRequest& r);
  bool capture_and_publish(const std::string& request_id, const std::string& container_id,
                           const CaptureContext& ctx, const ArmPose& arm,
                           std::uint32_t view_index = 0, std::uint32_t views = 0);
  /// Multi-view capture: the arm takes each view (the observation pose last) and one frame is
  /// captured there. Returns the views captured; `why` says what went wrong with the others.
  std::uint32_t capture_views(const msg::CaptureRequest& r, CaptureContext ctx, std::string& why);
  void remember(const std::string& id, Answer a);

  CameraConfig cfg_;
  common::Workstation ws_;
  std::unique_ptr<CameraBackend> backend_;
  dds::Writer<msg::CameraInfo> info_writer_;
  dds::Writer<msg::PointCloud> cloud_writer_;
  dds::Writer<msg::Image> image_writer_;
  std::unique_ptr<dds::Reader<msg::ArmState>> arm_reader_;
  dds::Writer<msg::ViewRequest> view_writer_;
  std::unique_ptr<dds::Reader<msg::ViewResult>> view_reader_;
  std::map<std::string, msg::ViewResult> view_results_;  // by view request id (bounded)
  std::unique_ptr<SimSceneFeed> scenes_;  // sim backend only
  std::unique_ptr<dds::Reader<msg::CaptureRequest>> request_reader_;
  std::unique_ptr<dds::HealthReporter> health_;  // after the endpoints it watches
  std::atomic<std::uint64_t> rejects_{0};
  std::atomic<bool> restart_{false};

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::optional<ArmPose> arm_;
  std::deque<msg::CaptureRequest> queue_;
  /// Every request id captured once, also across restarts (answers: "captured N" or
  /// "refused: why"); the frames themselves are kept only for the last few (answers_).
  std::unique_ptr<common::CommandLedger> ledger_;
  std::map<std::string, Answer> answers_;
  std::deque<std::string> answer_order_;
  std::uint64_t seq_ = 0;
  std::uint64_t frame_counter_ = 0;
  std::size_t published_ = 0;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace iwm::camera
