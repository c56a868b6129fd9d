#pragma once
// Every service's health on `iwm/health` (keyed by participant name), and its watchdog.
//
// Once a period the reporter publishes the service's state, uptime, its main loop's period,
// how many network inputs it refused, its resident memory, named counters, and which of the
// endpoints it needs are matched. The watchdog:
//  - an expected endpoint whose peer participant is discovered but which stays unmatched for
//    `unmatched_timeout_s` is the Fast DDS 2.9.1 fault of a secure writer/reader pair that never
//    matches (docs/deploy.md): the reporter logs it and requests shutdown with
//    restart_requested() set, so main exits non-zero and systemd (Restart=on-failure) starts
//    the service again on a fresh participant;
//  - under systemd (Type=notify, WatchdogSec) it sends READY=1 at start and WATCHDOG=1 each
//    period while the main loop keeps ticking (a loop stuck for `stall_timeout_s` stops the
//    pings, and systemd restarts the service).

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"

namespace iwm::dds {

/// Exit status of a service its watchdog stopped for a restart (EX_TEMPFAIL): systemd's
/// Restart=on-failure starts it again; launch scripts may too.
inline constexpr int kWatchdogExitCode = 75;

struct HealthOptions {
  double period_s = 1.0;
  /// An expected endpoint unmatched this long while its peer participant is discovered: the
  /// watchdog restarts the service (0: never). A sound pair matches within about a second of
  /// its peer's discovery (secure or not, on this machine under two busy cores too); 60 s, the
  /// value until 24 Dec 2026, outlasted a visit's three capture attempts (3 x 20 s), so the
  /// visit failed before the restart that would have repaired it.
  /// The environment's IWM_UNMATCHED_TIMEOUT_S (seconds) overrides it: for harnesses that run
  /// the binaries without a supervisor (tests/system/faults.sh, soak.sh: 60).
  double unmatched_timeout_s = 20.0;
  /// The main loop silent this long (when it reports ticks): no more systemd watchdog pings.
  double stall_timeout_s = 10.0;
};

/// Resident set size of this process, bytes (/proc/self/statm; 0 when unavailable).
std::uint64_t resident_memory_bytes();
/// sd_notify when running under systemd (NOTIFY_SOCKET set); false otherwise or on error.
bool systemd_notify(const std::string& state);

class HealthReporter {
 public:
  HealthReporter(Participant& p, HealthOptions options = {});
  ~HealthReporter();  ///< publishes "stopping" and stops the thread
  HealthReporter(const HealthReporter&) = delete;
  HealthReporter& operator=(const HealthReporter&) = delete;

  /// An endpoint the service needs: `what` ("writer iwm/ugv/mission"), its matched count, and
  /// the participant that should be on the other side ("iwm_ugv"; "" when any).
  void expect(std::string what, std::function<std::size_t()> matched, std::string peer = "");
  /// A named value published with each sample (read on the reporter's thread: thread-safe).
  void counter(std::string name, std::function<double()> value);
  /// Inputs refused since start (the sum of the service's reject counters).
  void rejects(std::function<std::uint64_t()> count);
  /// A problem the service has now (state "degraded", the text first in the detail); "" when
  /// it is over. Thread-safe.
  void set_problem(std::string problem);
  /// The main loop's last iteration (called from that loop; lock-free).
  void loop_tick(double period_ms);
  /// Starts publishing; sends READY=1 to systemd.
  void start();
  /// True once the watchdog asked for a restart (main should exit non-zero).
  bool restart_requested() const { return restart_.load(); }
  /// The sample as it would be published now (tests, --json).
  msg::Health snapshot();

 private:
  struct Expected {
    std::string what;
    std::function<std::size_t()> matched;
    std::string peer;
    double unmatched_since_s = -1.0;  ///< while the peer is discovered
  };
  void run();
  void check_watchdog(double now_s, std::vector<std::string>& unmatched, std::string& detail);

  Participant& participant_;
  HealthOptions options_;
  Writer<msg::Health> writer_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::vector<Expected> expected_;
  std::vector<std::pair<std::string, std::function<double()>>> counters_;
  std::function<std::uint64_t()> rejects_;
  std::atomic<double> loop_ms_{0.0};
  std::atomic<double> loop_max_ms_{0.0};
  std::atomic<std::int64_t> last_tick_ns_{0};
  std::atomic<bool> ticks_reported_{false};
  std::atomic<bool> restart_{false};
  std::int64_t started_ns_ = 0;
  std::uint64_t seq_ = 0;
  std::string state_ = "starting";
  std::string problem_;  ///< guarded by mutex_
  std::thread thread_;
};

/// Registers a Writer or Reader as expected: "<writer|reader> <topic>" matched with `peer`.
/// The endpoint must outlive the reporter.
template <class Endpoint>
void expect_matched(HealthReporter& h, const Endpoint& e, const std::string& what,
                    std::string peer) {
  h.expect(what, [&e] { return e.matched(); }, std::move(peer));
}

}  // namespace iwm::dds
