#pragma once
// Structured logging on spdlog: one line per event, "event key=value key=value", with the
// service name and an ISO-8601 wall-clock stamp. Logs go to stderr so stdout stays clean for
// --json output of command-line tools.

#include <spdlog/spdlog.h>

#include <string>

namespace iwm::common {

/// Sets up the default logger for `service`. level: trace, debug, info, warn, error, off.
/// Throws std::invalid_argument for an unknown level.
void init_logging(const std::string& service, const std::string& level = "info");

}  // namespace iwm::common

// IWM_LOG_INFO("visit_started", "container={} visit={}", id, visit) -> "visit_started container=.. visit=.."
#define IWM_LOG_TRACE(event, ...) spdlog::trace(event " " __VA_ARGS__)
#define IWM_LOG_DEBUG(event, ...) spdlog::debug(event " " __VA_ARGS__)
#define IWM_LOG_INFO(event, ...) spdlog::info(event " " __VA_ARGS__)
#define IWM_LOG_WARN(event, ...) spdlog::warn(event " " __VA_ARGS__)
#define IWM_LOG_ERROR(event, ...) spdlog::error(event " " __VA_ARGS__)
