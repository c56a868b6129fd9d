#include "soil_surface_node.hpp"

#include <chrono>
#include <cmath>
#include <optional>

#include "convert.hpp"
#include "iwm/common/clock.hpp"
#include "iwm/common/log.hpp"
#include "iwm/dds/convert.hpp"

namespace iwm::soil_surface {

namespace {
constexpr std::size_t kMaxQueuedClouds = 4;

const common::WallClock& wall_clock() {
  static const common::WallClock clock;
  return clock;
}

/// Two stages outside the pipeline, so a subscriber sees where a frame's time went:
/// "arrival_age", the cloud's capture stamp to its arrival here (meaningful only where the
/// camera's clock is this host's; left out when the stamp is unset or not in the last minute),
/// and "queue", arrival to the start of the pipeline (waiting for the worker, the request and
/// the image).
void add_delivery_timings(Detection& d, const msg::PointCloud& c, common::TimeNs received,
                          common::TimeNs started) {
  const common::TimeNs stamp = dds::from_msg_time(c.header().stamp());
  const double age_ms = static_cast<double>(received - stamp) * 1e-6;
  if (stamp > 0 && age_ms >= 0.0 && age_ms < 60e3) d.timings.push_back({"arrival_age", age_ms});
  d.timings.push_back({"queue", static_cast<double>(started - received) * 1e-6});
}
constexpr std::size_t kMaxImages = 8;
constexpr std::size_t kMaxSeen = 1024;
}  // namespace

SoilSurfaceNode::SoilSurfaceNode(dds::Participant& participant, NodeOptions options)
    : opt_(std::move(options)),
      pipeline_(opt_.settings),
      writer_(participant, dds::topics::kSoilSurface) {
  thread_ = std::thread([this] { worker(); });
  request_reader_ = std::make_unique<dds::Reader<msg::CaptureRequest>>(
      participant, dds::topics::kCaptureRequest,
      [this](const msg::CaptureRequest& r) { on_request(r); });
  image_reader_ = std::make_unique<dds::Reader<msg::Image>>(participant, dds::topics::kImage,
                                                            [this](msg::Image& i) { on_image(i); });
  cloud_reader_ = std::make_unique<dds::Reader<msg::PointCloud>>(
      participant, dds::topics::kPointCloud, [this](msg::PointCloud& c) { on_cloud(c); });
}

SoilSurfaceNode::~SoilSurfaceNode() { stop(); }

void SoilSurfaceNode::stop() {
  cloud_reader_.reset();
  image_reader_.reset();
  request_reader_.reset();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::size_t SoilSurfaceNode::published() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return published_;
}

void SoilSurfaceNode::on_request(const msg::CaptureRequest& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (r.request_id().empty()) return;
  if (requests_.count(r.request_id())) {
    if (results_.count(r.request_id())) {
      republish_.push_back(r.request_id());
      cv_.notify_all();
    }
    return;
  }
  requests_[r.request_id()] = {r.container_id(), r.pot_height_m(), r.pot_top_diameter_m()};
  request_order_.push_back(r.request_id());
  while (request_order_.size() > opt_.max_pending_requests) {
    requests_.erase(request_order_.front());
    results_.erase(request_order_.front());
    request_order_.pop_front();
  }
  cv_.notify_all();
}

void SoilSurfaceNode::on_image(msg::Image& i) {
  if (i.request_id().empty()) return;
  // Moved, not copied (a 640x480 image is 0.9 MB), and shared with the worker.
  auto image = std::make_shared<const msg::Image>(std::move(i));
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string& rid = image->request_id();
  if (!images_.count(rid)) image_order_.push_back(rid);
  images_[rid] = std::move(image);
  while (image_order_.size() > kMaxImages) {
    images_.erase(image_order_.front());
    image_order_.pop_front();
  }
  cv_.notify_all();
}

void SoilSurfaceNode::on_cloud(msg::PointCloud& c) {
  if (c.request_id().empty()) return;  // streaming frames are not asked for
  const common::TimeNs received = wall_clock().now();
  std::lock_guard<std::mutex> lock(mutex_);
  if (clouds_.size() >= kMaxQueuedClouds) {
    IWM_LOG_WARN("cloud_dropped", "request={} reason=worker_busy",
                 clouds_.front().cloud.request_id());
    clouds_.pop_front();
  }
  clouds_.push_back(QueuedCloud{std::move(c), received});
  cv_.notify_all();
}

void SoilSurfaceNode::worker() {
  for (;;) {
    QueuedCloud c;
    std::optional<msg::SoilSurface> again;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return stop_ || !clouds_.empty() || !republish_.empty(); });
      if (stop_) return;
      if (!republish_.empty()) {
        const std::string id = std::move(republish_.front());
        republish_.pop_front();
        if (auto it = results_.find(id); it != results_.end()) again = it->second;
      } else {
        c = std::move(clouds_.front());
        clouds_.pop_front();
      }
    }
    if (again) {
      const bool ok = writer_.write(*again);
      IWM_LOG_INFO("capture_request_repeated", "request={} republished={} status={}",
                   again->request_id(), ok, again->status());
      continue;
    }
    process(c);
  }
}

