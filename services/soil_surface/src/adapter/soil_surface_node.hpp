#pragma once
// The soil-surface DDS node: remembers CaptureRequests (pot geometry per request id), pairs
// each PointCloud with its Image, runs the pipeline on a worker thread and publishes
// SoilSurface keyed by container.

#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include "iwm/common/workstation.hpp"
#include "iwm/common/clock.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/soil_surface/pipeline.hpp"

namespace iwm::soil_surface {

struct NodeOptions {
  PipelineSettings settings;
  common::Workstation workstation;
  std::size_t max_pending_requests = 256;
  int image_wait_ms = 300;     ///< wait this long for the Image of a cloud
  int request_wait_ms = 1000;  ///< and for a cloud's CaptureRequest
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
  void publish(const Detection& d, const std::string& container, const std::string& request);

  NodeOptions opt_;
  SoilSurfacePipeline pipeline_;
  dds::Writer<msg::SoilSurface> writer_;
  std::unique_ptr<dds::Reader<msg::CaptureRequest>> request_reader_;
  std::unique_ptr<dds::Reader<msg::PointCloud>> cloud_reader_;
  std::unique_ptr<dds::Reader<msg::Image>> image_reader_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::string, Request> requests_;
  std::deque<std::string> request_order_;
  std::map<std::string, std::shared_ptr<const msg::Image>> images_;  // request_id -> latest image
  std::deque<std::string> image_order_;
  std::deque<QueuedCloud> clouds_;
  /// The last SoilSurface published per request id (same bound as requests_): a repeated
  /// CaptureRequest gets it again instead of a second detection.
  std::map<std::string, msg::SoilSurface> results_;
  std::deque<std::string> republish_;
  std::set<std::pair<std::string, std::uint64_t>> seen_;  // (request_id, seq) processed
  std::deque<std::pair<std::string, std::uint64_t>> seen_order_;
  std::uint64_t seq_ = 0;
  std::size_t published_ = 0;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace iwm::soil_surface
