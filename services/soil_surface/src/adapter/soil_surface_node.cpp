#include "soil_surface_node.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>

#include "convert.hpp"
#include "iwm/common/clock.hpp"
#include "iwm/common/log.hpp"
#include "iwm/dds/cdr.hpp"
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
constexpr std::size_t kMaxGroups = 8;

/// The image a cloud is paired with: one per request, or one per view of a multi-view capture.
std::string image_key(const std::string& rid, std::uint32_t view_index, std::uint32_t views) {
  return views > 1 ? rid + "#v" + std::to_string(view_index) : rid;
}
}  // namespace

SoilSurfaceNode::SoilSurfaceNode(dds::Participant& participant, NodeOptions options)
    : opt_(std::move(options)),
      perception_(opt_.settings, opt_.multiview),
      writer_(participant, dds::topics::kSoilSurface),
      canopy_writer_(participant, dds::topics::kCanopy),
      map_writer_(participant, dds::topics::kOccupancyMap),
      ledger_(common::open_ledger(opt_.state, "soil_surface.db", opt_.ledger_scope)) {
  ros2_ = dds::make_ros2_mirror<dds::Ros2SoilSurfaceMirror>(participant, opt_.ros2);
  request_reader_ = std::make_unique<dds::Reader<msg::CaptureRequest>>(
      participant, dds::topics::kCaptureRequest,
      [this](const msg::CaptureRequest& r) { on_request(r); });
  image_reader_ = std::make_unique<dds::Reader<msg::Image>>(participant, dds::topics::kImage,
                                                            [this](msg::Image& i) { on_image(i); });
  cloud_reader_ = std::make_unique<dds::Reader<msg::PointCloud>>(
      participant, dds::topics::kPointCloud, [this](msg::PointCloud& c) { on_cloud(c); });
  health_ = std::make_unique<dds::HealthReporter>(participant);
  dds::expect_matched(*health_, *cloud_reader_,
                      std::string("reader ") + dds::topics::kPointCloud.name, "iwm_camera");
  dds::expect_matched(*health_, writer_, std::string("writer ") + dds::topics::kSoilSurface.name,
                      "iwm_scheduler");
  health_->rejects([this] { return rejects_.load(); });
  health_->counter("detections", [this] { return double(published()); });
  health_->counter("ledger.write_errors", [this] { return double(ledger_->stats().write_errors); });
  health_->start();
  // Last: a constructor that throws before this leaves no thread to terminate the process.
  thread_ = std::thread([this] { worker(); });
}

SoilSurfaceNode::~SoilSurfaceNode() { stop(); }

void SoilSurfaceNode::stop() {
  if (health_) restart_.store(health_->restart_requested());
  health_.reset();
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
  if (requests_.count(r.request_id()) || ledger_->find("request:" + r.request_id())) {
    // Seen before (also by an earlier process): its SoilSurface again, once there is one.
    republish_.push_back(r.request_id());
    cv_.notify_all();
    if (requests_.count(r.request_id())) return;
  }
  requests_[r.request_id()] = {r.container_id(), r.pot_height_m(), r.pot_top_diameter_m()};
  request_order_.push_back(r.request_id());
  while (request_order_.size() > opt_.max_pending_requests) {
    requests_.erase(request_order_.front());
    request_order_.pop_front();
  }
  cv_.notify_all();
}

void SoilSurfaceNode::on_image(msg::Image& i) {
  if (i.request_id().empty()) return;
  // Moved, not copied (a 640x480 image is 0.9 MB), and shared with the worker.
  auto image = std::make_shared<const msg::Image>(std::move(i));
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string rid = image_key(image->request_id(), image->view_index(), image->views());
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
    bool republishing = false;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return stop_ || !clouds_.empty() || !republish_.empty(); });
      if (stop_) return;
      if (!republish_.empty()) {
        republishing = true;
        const std::string id = std::move(republish_.front());
        republish_.pop_front();
        lock.unlock();
        if (const auto e = ledger_->find("request:" + id);
            e && e->state == common::LedgerState::Done) {
          again = dds::from_cdr<msg::SoilSurface>(e->answer);
          // SoilSurface is keyed by container (state): only the container's latest is
          // published again, an older one would replace it for every late joiner.
          if (again && ledger_->value("latest:" + again->container_id()).value_or("") != id) {
            IWM_LOG_INFO("capture_request_repeated",
                         "request={} (not the container's latest soil surface: on record, not "
                         "published again)",
                         id);
            again.reset();
          }
        }
        lock.lock();
      } else {
        c = std::move(clouds_.front());
        clouds_.pop_front();
      }
    }
    if (again) {
      const bool ok = writer_.write(*again);
      IWM_LOG_INFO("capture_request_repeated", "request={} republished={} status={}",
                   again->request_id(), ok, again->status());
    }
    if (republishing) continue;
    process(c);
  }
}

