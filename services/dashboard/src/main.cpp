// iwm_dashboard: the grower's live web view of the greenhouse over DDS, with operators'
// actions sent to the scheduler.
#include <malloc.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <thread>
#include <iostream>
#include <memory>

#include <yaml-cpp/yaml.h>

#include "iwm/common/cli.hpp"
#include "iwm/common/greenhouse.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/dashboard/config.hpp"
#include "iwm/dashboard/dashboard_node.hpp"
#include "iwm/dds/health.hpp"

int main(int argc, char** argv) {
  using namespace iwm;
  CLI::App app{
      "iwm_dashboard: the greenhouse live in a web browser (containers, water history, plan, "
      "health, water used) and operators' actions (visit, irrigate, pause, skip) sent to the "
      "scheduler over DDS"};
  common::ServiceOptions opts;
  common::add_service_options(app, opts, dashboard::dashboard_schema());
  std::string listen, database, token_file, tls_cert, tls_key;
  bool sim_truth = false, insecure_http = false, create_token = false;
  app.add_option("--listen", listen, "ADDR:PORT to serve on (default dashboard.listen, 127.0.0.1:8080)");
  app.add_option("--database", database,
                 "the scheduler's SQLite, read-only, for the history (default: live only; the "
                 "file must be on this host)");
  app.add_option("--token-file", token_file,
                 "the operators' token (created with mode 0600 when missing)");
  app.add_option("--tls-cert", tls_cert, "PEM certificate: serve HTTPS")->check(CLI::ExistingFile);
  app.add_option("--tls-key", tls_key, "PEM private key: serve HTTPS")->check(CLI::ExistingFile);
  app.add_flag("--insecure-http", insecure_http, "allow plain HTTP beyond loopback");
  app.add_flag("--sim-truth", sim_truth,
               "simulation: chart the world's truth (iwm/sim/truth) beside the estimates");
  app.add_flag("--create-token", create_token,
               "create the token file when missing, print its path and exit (installers)");
  std::string export_dir;
  auto* export_cmd = app.add_subcommand(
      "export", "write the pages as a static HTML report of the record (--database) and exit");
  export_cmd->add_option("--out", export_dir, "directory for report.html and static/")->required();
  CLI11_PARSE(app, argc, argv);
  // Each HTTP thread would get a malloc arena of its own and keep what a 1,000-container
  // overview's documents freed (measured: 136 MB resident after 50 parallel overviews, from
  // 47 MB): two arenas keep the dashboard within its 100 MB (docs/BENCHMARKS.md).
  mallopt(M_ARENA_MAX, 2);
  try {
    common::init_logging("dashboard", opts.log_level);
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  const auto params = common::load_config_or_report(dashboard::dashboard_schema(), opts);
  if (!params) return 2;
  try {
    auto cfg = dashboard::dashboard_config_from(*params);
    if (!listen.empty()) {
      dashboard::parse_listen(listen, "--listen", cfg.server.host, cfg.server.port);
    }
    if (!database.empty()) cfg.database = database;
    if (!token_file.empty()) cfg.token_file = token_file;
    if (!tls_cert.empty()) cfg.server.tls_cert = tls_cert;
    if (!tls_key.empty()) cfg.server.tls_key = tls_key;
    cfg.server.insecure_http = cfg.server.insecure_http || insecure_http;
    cfg.sim_truth = cfg.sim_truth || sim_truth;

    if (!export_cmd->parsed()) {  // a report takes no actions: no token
      const auto dir = std::filesystem::path(cfg.token_file).parent_path();
      if (!dir.empty()) std::filesystem::create_directories(dir);
      cfg.server.token = dashboard::load_or_create_token(cfg.token_file);
      if (create_token) {
        std::cout << cfg.token_file << "\n";
        return 0;
      }
    }
    // The containers of the greenhouse's config (section `greenhouse`), shown before the
    // scheduler's first status arrives.
    dashboard::KnownContainers known;
    if (!opts.config_file.empty() && YAML::LoadFile(opts.config_file)["greenhouse"]) {
      for (const auto& c : common::load_greenhouse(opts.config_file).containers) {
        dashboard::ContainerLive k;
        k.id = c.id;
        k.slot = c.slot;
        k.texture = common::texture_name(c.texture);
        k.location = "slot";
        k.taw_mm = c.taw_mm();
        k.raw_mm = c.raw_mm();
        k.stamp_s = -1e18;
        known.push_back(k);
      }
    }
    std::unique_ptr<dashboard::HistoryDb> history;
    if (!cfg.database.empty()) history = std::make_unique<dashboard::HistoryDb>(cfg.database);
    if (export_cmd->parsed()) {
      if (!history) {
        std::cerr << "iwm_dashboard export: --database FILE is required\n";
        return 2;
      }
      // No DDS: the record only; actions are refused by the page itself.
      struct NoActions : dashboard::ActionSink {
        dashboard::ActionResult send(const dashboard::OperatorAction&,
                                     std::chrono::milliseconds) override {
          return {"", "rejected", "a report takes no actions", true};
        }
      } none;
      dashboard::LiveState live;
      dashboard::DashboardServer documents(cfg.server, live, history.get(), none, known);
      std::vector<std::string> ids;
      for (const auto& c : history->containers()) ids.push_back(c.id);
      std::cout << dashboard::export_static(documents, ids, cfg.server.chart_js, export_dir)
                << "\n";
      return 0;
    }

    common::install_shutdown_handlers();
    dashboard::LiveState live;
    dashboard::DashboardNode node({opts.domain, opts.profile_file, cfg.sim_truth}, live);
    dashboard::DashboardServer server(cfg.server, live, history.get(), node, known);
    server.start();
    std::cout << "iwm_dashboard: serving " << server.url() << " (domain " << opts.domain
              << "; history: " << (history ? cfg.database : std::string("live only"))
              << "; operator token in " << cfg.token_file << ")" << std::endl;
    IWM_LOG_INFO("serving", "url={} domain={} database=\"{}\" token_file={}", server.url(),
                 opts.domain, cfg.database, cfg.token_file);
    // What a burst of requests freed goes back to the system within seconds (malloc keeps
    // it otherwise): the resident memory follows the load, not its peak.
    std::atomic<bool> trimming{true};
    std::thread trimmer([&trimming] {
      while (trimming) {
        for (int i = 0; i < 50 && trimming; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
        malloc_trim(0);
      }
    });
    common::block_until_shutdown();
    trimming = false;
    trimmer.join();
    server.stop();
    IWM_LOG_INFO("stopped", "service={}", "dashboard");
    if (node.restart_requested()) return iwm::dds::kWatchdogExitCode;
  } catch (const common::ConfigError& e) {
    std::cerr << "config error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "iwm_dashboard: " << e.what() << "\n";
    IWM_LOG_ERROR("fatal", "error={}", e.what());
    return 1;
  }
  return 0;
}
