// iwm_ugv: the UGV mission service (simulated backend).
#include <iostream>

#include "iwm/common/cli.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/dds/health.hpp"
#include "iwm/ugv/ugv_node.hpp"

int main(int argc, char** argv) {
  CLI::App app{"iwm_ugv: UGV missions (FETCH, RETURN, IRRIGATE) with a simulated backend"};
  iwm::common::ServiceOptions opts;
  iwm::common::add_service_options(app, opts, iwm::ugv::ugv_schema());
  CLI11_PARSE(app, argc, argv);
  try {
    iwm::common::init_logging("ugv", opts.log_level);
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  const auto params = iwm::common::load_config_or_report(iwm::ugv::ugv_schema(), opts);
  if (!params) return 2;
  try {
    const auto up = iwm::ugv::ugv_params_from(*params);
    const auto sp = iwm::ugv::ugv_service_params_from(*params);
    // Section `greenhouse` of the config, else its schema defaults (as iwm_sim does).
    const iwm::common::Greenhouse gh =
        !opts.config_file.empty() && YAML::LoadFile(opts.config_file)["greenhouse"]
            ? iwm::common::load_greenhouse(opts.config_file)
            : iwm::common::greenhouse_from(iwm::common::greenhouse_schema().defaults());
    auto backend = iwm::ugv::make_ugv_backend(gh, up);
    auto core = std::make_unique<iwm::ugv::UgvCore>(gh, up, std::move(backend));
    iwm::common::install_shutdown_handlers();
    iwm::ugv::UgvNode node(std::move(core), {opts.domain, opts.profile_file, sp});
    node.start();
    iwm::common::block_until_shutdown();
    node.stop();
    IWM_LOG_INFO("stopped", "service={}", "ugv");
    if (node.restart_requested()) return iwm::dds::kWatchdogExitCode;
  } catch (const iwm::common::ConfigError& e) {
    std::cerr << "config error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    IWM_LOG_ERROR("fatal", "error={}", e.what());
    return 1;
  }
  return 0;
}