void SoilSurfaceNode::publish(const Detection& d, const std::string& container,
                              const std::string& request) {
  msg::SoilSurface m = to_msg(d, container, request);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    m.header(dds::make_header(wall_clock().now(), "base", seq_));
    // Kept and counted before it is written: a subscriber that sees it may repeat the request
    // at once, and the repeat must find it.
    if (requests_.count(request)) results_[request] = m;
    ++published_;
  }
  if (!writer_.write(m)) {
    IWM_LOG_ERROR("write_failed", "topic={} request={}", dds::topics::kSoilSurface.name, request);
  }
}

void SoilSurfaceNode::process(const QueuedCloud& q) {
  const msg::PointCloud& c = q.cloud;
  const common::TimeNs started = wall_clock().now();
  const std::string& rid = c.request_id();
  const auto key = std::make_pair(rid, c.header().seq());
  Request req;
  bool known = false;
  std::shared_ptr<const msg::Image> image;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    if (seen_.count(key)) {
      IWM_LOG_DEBUG("cloud_repeated", "request={} seq={}", rid, c.header().seq());
      return;
    }
    seen_.insert(key);
    seen_order_.push_back(key);
    while (seen_order_.size() > kMaxSeen) {
      seen_.erase(seen_order_.front());
      seen_order_.pop_front();
    }
    // The CaptureRequest and the Image travel on other topics and may arrive a little later.
    known = cv_.wait_for(lock, std::chrono::milliseconds(opt_.request_wait_ms), [&] {
      return stop_ || requests_.count(rid) > 0;
    }) && requests_.count(rid) > 0;
    if (known) req = requests_[rid];
    cv_.wait_for(lock, std::chrono::milliseconds(opt_.image_wait_ms),
                 [&] { return stop_ || images_.count(rid) > 0; });
    if (auto it = images_.find(rid); it != images_.end()) image = it->second;
  }
  const std::string container = !c.container_id().empty() ? c.container_id() : req.container_id;
  Detection bad;
  bad.status = Status::BadInput;
  if (!known) {
    IWM_LOG_WARN("cloud_ignored", "request={} container={} reason=unknown_request", rid, container);
    return;
  }
  if (container.empty()) {
    IWM_LOG_WARN("cloud_ignored", "request={} reason=no_container_id", rid);
    return;
  }
  if (!std::isfinite(req.pot_height_m) || !(req.pot_height_m > 0.0)) {
    bad.reason = "capture request has no valid pot_height_m";
  }
  const CloudMsgView cv = view_of(c);
  if (bad.reason.empty() && !cv.error.empty()) bad.reason = "malformed cloud: " + cv.error;
  if (bad.reason.empty() && !dds::is_rigid(c.T_base_camera(), 1e-4)) {
    bad.reason = "T_base_camera is not a finite rigid transform";
  }
  if (!bad.reason.empty()) {
    IWM_LOG_WARN("bad_input", "request={} container={} reason={}", rid, container, bad.reason);
    publish(bad, container, rid);
    return;
  }
  PotContext pot;
  pot.table_z = opt_.workstation.table_z;
  pot.pot_height_m = req.pot_height_m;
  pot.pot_top_diameter_m = std::isfinite(req.pot_top_diameter_m) && req.pot_top_diameter_m > 0.0
                               ? req.pot_top_diameter_m
                               : 0.0;
  std::optional<ImageMsgView> iv;
  if (image) {
    iv = view_of(*image);
    if (!iv->error.empty()) {
      IWM_LOG_WARN("image_ignored", "request={} reason={}", rid, iv->error);
      iv.reset();
    }
  }
  Detection d =
      pipeline_.detect(cv.view, dds::from_msg(c.T_base_camera()), pot, iv ? &iv->view : nullptr);
  add_delivery_timings(d, c, q.received, started);
  double total = 0.0;
  for (const auto& t : d.timings) {
    if (t.stage == "total") total = t.ms;
  }
  IWM_LOG_INFO("soil_surface",
               "request={} container={} status={} method={} inliers={} "
               "center=[{:.4f},{:.4f},{:.4f}] target=[{:.4f},{:.4f},{:.4f}] L={:.1f} ms={:.2f} {}",
               rid, container, to_string(d.status), d.method, d.inliers, d.center.x(), d.center.y(),
               d.center.z(), d.target.x(), d.target.y(), d.target.z(), d.appearance.lightness,
               total, d.reason);
  publish(d, container, rid);
}

}  // namespace iwm::soil_surface
