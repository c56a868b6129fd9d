#pragma once
// The soil-surface DDS node: remembers CaptureRequests (pot geometry per request id), pairs
// each PointCloud with its Image, runs the pipeline on a worker thread and publishes
// SoilSurface keyed by container. Each cloud (request id, seq) is processed once, also across
// restarts, and a repeated CaptureRequest gets the stored SoilSurface again: the command
// ledger (iwm/common/ledger.hpp).

#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include "iwm/common/ledger.hpp"
#include "iwm/common/workstation.hpp"
#include "iwm/common/clock.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/health.hpp"
#include "iwm/dds/ros2.hpp"
#include "iwm/soil_surface/multiview.hpp"
#include "iwm/soil_surface/pipeline.hpp"

namespace iwm::soil_surface {

struct NodeOptions {
  PipelineSettings settings;
  /// The occupancy map of a multi-view capture (CaptureRequest.views > 1): its clouds are kept
  /// until the observation view (view 0, the camera's last) arrives, then answered together.
  MultiViewSettings multiview;
  /// Where each container's latest map is written as <container>.bt ("": not written).
  std::string maps_dir;
  common::Workstation workstation;
  std::size_t max_pending_requests = 256;
  int image_wait_ms = 300;     ///< wait this long for the Image of a cloud
  int request_wait_ms = 1000;  ///< and for a cloud's CaptureRequest
  /// The command ledger (state.*; main sets it from the config, whose default is "auto").
  common::LedgerOptions state{":memory:"};
  std::string ledger_scope = "soil_surface";  ///< main: "soil_surface/domain-<N>"
  dds::Ros2Options ros2;  ///< the `ros2` section: also publish as ROS 2 topics
};

class SoilSurfaceNode {
 public:
  SoilSurfaceNode(dds::Participant& participant, NodeOptions options);
  ~SoilSurfaceNode();
  SoilSurfaceNode(const SoilSurfaceNode&) = delete;
  SoilSurfaceNode& operator=(const SoilSurfaceNode&) = delete;
  void stop();
  /// Detections handed to the writer (counted just before the write; republished answers to a
  /// repeated request are not counted).
  std::size_t published() const;
  /// True when the health watchdog asked for a restart (main exits non-zero).
  bool restart_requested() const { return restart_.load(); }

 private:
  struct Request {
    std::string container_id;
    double pot_height_m = 0.0;
    double pot_top_diameter_m = 0.0;
  };
  /// A cloud waiting for the worker, with the wall-clock time it was received.
  struct QueuedCloud {
    msg::PointCloud cloud;
    common::TimeNs received = 0;
  };
  void on_request(const msg::CaptureRequest& r);
  void on_cloud(msg::PointCloud& c);  ///< moves from `c`
  void on_image(msg::Image& i);       ///< moves from `i`
  void worker();
  void process(const QueuedCloud& q);
  /// Publishes a detection and puts it on record under `cloud_key` and the request's key.
  void publish(const Detection& d, const std::string& container, const std::string& request,
               const std::string& cloud_key);
  /// The canopy, the probe path and the map of a multi-view detection.
  void publish_occupancy(const MultiViewDetection& m, const std::string& container,
                         const std::string& request);

  NodeOptions opt_;
  MultiViewPerception perception_;  ///< its pipeline() answers single-view captures
  dds::Writer<msg::SoilSurface> writer_;
  dds::Writer<msg::Canopy> canopy_writer_;
  dds::Writer<msg::OccupancyMap> map_writer_;
  /// The views of multi-view captures waiting for their observation view (worker thread only).
  struct StoredView {
    msg::PointCloud cloud;
    std::shared_ptr<const msg::Image> image;
  };
  std::map<std::string, std::vector<std::unique_ptr<StoredView>>> groups_;
  std::deque<std::string> group_order_;
  std::unique_ptr<dds::Ros2SoilSurfaceMirror> ros2_;  // null unless ros2.enabled
  std::unique_ptr<dds::Reader<msg::CaptureRequest>> request_reader_;
  std::unique_ptr<dds::Reader<msg::PointCloud>> cloud_reader_;
  std::unique_ptr<dds::Reader<msg::Image>> image_reader_;
  std::unique_ptr<dds::HealthReporter> health_;  // after the endpoints it watches
  std::atomic<std::uint64_t> rejects_{0};
  std::atomic<bool> restart_{false};

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::string, Request> requests_;
  std::deque<std::string> request_order_;
  /// request_id (or request_id#v<k> for the views of a multi-view capture) -> latest image
  std::map<std::string, std::shared_ptr<const msg::Image>> images_;
  std::deque<std::string> image_order_;
  std::deque<QueuedCloud> clouds_;
  /// "cloud:<request>#<seq>" (processed once) and "request:<request>" (its last SoilSurface,
  /// given again to a repeated CaptureRequest instead of a second detection).
  std::unique_ptr<common::CommandLedger> ledger_;
  std::deque<std::string> republish_;
  std::uint64_t seq_ = 0;
  std::size_t published_ = 0;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace iwm::soil_surface
