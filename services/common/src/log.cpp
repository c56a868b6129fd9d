#include "iwm/common/log.hpp"

#include <spdlog/sinks/stdout_sinks.h>

#include <stdexcept>

namespace iwm::common {

void init_logging(const std::string& service, const std::string& level) {
  const auto lvl = spdlog::level::from_str(level);
  // from_str maps anything unknown to "off"; refuse that instead of silently muting the logs.
  if (lvl == spdlog::level::off && level != "off") {
    throw std::invalid_argument("unknown log level '" + level +
                                "' (trace, debug, info, warn, error, off)");
  }
  auto logger = spdlog::stderr_logger_mt(service);
  logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%-5l%$ [%n] %v");
  logger->set_level(lvl);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
}

}  // namespace iwm::common
