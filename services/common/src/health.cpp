#include "iwm/dds/health.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "iwm/common/clock.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/dds/convert.hpp"

#if IWM_HAVE_SYSTEMD
#include <systemd/sd-daemon.h>
#endif

namespace iwm::dds {
namespace {

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::string host_name() {
  char buf[256] = {0};
  if (::gethostname(buf, sizeof(buf) - 1) != 0) return "";
  return buf;
}

}  // namespace

std::uint64_t resident_memory_bytes() {
  std::ifstream f("/proc/self/statm");
  std::uint64_t size = 0, resident = 0;
  if (!(f >> size >> resident)) return 0;
  return resident * static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
}

bool systemd_notify(const std::string& state) {
#if IWM_HAVE_SYSTEMD
  return sd_notify(0, state.c_str()) > 0;
#else
  (void)state;
  return false;
#endif
}

namespace {
/// IWM_UNMATCHED_TIMEOUT_S overrides the watchdog's unmatched timeout: where no supervisor
/// starts an exited service again (a test harness that runs the binaries itself), waiting
/// longer lets a slow pair match instead of losing the service.
double unmatched_timeout_from_env(double fallback) {
  const char* v = std::getenv("IWM_UNMATCHED_TIMEOUT_S");
  if (v == nullptr || *v == '\0') return fallback;
  char* end = nullptr;
  const double x = std::strtod(v, &end);
  if (end == v || *end != '\0' || !std::isfinite(x) || x < 0.0 || x > 86400.0) {
    IWM_LOG_WARN("bad_environment",
                 "IWM_UNMATCHED_TIMEOUT_S=\"{}\" is not a number of seconds in [0, 86400]; using {} s",
                 v, fallback);
    return fallback;
  }
  return x;
}
}  // namespace

HealthReporter::HealthReporter(Participant& p, HealthOptions options)
    : participant_(p), options_(options), writer_(p, topics::kHealth), started_ns_(steady_ns()) {
  options_.unmatched_timeout_s = unmatched_timeout_from_env(options_.unmatched_timeout_s);
}

HealthReporter::~HealthReporter() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  state_ = "stopping";
  writer_.write(snapshot());
  systemd_notify("STOPPING=1");
}

void HealthReporter::expect(std::string what, std::function<std::size_t()> matched,
                            std::string peer) {
  std::lock_guard<std::mutex> lock(mutex_);
  expected_.push_back({std::move(what), std::move(matched), std::move(peer), -1.0});
}

void HealthReporter::counter(std::string name, std::function<double()> value) {
  std::lock_guard<std::mutex> lock(mutex_);
  counters_.emplace_back(std::move(name), std::move(value));
}

void HealthReporter::rejects(std::function<std::uint64_t()> count) {
  std::lock_guard<std::mutex> lock(mutex_);
  rejects_ = std::move(count);
}

void HealthReporter::loop_tick(double period_ms) {
  ticks_reported_.store(true, std::memory_order_relaxed);
  loop_ms_.store(period_ms, std::memory_order_relaxed);
  double m = loop_max_ms_.load(std::memory_order_relaxed);
  while (period_ms > m && !loop_max_ms_.compare_exchange_weak(m, period_ms)) {
  }
  last_tick_ns_.store(steady_ns(), std::memory_order_relaxed);
}

void HealthReporter::start() {
  if (thread_.joinable()) return;
  state_ = "ok";
  systemd_notify("READY=1");
  thread_ = std::thread([this] { run(); });
}

void HealthReporter::check_watchdog(double now_s, std::vector<std::string>& unmatched,
                                    std::string& detail) {
  const auto present = participant_.discovered_participants();
  for (auto& e : expected_) {
    if (e.matched() > 0) {
      e.unmatched_since_s = -1.0;
      continue;
    }
    unmatched.push_back(e.what);
    const bool peer_here =
        !e.peer.empty() && std::find(present.begin(), present.end(), e.peer) != present.end();
    if (!peer_here) {
      // The peer is not running: nothing this service can repair.
      e.unmatched_since_s = -1.0;
      if (detail.empty()) detail = e.what + " unmatched (" + (e.peer.empty() ? "peer" : e.peer) +
                                   " not discovered)";
      continue;
    }
    if (e.unmatched_since_s < 0.0) e.unmatched_since_s = now_s;
    const double for_s = now_s - e.unmatched_since_s;
    detail = e.what + " unmatched for " + std::to_string(static_cast<int>(for_s)) + " s while " +
             e.peer + " is discovered";
    if (options_.unmatched_timeout_s > 0.0 && for_s >= options_.unmatched_timeout_s &&
        !restart_.load()) {
      IWM_LOG_ERROR("watchdog_restart",
                    "endpoint=\"{}\" peer={} unmatched_s={:.0f} (a pair that never matches: "
                    "exiting so that the service starts again on a fresh participant)",
                    e.what, e.peer, for_s);
      common::request_shutdown();
      restart_.store(true);  // after the request: whoever sees it sees the shutdown too
    }
  }
}

msg::Health HealthReporter::snapshot() {
  msg::Health h;
  h.service(participant_.options().name);
  h.header(make_header(common::WallClock().now(), "", seq_));
  h.host(host_name());
  h.pid(static_cast<std::uint32_t>(::getpid()));
  h.uptime_s(static_cast<double>(steady_ns() - started_ns_) * 1e-9);
  h.loop_time_ms(loop_ms_.load());
  h.loop_time_max_ms(loop_max_ms_.load());
  h.resident_memory_bytes(resident_memory_bytes());
  std::vector<std::string> unmatched;
  std::string detail;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    check_watchdog(h.uptime_s(), unmatched, detail);
    std::vector<std::string> expected;
    for (const auto& e : expected_) expected.push_back(e.what);
    h.expected_peers(expected);
    h.rejects(rejects_ ? rejects_() : 0);
    std::vector<msg::HealthCounter> cs;
    for (const auto& [name, value] : counters_) {
      msg::HealthCounter c;
      c.name(name);
      c.value(value());
      cs.push_back(c);
    }
    h.counters(cs);
  }
  h.unmatched_peers(unmatched);
  std::string state = state_;
  std::string problem;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    problem = problem_;
  }
  if (!problem.empty()) detail = detail.empty() ? problem : problem + "; " + detail;
  if (state == "ok" && (!unmatched.empty() || restart_.load() || !problem.empty())) {
    state = "degraded";
  }
  h.state(state);
  h.detail(detail);
  return h;
}

void HealthReporter::set_problem(std::string problem) {
  std::lock_guard<std::mutex> lock(mutex_);
  problem_ = std::move(problem);
}

void HealthReporter::run() {
  const auto period = std::chrono::duration<double>(options_.period_s);
  double window_s = 0.0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mutex_);
      if (cv_.wait_for(lock, period, [this] { return stop_; })) return;
    }
    const msg::Health h = snapshot();
    if (!writer_.write(h)) IWM_LOG_WARN("write_failed", "topic={}", topics::kHealth.name);
    // systemd's watchdog: pinged while the main loop (when it reports) is alive.
    const bool stalled =
        ticks_reported_.load() &&
        static_cast<double>(steady_ns() - last_tick_ns_.load()) * 1e-9 > options_.stall_timeout_s;
    if (!stalled) systemd_notify("WATCHDOG=1");
    window_s += options_.period_s;
    if (window_s >= 10.0) {  // loop_time_max_ms is the maximum of the last 10 s
      window_s = 0.0;
      loop_max_ms_.store(loop_ms_.load());
    }
  }
}

}  // namespace iwm::dds
