#pragma once
// The dashboard's config section (`dashboard`) and the command line's overrides of it.

#include <string>

#include "iwm/common/config.hpp"
#include "iwm/dashboard/server.hpp"

namespace iwm::dashboard {

const common::Schema& dashboard_schema();

struct DashboardConfig {
  ServerOptions server;
  std::string token_file;  ///< resolved: never empty
  std::string database;    ///< the scheduler's SQLite ("" : live only)
  bool sim_truth = false;
};

DashboardConfig dashboard_config_from(const common::Params& p);

/// "ADDR:PORT" ("127.0.0.1:8080", "[::1]:8080", "0.0.0.0:8443") into host and port; throws
/// common::ConfigError naming `key` when it is not one.
void parse_listen(const std::string& text, const std::string& key, std::string& host, int& port);

}  // namespace iwm::dashboard