void SoilSurfaceNode::publish(const Detection& d, const std::string& container,
                              const std::string& request, const std::string& cloud_key) {
  msg::SoilSurface m = to_msg(d, container, request);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    m.header(dds::make_header(wall_clock().now(), "base", seq_));
    ++published_;
  }
  // On record before it is written: a subscriber that sees it may repeat the request at once,
  // and the repeat must find it.
  try {
    const std::string bytes = dds::to_cdr(m);
    ledger_->finish(cloud_key, bytes);
    ledger_->finish("request:" + request, bytes);
    ledger_->set_value("latest:" + container, request);
  } catch (const common::LedgerError& e) {
    IWM_LOG_ERROR("ledger_write_failed", "request={} error=\"{}\"", request, e.what());
  }
  if (!writer_.write(m)) {
    IWM_LOG_ERROR("write_failed", "topic={} request={}", dds::topics::kSoilSurface.name, request);
  }
  if (ros2_) ros2_->publish(m);
}

void SoilSurfaceNode::process(const QueuedCloud& q) {
  const msg::PointCloud& c = q.cloud;
  const common::TimeNs started = wall_clock().now();
  const std::string& rid = c.request_id();
  const std::string key = "cloud:" + rid + "#" + std::to_string(c.header().seq());
  try {
    using Action = common::CommandLedger::Action;
    const auto a = ledger_->admit(key, "");
    if (a.action == Action::Repeat || a.action == Action::InProgress) {
      IWM_LOG_DEBUG("cloud_repeated", "request={} seq={}", rid, c.header().seq());
      return;
    }
    // Execute, or Interrupted (an earlier process died on it): a detection only observes.
  } catch (const common::LedgerError& e) {
    IWM_LOG_ERROR("ledger_write_failed", "request={} error=\"{}\" (processed unrecorded)", rid,
                  e.what());
  }
  Request req;
  bool known = false;
  std::shared_ptr<const msg::Image> image;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    // The CaptureRequest and the Image travel on other topics and may arrive a little later.
    known = cv_.wait_for(lock, std::chrono::milliseconds(opt_.request_wait_ms), [&] {
      return stop_ || requests_.count(rid) > 0;
    }) && requests_.count(rid) > 0;
    if (known) req = requests_[rid];
    const std::string ik = image_key(rid, c.view_index(), c.views());
    cv_.wait_for(lock, std::chrono::milliseconds(opt_.image_wait_ms),
                 [&] { return stop_ || images_.count(ik) > 0; });
    if (auto it = images_.find(ik); it != images_.end()) image = it->second;
  }
  const std::string container = !c.container_id().empty() ? c.container_id() : req.container_id;
  Detection bad;
  bad.status = Status::BadInput;
  if (!known) {
    ++rejects_;
    IWM_LOG_WARN("cloud_ignored", "request={} container={} reason=unknown_request", rid, container);
    ledger_->forget(key);  // not answered: the same cloud sent again later is processed
    return;
  }
  if (container.empty()) {
    IWM_LOG_WARN("cloud_ignored", "request={} reason=no_container_id", rid);
    ledger_->forget(key);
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
    ++rejects_;
    IWM_LOG_WARN("bad_input", "request={} container={} reason={}", rid, container, bad.reason);
    publish(bad, container, rid, key);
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
  std::optional<MultiViewDetection> multi;
  Detection d;
  if (c.views() > 1) {
    // A view of a multi-view capture: kept until the observation view (the camera's last).
    pot.expected_center = opt_.workstation.pot_center;
    auto& group = groups_[rid];
    if (group.empty()) group_order_.push_back(rid);
    group.push_back(std::make_unique<StoredView>(StoredView{c, image}));
    while (group_order_.size() > kMaxGroups) {
      groups_.erase(group_order_.front());
      group_order_.pop_front();
    }
    if (c.view_index() != 0) {
      IWM_LOG_INFO("view_received", "request={} container={} view={}/{}", rid, container,
                   c.view_index(), c.views());
      try {
        ledger_->finish(key, "view " + std::to_string(c.view_index()) + " kept");
      } catch (const common::LedgerError& e) {
        IWM_LOG_ERROR("ledger_write_failed", "request={} error=\"{}\"", rid, e.what());
      }
      return;
    }
    // View 0 first (its image is the appearance), the others in their order.
    std::vector<const StoredView*> order;
    for (const auto& v : group) {
      if (v->cloud.view_index() == 0) order.insert(order.begin(), v.get());
    }
    for (const auto& v : group) {
      if (v->cloud.view_index() != 0) order.push_back(v.get());
    }
    std::vector<CloudMsgView> clouds;
    std::vector<std::optional<ImageMsgView>> images;
    clouds.reserve(order.size());
    images.reserve(order.size());
    std::vector<ViewInput> views;
    for (const StoredView* v : order) {
      clouds.push_back(view_of(v->cloud));
      images.emplace_back();
      if (v->image) {
        images.back() = view_of(*v->image);
        if (!images.back()->error.empty()) images.back().reset();
      }
      if (!clouds.back().error.empty() || !dds::is_rigid(v->cloud.T_base_camera(), 1e-4)) {
        IWM_LOG_WARN("view_ignored", "request={} view={} reason=malformed cloud or pose", rid,
                     v->cloud.view_index());
        continue;
      }
      views.push_back({clouds.back().view, dds::from_msg(v->cloud.T_base_camera()),
                       images.back() ? &images.back()->view : nullptr});
    }
    multi = perception_.detect(views, pot);
    d = multi->detection;
    groups_.erase(rid);
    std::erase(group_order_, rid);
  } else {
    d = perception_.pipeline().detect(cv.view, dds::from_msg(c.T_base_camera()), pot,
                                      iv ? &iv->view : nullptr);
  }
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
  if (multi) publish_occupancy(*multi, container, rid);
  publish(d, container, rid, key);
}

