#include "camera_node.hpp"

#include <chrono>
#include <cmath>
#include <functional>

#include "convert.hpp"
#include "iwm/common/clock.hpp"
#include "iwm/common/log.hpp"
#include "iwm/dds/cdr.hpp"
#include "iwm/dds/convert.hpp"

namespace iwm::camera {

CameraNode::CameraNode(dds::Participant& participant, CameraConfig config, common::Workstation ws,
                       std::unique_ptr<CameraBackend> backend,
                       std::unique_ptr<SimSceneFeed> scenes)
    : cfg_(std::move(config)),
      ws_(std::move(ws)),
      backend_(std::move(backend)),
      info_writer_(participant, dds::topics::kCameraInfo),
      cloud_writer_(participant, dds::topics::kPointCloud),
      image_writer_(participant, dds::topics::kImage),
      view_writer_(participant, dds::topics::kViewRequest) {
  ledger_ = common::open_ledger(cfg_.state, "camera.db",
                                "camera/domain-" + std::to_string(participant.options().domain));
  static const common::WallClock clock;
  msg::CameraInfo info = to_info_msg(backend_->intrinsics(), ws_.T_flange_camera, ws_.camera_id);
  info.header(dds::make_header(clock.now(), cfg_.frame_id, seq_));
  if (!info_writer_.write(info)) throw std::runtime_error("cannot publish CameraInfo");
  arm_reader_ = std::make_unique<dds::Reader<msg::ArmState>>(
      participant, dds::topics::kArmState, [this](const msg::ArmState& a) { on_arm(a); });
  view_reader_ = std::make_unique<dds::Reader<msg::ViewResult>>(
      participant, dds::topics::kViewResult, [this](const msg::ViewResult& v) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (view_results_.size() > 256) view_results_.clear();
        view_results_[v.request_id()] = v;
        cv_.notify_all();
      });
  scenes_ = std::move(scenes);
  request_reader_ = std::make_unique<dds::Reader<msg::CaptureRequest>>(
      participant, dds::topics::kCaptureRequest,
      [this](const msg::CaptureRequest& r) { on_request(r); });
  health_ = std::make_unique<dds::HealthReporter>(participant);
  dds::expect_matched(*health_, *request_reader_,
                      std::string("reader ") + dds::topics::kCaptureRequest.name, "iwm_scheduler");
  dds::expect_matched(*health_, cloud_writer_,
                      std::string("writer ") + dds::topics::kPointCloud.name, "iwm_soil_surface");
  dds::expect_matched(*health_, *arm_reader_, std::string("reader ") + dds::topics::kArmState.name,
                      "iwm_arm");
  health_->rejects([this] { return rejects_.load(); });
  health_->counter("frames", [this] { return double(frames_published()); });
  health_->counter("ledger.repeats", [this] { return double(ledger_->stats().repeats); });
  health_->counter("ledger.write_errors", [this] { return double(ledger_->stats().write_errors); });
  health_->start();
  // Last: a constructor that throws before this leaves no thread to terminate the process.
  thread_ = std::thread([this] { worker(); });
}

CameraNode::~CameraNode() { stop(); }

void CameraNode::stop() {
  if (health_) restart_.store(health_->restart_requested());
  health_.reset();
  request_reader_.reset();
  arm_reader_.reset();
  view_reader_.reset();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (scenes_) scenes_->stop();  // a capture waiting for a container's truth gives up
  if (thread_.joinable()) thread_.join();
  scenes_.reset();
}

std::size_t CameraNode::frames_published() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return published_;
}

void CameraNode::on_arm(const msg::ArmState& a) {
  if (!dds::is_rigid(a.T_base_flange(), 1e-4)) return;
  ArmPose p{dds::from_msg(a.T_base_flange()), std::vector<double>(a.q().begin(), a.q().end()),
            a.mode(), a.active_request_id()};
  std::lock_guard<std::mutex> lock(mutex_);
  const bool notify = !arm_.has_value() || arm_->active_request_id != p.active_request_id ||
                      arm_->mode != p.mode;
  arm_ = std::move(p);
  if (notify) cv_.notify_all();
}

