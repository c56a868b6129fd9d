#include "iwm/dashboard/config.hpp"

#include <cstdlib>

#include "iwm/common/ledger.hpp"

namespace iwm::dashboard {

const common::Schema& dashboard_schema() {
  static const common::Schema schema = [] {
    common::Schema s("dashboard");
    s.add_string("listen", "127.0.0.1:8080",
                 "ADDR:PORT the web UI listens on (beyond loopback: HTTPS, tls_cert and tls_key)")
        .add_string("token_file", "auto",
                    "the operators' token (created with mode 0600 when missing); auto = "
                    "$XDG_STATE_HOME/iwm/dashboard.token, else /tmp/iwm-state-<uid>/dashboard.token")
        .add_string("database", "",
                    "the scheduler's SQLite, opened read-only for the history (\"\": live only)")
        .add_string("tls_cert", "", "PEM certificate for HTTPS")
        .add_string("tls_key", "", "PEM private key for HTTPS")
        .add_bool("insecure_http", false, "allow plain HTTP beyond loopback (a trusted network)")
        .add_double("rate_per_s", 2.0, "1/s", 0.01, 1000.0,
                    "operator actions per client address, sustained (refused tokens count)")
        .add_double("burst", 10.0, "", 1.0, 10000.0, "operator actions per client at once")
        .add_int("max_streams", 32, "", 1, 1000, "open live streams (pages) at most")
        .add_string("chart_js", "/usr/share/javascript/chart.js/chart.min.js",
                    "Chart.js served to the pages (Debian package libjs-chart.js)")
        .add_double("answer_wait_s", 3.0, "s", 0.1, 60.0,
                    "how long an action waits for the scheduler's answer")
        .add_int("chart_points", 1500, "", 100, 100000, "points of a water chart at most")
        .add_bool("sim_truth", false,
                  "simulation: chart the world's truth (iwm/sim/truth) beside the estimates");
    return s;
  }();
  return schema;
}

void parse_listen(const std::string& text, const std::string& key, std::string& host, int& port) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= text.size()) {
    throw common::ConfigError(key, "'" + text + "' is not ADDR:PORT (for example 127.0.0.1:8080)");
  }
  host = text.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  const std::string p = text.substr(colon + 1);
  char* end = nullptr;
  const long v = std::strtol(p.c_str(), &end, 10);
  if (end == p.c_str() || *end != '\0' || v < 0 || v > 65535) {
    throw common::ConfigError(key, "port '" + p + "' is not a number in 0-65535");
  }
  port = static_cast<int>(v);
}

DashboardConfig dashboard_config_from(const common::Params& p) {
  DashboardConfig c;
  parse_listen(p.get_string("listen"), "dashboard.listen", c.server.host, c.server.port);
  c.token_file = p.get_string("token_file");
  // auto: beside the services' other state, as the ledgers resolve it.
  if (c.token_file.empty()) c.token_file = "auto";
  c.token_file = common::resolve_state_path(c.token_file, "dashboard.token");
  c.database = p.get_string("database");
  c.server.tls_cert = p.get_string("tls_cert");
  c.server.tls_key = p.get_string("tls_key");
  c.server.insecure_http = p.get_bool("insecure_http");
  c.server.rate_per_s = p.get_double("rate_per_s");
  c.server.burst = p.get_double("burst");
  c.server.max_streams = static_cast<int>(p.get_int("max_streams"));
  c.server.chart_js = p.get_string("chart_js");
  c.server.answer_wait = std::chrono::milliseconds(
      static_cast<long>(p.get_double("answer_wait_s") * 1000.0));
  c.server.chart_points = static_cast<std::size_t>(p.get_int("chart_points"));
  c.sim_truth = p.get_bool("sim_truth");
  return c;
}

}  // namespace iwm::dashboard