void SoilSurfaceNode::publish_occupancy(const MultiViewDetection& m, const std::string& container,
                                        const std::string& request) {
  msg::Canopy c;
  c.container_id(container);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    c.header(dds::make_header(wall_clock().now(), "base", seq_));
  }
  c.request_id(request);
  c.views(static_cast<std::uint32_t>(m.views.size()));
  c.height_m(m.canopy.height_m);
  c.cover_frac(m.canopy.cover_frac);
  c.volume_m3(m.canopy.volume_m3);
  c.voxels(static_cast<std::uint32_t>(m.canopy.voxels));
  c.soil_seen_frac(m.soil_seen_frac);
  for (const auto& v : m.views) c.view_soil_seen_frac().push_back(v.soil_seen_frac);
  c.clearance_m(m.clearance_m);
  const bool map_decides = m.views.size() > 1 || opt_.multiview.single_view_uses_map;
  c.path_status(!m.map ? "not_checked"
                : m.path.found ? (map_decides ? "clear" : "not_checked")
                               : "no_clear_path");
  c.path_reason(m.path.reason);
  if (!canopy_writer_.write(c)) {
    IWM_LOG_ERROR("write_failed", "topic={} request={}", dds::topics::kCanopy.name, request);
  }
  double insert_ms = 0.0, total_ms = 0.0;
  for (const auto& t : m.timings) {
    if (t.stage == "occupancy_insert") insert_ms = t.ms;
    if (t.stage == "total") total_ms = t.ms;
  }
  IWM_LOG_INFO("canopy",
               "request={} container={} views={} soil_seen={:.3f} height_m={:.3f} cover={:.3f} "
               "volume_m3={:.6f} clearance_m={:.4f} path={} insert_ms={:.1f} total_ms={:.1f} {}",
               request, container, m.views.size(), m.soil_seen_frac, m.canopy.height_m,
               m.canopy.cover_frac, m.canopy.volume_m3, m.clearance_m, c.path_status(), insert_ms,
               total_ms, m.path.reason);
  if (!m.map) return;
  msg::OccupancyMap om;
  om.container_id(container);
  om.header(c.header());
  om.request_id(request);
  om.binary(true);
  om.id("OcTree");
  om.resolution(opt_.multiview.occupancy.resolution_m);
  const std::string bytes = m.map->binary();
  om.data().assign(bytes.begin(), bytes.end());
  if (!map_writer_.write(om)) {
    IWM_LOG_ERROR("write_failed", "topic={} request={}", dds::topics::kOccupancyMap.name, request);
  }
  if (!opt_.maps_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(opt_.maps_dir, ec);
    std::string err;
    std::string name = container;
    for (char& ch : name) {
      if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '_' && ch != '.') ch = '_';
    }
    const std::string path = opt_.maps_dir + "/" + name + ".bt";
    if (ec || !m.map->write_bt(path, &err)) {
      IWM_LOG_WARN("octomap_not_written", "path={} reason=\"{}\"", path,
                   ec ? ec.message() : err);
    }
  }
}

}  // namespace iwm::soil_surface
