#pragma once
// The command line every service shares: --help, --config FILE, --domain N, --profile FILE,
// --log-level L. --help also prints the service's configuration schema.

#include <CLI/CLI.hpp>

#include <optional>
#include <string>

#include "iwm/common/config.hpp"

namespace iwm::common {

struct ServiceOptions {
  std::string config_file;   ///< empty: defaults only
  int domain = 0;
  std::string profile_file;  ///< Fast DDS XML profiles; empty: IWM_DDS_PROFILE or the default
  std::string log_level = "info";
};

/// Adds the shared options to `app` (for services that add subcommands of their own) and puts
/// the schema description into the help footer.
void add_service_options(CLI::App& app, ServiceOptions& opts, const Schema& schema);

/// Loads the configuration named by opts (or the defaults), printing a clear error and
/// returning nullopt when it is rejected.
std::optional<Params> load_config_or_report(const Schema& schema, const ServiceOptions& opts);

// config_dir() (the shipped config/ directory) is declared in config.hpp.

}  // namespace iwm::common