void CameraNode::on_request(const msg::CaptureRequest& r) {
  std::lock_guard<std::mutex> lock(mutex_);
  queue_.push_back(r);
  cv_.notify_all();
}

void CameraNode::worker() {
  using namespace std::chrono;
  const bool streaming = cfg_.stream_rate_hz > 0.0;
  const auto period =
      streaming ? duration_cast<steady_clock::duration>(duration<double>(1.0 / cfg_.stream_rate_hz))
                : steady_clock::duration::max();
  auto next = steady_clock::now() + (streaming ? period : hours(1));
  for (;;) {
    std::optional<msg::CaptureRequest> req;
    std::optional<ArmPose> arm;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      if (streaming) {
        cv_.wait_until(lock, next, [this] { return stop_ || !queue_.empty(); });
      } else {
        cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
      }
      if (stop_) return;
      if (!queue_.empty()) {
        req = std::move(queue_.front());
        queue_.pop_front();
      } else {
        arm = arm_;
      }
    }
    if (req) {
      handle(*req);
      continue;
    }
    next += period;
    if (steady_clock::now() > next) next = steady_clock::now() + period;
    if (arm) {
      CaptureContext ctx;
      ctx.frame_seed = ++frame_counter_;
      capture_and_publish("", "", ctx, *arm);
    }
  }
}

namespace {
constexpr std::size_t kRemembered = 4;
}  // namespace

void CameraNode::remember(const std::string& id, Answer a) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (answers_.count(id) == 0) answer_order_.push_back(id);
  answers_[id] = std::move(a);
  while (answer_order_.size() > kRemembered) {
    answers_.erase(answer_order_.front());
    answer_order_.pop_front();
  }
}

