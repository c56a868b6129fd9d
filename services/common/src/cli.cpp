#include "iwm/common/cli.hpp"

#include <cstdlib>
#include <iostream>

namespace iwm::common {

void add_service_options(CLI::App& app, ServiceOptions& opts, const Schema& schema) {
  app.add_option("--config", opts.config_file,
                 "YAML config file (sections per service; see config/iwm.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("--domain", opts.domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--profile", opts.profile_file,
                 "Fast DDS XML profiles (default: $IWM_DDS_PROFILE, else config/dds/loopback.xml)")
      ->check(CLI::ExistingFile);
  app.add_option("--log-level", opts.log_level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  app.footer(schema.describe());
}

std::optional<Params> load_config_or_report(const Schema& schema, const ServiceOptions& opts) {
  try {
    return schema.load_file(opts.config_file);
  } catch (const ConfigError& e) {
    std::cerr << "configuration rejected: " << e.what() << "\n";
    return std::nullopt;
  }
}

}  // namespace iwm::common
