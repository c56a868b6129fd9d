#pragma once
// The dashboard's web server (cpp-httplib): the pages, the JSON API the pages and scripts
// read, the live stream of changes (server-sent events, GET /api/events) and operators'
// actions (POST, Bearer token, rate-limited), which go to the scheduler through an ActionSink
// (the adapter's: iwm/operator/command over DDS). Pure: no DDS.

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "iwm/dashboard/history.hpp"
#include "iwm/dashboard/state.hpp"

namespace httplib {
class Server;
}

namespace iwm::dashboard {

/// An operator's action as the API takes it.
struct OperatorAction {
  std::string action;        ///< visit, irrigate, pause, resume, skip, pause_schedule, resume_schedule
  std::string container_id;  ///< "" for the schedule's
  double volume_ml = 0;
  double hours = 0;
  std::string source;  ///< who asked (client address)
};

/// What became of it: the scheduler's answer (status accepted, executed, rejected,
/// duplicate) or, when none came within the wait, status "sent" and answered false.
struct ActionResult {
  std::string command_id;
  std::string status;
  std::string reason;
  bool answered = false;
};

/// Where actions go (the DDS adapter publishes them to the scheduler and waits for its
/// answer; tests record them).
class ActionSink {
 public:
  virtual ~ActionSink() = default;
  virtual ActionResult send(const OperatorAction& a, std::chrono::milliseconds wait) = 0;
};

struct ServerOptions {
  std::string host = "127.0.0.1";
  int port = 8080;                ///< 0: any free port (port() says which)
  std::string token;              ///< the operators' token (required for every action)
  std::string tls_cert, tls_key;  ///< PEM files: HTTPS (required beyond loopback)
  bool insecure_http = false;     ///< allow plain HTTP beyond loopback (a trusted network only)
  /// Actions per client address: a bucket of `burst` refilled at `rate_per_s`; refused
  /// attempts (a wrong token) count too.
  double rate_per_s = 2.0;
  double burst = 10.0;
  int max_streams = 32;  ///< open live streams at most (each holds a server thread)
  std::string chart_js = "/usr/share/javascript/chart.js/chart.min.js";  ///< libjs-chart.js
  std::chrono::milliseconds answer_wait{3000};  ///< how long an action waits for the scheduler
  std::size_t chart_points = 1500;              ///< the water chart's points at most
};

/// The containers the dashboard knows of before the graph speaks: the greenhouse's config
/// and the database's registry (the live status replaces them as it comes).
using KnownContainers = std::vector<ContainerLive>;

class DashboardServer {
 public:
  /// `history` may be null (live only: the charts show what arrived since start).
  DashboardServer(ServerOptions o, LiveState& live, const HistoryDb* history, ActionSink& sink,
                  KnownContainers known);
  ~DashboardServer();
  DashboardServer(const DashboardServer&) = delete;
  DashboardServer& operator=(const DashboardServer&) = delete;

  /// Binds and serves in a thread of its own. Throws std::runtime_error with the reason
  /// (address in use, TLS files unreadable, beyond loopback without TLS, Chart.js missing).
  void start();
  void stop();
  int port() const { return port_; }
  std::string url() const;

  // The API's documents, as the routes serve them (public for tests).
  nlohmann::json overview() const;
  /// null when the container is unknown.
  nlohmann::json container(const std::string& id) const;
  /// Several, by id (the static report): the registry read once.
  nlohmann::json containers(const std::vector<std::string>& ids) const;
  nlohmann::json plan() const;
  nlohmann::json health() const;
  nlohmann::json water() const;

  /// Whether `host` is a loopback address (127.0.0.0/8, ::1, localhost).
  static bool loopback(const std::string& host);

 private:
  struct Bucket {
    double tokens = 0;
    std::chrono::steady_clock::time_point last;
  };
  bool take_token(const std::string& client);  // rate limit
  bool known(const std::string& id) const;
  std::map<std::string, ContainerLive> merged() const;
  nlohmann::json container_of(const std::string& id,
                              const std::map<std::string, ContainerLive>& all) const;
  void routes();

  ServerOptions o_;
  LiveState& live_;
  const HistoryDb* history_;
  ActionSink& sink_;
  KnownContainers known_;
  std::string chart_js_;
  std::unique_ptr<httplib::Server> server_;
  std::thread thread_;
  int port_ = 0;
  std::atomic<int> streams_{0};
  // The overview's text, reused for a second while nothing live changed (a greenhouse of
  // 1,000 containers open in many tabs builds it once).
  std::string overview_text();
  std::mutex overview_mutex_;
  std::string overview_cache_;
  std::uint64_t overview_seq_ = ~0ull;
  std::chrono::steady_clock::time_point overview_at_;
  std::mutex bucket_mutex_;
  std::map<std::string, Bucket> buckets_;
};

/// Writes the dashboard's pages as a static snapshot of the record into `dir` (report.html,
/// static/: the same pages and charts, their data in static/data.js instead of the API, no
/// live stream and no actions): the run report's HTML beside its Markdown. Returns the
/// report's path; throws std::runtime_error when a file cannot be written or Chart.js is
/// missing.
std::string export_static(const DashboardServer& documents, const std::vector<std::string>& ids,
                          const std::string& chart_js, const std::string& dir);

/// The token in `file`, or a new one (32 random bytes, hex) written there with mode 0600 when
/// the file does not exist. Throws std::runtime_error when the file is readable by others or
/// holds no token.
std::string load_or_create_token(const std::string& file);

/// Constant-time comparison (no early exit on the first differing byte).
bool same_secret(const std::string& a, const std::string& b);

}  // namespace iwm::dashboard
