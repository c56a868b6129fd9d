#include "iwm/probe/probe_node.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "iwm/common/clock.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/dds/cdr.hpp"
#include "iwm/dds/convert.hpp"
#include "iwm/probe/serial.hpp"

namespace iwm::probe {

namespace {
/// The configured backend, checked: one that cannot start throws with the reason.
std::unique_ptr<ProbeBackend> start_backend(const ProbeConfig& c) {
  auto b = make_probe_backend(c);
  std::string why;
  if (!b->ready(why)) {
    throw std::runtime_error(std::string("probe backend '") + b->name() +
                             "' cannot start: " + why);
  }
  IWM_LOG_INFO("probe_backend", "backend={}", b->name());
  return b;
}

/// What a request asks, so that an id reused for another request is told apart from a repeat.
std::string signature(const msg::ProbeRequest& r) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "|%.17g|%.17g", r.insertion_depth_m(), r.window_s());
  return r.container_id() + buf;
}
}  // namespace

ProbeNode::ProbeNode(dds::Participant& participant, ProbeConfig config,
                     std::map<std::string, Texture> registry)
    : config_(std::move(config)),
      backend_(start_backend(config_)),
      reader_(*backend_, fit_calibrations(config_), config_.reader),
      registry_(std::move(registry)),
      ledger_(common::open_ledger(config_.state, "probe.db", "probe/" + config_.state_scope)),
      writer_(participant, dds::topics::kProbeReading) {
  seq_ = ledger_->counter("reading_seq");
  // Only the simulation reads the world's truth; a device backend takes the texture from the
  // greenhouse registry.
  if (auto* sim = dynamic_cast<SimProbeBackend*>(backend_.get())) {
    sim_feed_ = std::make_unique<SimSoilFeed>(participant, *sim, config_.sim_soil_temperature_c);
  }
  request_reader_ = std::make_unique<dds::Reader<msg::ProbeRequest>>(
      participant, dds::topics::kProbeRequest,
      [this](const msg::ProbeRequest& r) { on_request(r); });
  health_ = std::make_unique<dds::HealthReporter>(participant);
  dds::expect_matched(*health_, *request_reader_,
                      std::string("reader ") + dds::topics::kProbeRequest.name, "iwm_scheduler");
  dds::expect_matched(*health_, writer_, std::string("writer ") + dds::topics::kProbeReading.name,
                      "iwm_scheduler");
  health_->rejects([this] { return rejects_.load(); });
  health_->counter("readings", [this] { return double(readings_executed()); });
  health_->counter("ledger.repeats", [this] { return double(ledger_->stats().repeats); });
  health_->counter("ledger.conflicts", [this] { return double(ledger_->stats().conflicts); });
  health_->counter("ledger.write_errors", [this] { return double(ledger_->stats().write_errors); });
  if (const auto* serial = dynamic_cast<const SerialProbeBackend*>(backend_.get())) {
    health_->counter("serial.connected",
                     [serial] { return serial->stats().connected ? 1.0 : 0.0; });
    health_->counter("serial.disconnects",
                     [serial] { return double(serial->stats().disconnects); });
    health_->counter("serial.bad_lines", [serial] {
      const SerialStats s = serial->stats();
      return double(s.bad_checksum + s.malformed + s.overlong);
    });
    health_->counter("serial.lost_samples",
                     [serial] { return double(serial->stats().lost_samples); });
  }
  health_->start();
  // Last: a constructor that throws before this leaves no thread to terminate the process.
  thread_ = std::thread([this] { worker(); });
}

ProbeNode::~ProbeNode() { stop(); }

void ProbeNode::stop() {
  if (health_) restart_.store(health_->restart_requested());
  health_.reset();
  request_reader_.reset();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  sim_feed_.reset();  // after the worker, which asks it for textures
}

std::size_t ProbeNode::readings_published() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return published_;
}

std::size_t ProbeNode::readings_executed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return executed_;
}

msg::ProbeReading ProbeNode::answer(const msg::ProbeRequest& req, bool& executed, bool& stale) {
  static const common::WallClock clock;
  executed = false;
  stale = false;
  auto fresh = [&](msg::ProbeReading out) {
    out.header(dds::make_header(clock.now(), "probe", seq_));
    return out;
  };
  if (req.request_id().empty()) return fresh(rejected(req, "empty request_id"));
  common::CommandLedger::Admission a;
  try {
    a = ledger_->admit(req.request_id(), signature(req));
  } catch (const common::LedgerError& e) {
    IWM_LOG_ERROR("ledger_write_failed", "request={} error=\"{}\"", req.request_id(), e.what());
    return fresh(rejected(req, std::string("cannot record the request: ") + e.what()));
  }
  using Action = common::CommandLedger::Action;
  if (a.action == Action::Repeat) {
    if (auto stored = dds::from_cdr<msg::ProbeReading>(a.entry.answer)) {
      // ProbeReading is keyed by container (state): an old reading published again would
      // become the container's current one for every late joiner. Only the latest is.
      if (ledger_->value("latest:" + stored->container_id()).value_or("") != req.request_id()) {
        IWM_LOG_INFO("probe_request_repeated",
                     "request={} container={} (not the container's latest reading: on record, "
                     "not published again)",
                     req.request_id(), req.container_id());
        stale = true;
        return *stored;
      }
      IWM_LOG_INFO("probe_request_repeated", "request={} container={}", req.request_id(),
                   req.container_id());
      return *stored;
    }
    IWM_LOG_ERROR("ledger_answer_unreadable", "request={}", req.request_id());
    return fresh(rejected(req, "executed before; its stored reading is unreadable"));
  }
  if (a.action == Action::Conflict) {
    IWM_LOG_WARN("probe_request_id_reused", "request={} asks {} stored {}", req.request_id(),
                 signature(req), a.entry.signature);
    return fresh(rejected(req, "request_id reused for another request (stored: " +
                                   a.entry.signature + ")"));
  }
  // Execute, or Interrupted: a previous probe process died while reading. A reading only
  // observes the soil (the arm holds the probe in it), so it is taken again.
  IWM_LOG_INFO("probe_request", "request={} container={} depth_m={} window_s={}{}",
               req.request_id(), req.container_id(), req.insertion_depth_m(), req.window_s(),
               a.action == Action::Interrupted ? " (interrupted by a restart: read again)" : "");
  msg::ProbeReading out = fresh(handle(req));
  executed = true;
  try {
    ledger_->finish(req.request_id(), dds::to_cdr(out));
    ledger_->set_counter("reading_seq", seq_);
    ledger_->set_value("latest:" + req.container_id(), req.request_id());
  } catch (const common::LedgerError& e) {
    IWM_LOG_ERROR("ledger_write_failed", "request={} error=\"{}\"", req.request_id(), e.what());
  }
  return out;
}