void CameraNode::handle(const msg::CaptureRequest& r) {
  const std::string& id = r.request_id();
  if (id.empty()) {
    IWM_LOG_WARN("capture_refused", "request= container={} reason=empty request_id",
                 r.container_id());
    return;
  }
  auto refuse = [&](const std::string& reason) {
    ++rejects_;
    IWM_LOG_WARN("capture_refused", "request={} container={} reason={}", id, r.container_id(),
                 reason);
    remember(id, Answer{std::nullopt, reason});
    try {
      ledger_->finish(id, "refused: " + reason);
    } catch (const common::LedgerError& e) {
      IWM_LOG_ERROR("ledger_write_failed", "request={} error=\"{}\"", id, e.what());
    }
  };
  using Action = common::CommandLedger::Action;
  Action action = Action::Execute;
  std::string stored;
  try {
    const auto a = ledger_->admit(id, dds::signature_of(r));
    action = a.action;
    stored = a.entry.answer;
  } catch (const common::LedgerError& e) {
    IWM_LOG_ERROR("ledger_write_failed", "request={} error=\"{}\" (captured unrecorded)", id,
                  e.what());
  }
  if (action == Action::Conflict) {
    IWM_LOG_WARN("capture_refused", "request={} reason=request_id reused for another request", id);
    return;
  }
  if (action == Action::Repeat || action == Action::InProgress) {
    // Executed at most once: the previous answer again, not a second capture.
    std::unique_lock<std::mutex> lock(mutex_);
    const auto it = answers_.find(id);
    if (it == answers_.end()) {
      IWM_LOG_INFO("capture_request_repeated", "request={} answer=\"{}\" (frames no longer kept)",
                   id, stored);
      return;
    }
    if (!it->second.frame) {
      IWM_LOG_WARN("capture_refused", "request={} container={} reason={} (repeated)", id,
                   r.container_id(), it->second.refused);
      return;
    }
    const auto frame = *it->second.frame;
    lock.unlock();
    const bool ok = image_writer_.write(frame.first) && cloud_writer_.write(frame.second);
    IWM_LOG_INFO("capture_request_repeated", "request={} republished_last_frame={}", id, ok);
    return;
  }
  // Execute, or Interrupted (an earlier camera process died capturing it): a capture only
  // observes, so it is taken (again).
  if (r.frames() == 0 || r.frames() > 30) return refuse("frames must be 1..30");
  if (r.container_id().empty()) return refuse("empty container_id");
  // Wait for the arm pose (and, with the simulated backend, the container's scene) a bounded
  // time.
  std::optional<ArmPose> arm;
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>(cfg_.arm_state_timeout_s));
  {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_until(lock, until, [&] { return stop_ || arm_.has_value(); });
    arm = arm_;
  }
  if (!arm) return refuse("no ArmState received: camera pose unknown");
  CaptureContext ctx;
  if (scenes_) {
    std::string why;
    ctx.scene = scenes_->scene(r.container_id(), until, why);
    if (!ctx.scene) return refuse(why);
  }
  if (r.views() > 1) {
    if (r.views() > 8) return refuse("views must be 1..8");
    IWM_LOG_INFO("capture", "request={} container={} views={}", id, r.container_id(), r.views());
    std::string why;
    const std::uint32_t got = capture_views(r, ctx, why);
    if (got == 0) return refuse(why);
    try {
      ledger_->finish(id, "captured " + std::to_string(got) + " of " + std::to_string(r.views()) +
                              " views" + (why.empty() ? "" : " (" + why + ")"));
    } catch (const common::LedgerError& e) {
      IWM_LOG_ERROR("ledger_write_failed", "request={} error=\"{}\"", id, e.what());
    }
    return;
  }
  IWM_LOG_INFO("capture", "request={} container={} frames={}", id, r.container_id(), r.frames());
  const std::uint64_t base_seed = std::hash<std::string>{}(id);
  std::uint32_t captured = 0;
  for (std::uint32_t k = 0; k < r.frames(); ++k) {
    ctx.frame_seed = base_seed + k;
    if (!capture_and_publish(id, r.container_id(), ctx, *arm)) break;
    ++captured;
  }
  try {
    ledger_->finish(id, "captured " + std::to_string(captured) + " of " +
                            std::to_string(r.frames()) + " frames");
  } catch (const common::LedgerError& e) {
    IWM_LOG_ERROR("ledger_write_failed", "request={} error=\"{}\"", id, e.what());
  }
}