void ProbeNode::on_request(const msg::ProbeRequest& r) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(r);
  }
  cv_.notify_one();
}

msg::ProbeReading ProbeNode::rejected(const msg::ProbeRequest& r, const std::string& reason) {
  msg::ProbeReading out;
  out.container_id(r.container_id());
  out.request_id(r.request_id());
  out.quality("rejected");
  out.reason(reason);
  return out;
}

msg::ProbeReading ProbeNode::handle(const msg::ProbeRequest& r) {
  if (r.container_id().empty()) return rejected(r, "empty container_id");
  if (!std::isfinite(r.insertion_depth_m()) || !std::isfinite(r.window_s())) {
    return rejected(r, "insertion_depth_m or window_s is not finite");
  }
  if (r.window_s() < 0.0) {  // 0 asks for the default window; below that is a broken request
    return rejected(r, "window_s " + std::to_string(r.window_s()) + " is negative");
  }
  if (r.window_s() > config_.max_window_s) {
    return rejected(r, "window_s " + std::to_string(r.window_s()) + " exceeds max_window_s " +
                           std::to_string(config_.max_window_s));
  }
  std::optional<Texture> texture;
  if (sim_feed_) {
    texture = sim_feed_->texture(r.container_id());
    if (!texture) {
      return rejected(r, "unknown container '" + r.container_id() + "' (no SimTruth for it)");
    }
  }
  if (!texture) {
    auto it = registry_.find(r.container_id());
    if (it == registry_.end()) {
      return rejected(
          r, "unknown container '" + r.container_id() + "' (not in the greenhouse registry)");
    }
    texture = it->second;
  }
  const double window = r.window_s() > 0.0 ? r.window_s() : config_.default_window_s;
  const auto start = std::chrono::steady_clock::now();
  const ProbeReading pr = reader_.read(r.container_id(), *texture, r.insertion_depth_m(), window);
  if (config_.pace_realtime && pr.quality != ProbeQuality::Rejected) {
    const auto until = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                   std::chrono::duration<double>(window));
    while (std::chrono::steady_clock::now() < until && !common::shutdown_requested()) {
      std::unique_lock<std::mutex> lock(mutex_);
      if (stop_) break;
      cv_.wait_until(
          lock, std::min(until, std::chrono::steady_clock::now() + std::chrono::milliseconds(50)));
    }
  }
  msg::ProbeReading out;
  out.container_id(r.container_id());
  out.request_id(r.request_id());
  out.quality(quality_name(pr.quality));
  out.reason(pr.reason);
  out.raw(pr.raw);
  out.resistance_ohm(std::isfinite(pr.resistance_ohm) ? pr.resistance_ohm : 1e12);
  out.vwc(pr.vwc);
  out.vwc_std(pr.vwc_std);
  out.temperature_c(pr.temperature_c);
  out.temperature_measured(pr.temperature_measured);
  out.samples(static_cast<std::uint32_t>(pr.samples));
  out.texture(common::texture_name(pr.texture));
  return out;
}

void ProbeNode::worker() {
  common::WallClock clock;
  for (;;) {
    msg::ProbeRequest req;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
      if (stop_) return;
      req = std::move(queue_.front());
      queue_.pop_front();
    }
    bool executed = false, stale = false;
    const msg::ProbeReading out = answer(req, executed, stale);
    if (stale) continue;
    if (executed) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++executed_;
    }
    if (out.quality() == "rejected") {
      ++rejects_;
      IWM_LOG_WARN("probe_rejected", "request={} container={} reason={}", req.request_id(),
                   req.container_id(), out.reason());
    } else {
      IWM_LOG_INFO("probe_reading",
                   "request={} container={} quality={} raw={:.1f} r_ohm={:.0f} vwc={:.4f} "
                   "std={:.4f} samples={} temp_c={:.2f} ({})",
                   out.request_id(), out.container_id(), out.quality(), out.raw(),
                   out.resistance_ohm(), out.vwc(), out.vwc_std(), out.samples(),
                   out.temperature_c(), out.temperature_measured() ? "thermistor" : "assumed");
    }
    if (!writer_.write(out)) {
      IWM_LOG_ERROR("write_failed", "topic={} request={}", dds::topics::kProbeReading.name,
                    req.request_id());
    }
    std::lock_guard<std::mutex> lock(mutex_);
    ++published_;
  }
}

}  // namespace iwm::probe