std::uint32_t CameraNode::capture_views(const msg::CaptureRequest& r, CaptureContext ctx,
                                        std::string& why) {
  static const common::WallClock clock;
  const std::string& id = r.request_id();
  const std::uint32_t K = r.views();
  // The other views first, the observation pose (view 0) last: the arm ends where sampling
  // starts, and the soil-surface service knows the visit's views are all in when view 0 is.
  std::vector<std::uint32_t> order;
  for (std::uint32_t k = 1; k < K; ++k) order.push_back(k);
  order.push_back(0);
  const std::uint64_t base_seed = std::hash<std::string>{}(id);
  std::uint32_t captured = 0;
  bool arm_silent = false;  // a view the arm never answered: the others are not waited for
  for (const std::uint32_t k : order) {
    const std::string vid = id + "/view-" + std::to_string(k);
    if (arm_silent && k != 0) {
      why += (why.empty() ? "" : "; ") + std::string("view ") + std::to_string(k) +
             ": skipped (the arm did not answer an earlier view)";
      continue;
    }
    msg::ViewRequest vr;
    vr.request_id(vid);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      vr.header(dds::make_header(clock.now(), "base", seq_));
    }
    vr.container_id(r.container_id());
    vr.view_index(k);
    vr.views(K);
    const auto until = std::chrono::steady_clock::now() +
                       std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(cfg_.view_timeout_s));
    // The arm answers once it is there and its state then names the view; the request is sent
    // again every second meanwhile (the arm answers a repeat from its record).
    std::optional<msg::ViewResult> result;
    std::optional<ArmPose> arm;
    while (!result && std::chrono::steady_clock::now() < until) {
      view_writer_.write(vr);
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait_until(lock, std::min(until, std::chrono::steady_clock::now() + std::chrono::seconds(1)),
                     [&] { return stop_ || view_results_.count(vid) > 0; });
      if (stop_) return captured;
      if (auto it = view_results_.find(vid); it != view_results_.end()) result = it->second;
    }
    std::string fail;
    if (!result) {
      fail = "no answer from the arm within " + std::to_string(cfg_.view_timeout_s) + " s";
      arm_silent = true;
    } else if (result->status() != "ok") {
      fail = result->status() + ": " + result->reason();
    } else {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait_until(lock, until, [&] {
        return stop_ || (arm_ && arm_->active_request_id == vid && arm_->mode == "viewing");
      });
      if (arm_ && arm_->active_request_id == vid && arm_->mode == "viewing") arm = arm_;
      if (!arm) fail = "the arm's state never showed it at the view";
    }
    if (!fail.empty()) {
      IWM_LOG_WARN("view_skipped", "request={} container={} view={}/{} reason=\"{}\"", id,
                   r.container_id(), k, K, fail);
      why += (why.empty() ? "" : "; ") + std::string("view ") + std::to_string(k) + ": " + fail;
      if (k == 0) {
        why = "the observation view failed (" + why + ")";
        return 0;  // the visit's views are answered only with the observation view
      }
      continue;
    }
    ctx.frame_seed = base_seed + k;
    if (!capture_and_publish(id, r.container_id(), ctx, *arm, k, K)) {
      why += (why.empty() ? "" : "; ") + std::string("view ") + std::to_string(k) + ": capture failed";
      if (k == 0) return 0;
      continue;
    }
    ++captured;
  }
  return captured;
}

bool CameraNode::capture_and_publish(const std::string& request_id, const std::string& container_id,
                                     const CaptureContext& ctx, const ArmPose& arm,
                                     std::uint32_t view_index, std::uint32_t views) {
  static const common::WallClock clock;
  const Eigen::Isometry3d T = arm.T_base_flange * ws_.T_flange_camera;
  Frame f;
  try {
    f = backend_->capture(T, ctx);
  } catch (const std::exception& e) {
    IWM_LOG_ERROR("capture_failed", "request={} error={}", request_id, e.what());
    return false;
  }
  msg::PointCloud cloud = to_cloud_msg(f);
  msg::Image image = to_image_msg(f);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto now = clock.now();
    cloud.header(dds::make_header(now, cfg_.frame_id, seq_));
    image.header(cloud.header());
  }
  for (auto* ids : {&cloud.camera_id(), &image.camera_id()}) *ids = ws_.camera_id;
  cloud.request_id(request_id);
  cloud.container_id(container_id);
  cloud.joint_positions(arm.q);
  cloud.view_index(view_index);
  cloud.views(views);
  image.request_id(request_id);
  image.container_id(container_id);
  image.view_index(view_index);
  image.views(views);
  if (const std::string err = bounds_error(cloud, image); !err.empty()) {
    IWM_LOG_ERROR("frame_not_published", "request={} reason={}", request_id, err);
    return false;
  }
  // Kept and counted before it is written, so that whoever sees it and repeats the request
  // finds it.
  if (!request_id.empty()) remember(request_id, Answer{std::make_pair(image, cloud), ""});
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++published_;
  }
  // Image first: the soil-surface service pairs the cloud with it.
  const bool ok = image_writer_.write(image) && cloud_writer_.write(cloud);
  if (!ok) {
    IWM_LOG_ERROR("write_failed", "request={} topic=camera", request_id);
    return false;
  }
  return true;
}

}  // namespace iwm::camera
