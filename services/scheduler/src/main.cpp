// iwm_scheduler: the greenhouse brain. Without a subcommand it runs as a DDS service; the
// subcommands read its database for people (status, plan, history).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <utility>
#include <stdexcept>

#include "iwm/common/cli.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/dds/health.hpp"
#include "iwm/scheduler/calibration.hpp"
#include "iwm/common/eto.hpp"
#include "iwm/scheduler/report.hpp"
#include "iwm/scheduler/scheduler_node.hpp"
#include "iwm/scheduler/season.hpp"

using namespace iwm;

namespace {
/// The report and its plot beside it (report.md -> report-water.png).
void write_report(const common::Greenhouse& gh, const common::Params& p, const std::string& db,
                  const std::string& path, const std::vector<scheduler::TruthPoint>& truth) {
  scheduler::Store store(db);
  scheduler::Scheduler s(gh, scheduler::scheduler_params_from(p), store);
  std::string png = path;
  const auto dot = png.rfind('.');
  png = (dot == std::string::npos ? png : png.substr(0, dot)) + "-water.png";
  const bool plotted = scheduler::write_water_plot(s, store, png, truth);
  const auto slash = png.rfind('/');
  std::ofstream out(path);
  out << scheduler::markdown_report(
      s, store, "iwm run report",
      plotted ? (slash == std::string::npos ? png : png.substr(slash + 1)) : "", truth);
  if (!out) throw std::runtime_error("cannot write the report " + path);
}

/// The `eto` subcommand's inputs as given (unset ones stay empty: the daily and the hourly form
/// need different ones).
struct EtoCli {
  bool hourly = false, json = false, asce = false;
  std::optional<double> tmax, tmin, rh_max, rh_min, rs, sunshine, t, rh, hour;
  double wind = 2.0, wind_height = 2.0, altitude = 0.0, period = 1.0, longitude = 0.0,
         utc_offset = 0.0, night_rs_rso = 0.8;
  std::optional<double> latitude;
  std::optional<int> day;
};

nlohmann::json terms_json(const iwm::eto::Terms& t) {
  return {{"pressure_kpa", t.pressure_kpa}, {"gamma_kpa_per_c", t.gamma_kpa_c},
          {"delta_kpa_per_c", t.delta_kpa_c}, {"es_kpa", t.es_kpa},
          {"ea_kpa", t.ea_kpa},             {"vpd_kpa", t.es_kpa - t.ea_kpa},
          {"u2_m_per_s", t.u2_m_s},          {"ra_mj_per_m2", t.ra},
          {"rs_mj_per_m2", t.rs},            {"rso_mj_per_m2", t.rso},
          {"rns_mj_per_m2", t.rns},          {"rnl_mj_per_m2", t.rnl},
          {"rn_mj_per_m2", t.rn},            {"g_mj_per_m2", t.g}};
}

/// FAO-56 Penman-Monteith from the command line (docs/eto.md). Exit 2 naming the input that is
/// missing or out of its physical range.
int run_eto(const EtoCli& c) {
  namespace eto = iwm::eto;
  const auto need = [](const auto& v, const char* name, const char* form) {
    if (!v) throw eto::InputError(name, std::string("is required (the ") + form + " form)");
    return *v;
  };
  try {
    const eto::Site site{c.altitude, need(c.latitude, "latitude", c.hourly ? "hourly" : "daily"),
                         need(c.day, "day-of-year", c.hourly ? "hourly" : "daily")};
    nlohmann::json j;
    if (c.hourly) {
      for (const auto& [v, name] : {std::pair{c.tmax, "tmax"}, {c.tmin, "tmin"},
                                    {c.rh_max, "rh-max"}, {c.rh_min, "rh-min"},
                                    {c.sunshine, "sunshine-hours"}}) {
        if (v) throw eto::InputError(name, "belongs to the daily form, not --hourly");
      }
      eto::HourlyWeather w;
      w.t_c = need(c.t, "t", "hourly");
      w.rh_pct = need(c.rh, "rh", "hourly");
      w.rs_mj_m2 = need(c.rs, "rs", "hourly");
      w.hour = need(c.hour, "hour", "hourly");
      w.wind_m_s = c.wind;
      w.wind_height_m = c.wind_height;
      w.period_h = c.period;
      w.longitude_deg = c.longitude;
      w.utc_offset_h = c.utc_offset;
      w.night_rs_rso = c.night_rs_rso;
      w.asce_standardized = c.asce;
      const auto r = eto::hourly(site, w);
      j = {{"method", c.asce ? "ASCE-EWRI 2005 standardized short reference, hourly"
                             : "FAO-56 Penman-Monteith, hourly (eq. 53)"},
           {"eto_mm_per_hour", r.eto_mm_per_hour},
           {"period_h", w.period_h},
           {"daylight", r.terms.daylight},
           {"terms", terms_json(r.terms)}};
    } else {
      for (const auto& [v, name] : {std::pair{c.t, "t"}, {c.rh, "rh"}, {c.hour, "hour"}}) {
        if (v) throw eto::InputError(name, "belongs to the --hourly form");
      }
      if (c.asce) throw eto::InputError("asce-standardized", "belongs to the --hourly form");
      eto::DailyWeather w;
      w.tmax_c = need(c.tmax, "tmax", "daily");
      w.tmin_c = need(c.tmin, "tmin", "daily");
      w.rh_max_pct = need(c.rh_max, "rh-max", "daily");
      w.rh_min_pct = need(c.rh_min, "rh-min", "daily");
      w.rs_mj_m2 = c.rs;
      w.sunshine_h = c.sunshine;
      w.wind_m_s = c.wind;
      w.wind_height_m = c.wind_height;
      const auto r = eto::daily(site, w);
      auto terms = terms_json(r.terms);
      terms["daylight_h"] = r.terms.daylight_h;
      j = {{"method", "FAO-56 Penman-Monteith, daily (eq. 6)"},
           {"eto_mm_per_day", r.eto_mm_per_day},
           {"terms", terms}};
    }
    if (c.json) {
      std::cout << j.dump() << "\n";
    } else if (c.hourly) {
      std::printf("ETo %.3f mm in the %.2f h period (%s)\n", j["eto_mm_per_hour"].get<double>(),
                  c.period, j["method"].get<std::string>().c_str());
    } else {
      std::printf("ETo %.2f mm/day (%s)\n", j["eto_mm_per_day"].get<double>(),
                  j["method"].get<std::string>().c_str());
    }
    return 0;
  } catch (const iwm::eto::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"iwm_scheduler: decides which containers the UGV brings and when, runs each "
               "visit over DDS, and how much to irrigate"};
  common::ServiceOptions opts;
  const auto schema = scheduler::scheduler_schema();
  common::add_service_options(app, opts, schema);
  scheduler::RunOptions run;
  std::string database;
  app.add_option("--visits", run.max_visits, "Stop after this many visits (0: run until stopped)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--days", run.max_sim_days, "Stop at this simulated day (0: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--report", run.report_path, "Write a Markdown report of the run here");
  app.add_option("--database", database, "SQLite database (overrides scheduler.database)");
  app.add_option("--wait-for-graph", run.wait_for_graph_s, "Seconds to wait for the other services")
      ->check(CLI::PositiveNumber);
  auto* status_cmd = app.add_subcommand("status", "Table of every container from the database");
  auto* plan_cmd = app.add_subcommand("plan", "The visit plan from the database's beliefs");
  double horizon_days = 2.0;
  plan_cmd->add_option("--horizon", horizon_days, "Days to plan")->check(CLI::PositiveNumber);
  auto* history_cmd = app.add_subcommand("history", "Visits, assessments and irrigations of one container");
  std::string container;
  history_cmd->add_option("--container", container, "Container id")->required();
  auto* season_cmd = app.add_subcommand(
      "simulate-season", "The scheduler core on the simulated world, without DDS (one JSON object)");
  scheduler::SeasonOptions season;
  bool json = false;
  auto* containers_opt = season_cmd->add_option("--containers", season.containers,
                                                "Containers (generated, textures in turn)")
                             ->check(CLI::Range(1, 100000));
  season_cmd->add_option("--days", season.days, "Simulated days")->required()->check(CLI::Range(0.01, 3650.0));
  season_cmd->add_option("--seed", season.seed, "Seed of the world and the measurements");
  season_cmd->add_option("--ugvs", season.ugvs, "UGVs carrying containers (default 1)")
      ->check(CLI::Range(1, 64));
  season_cmd->add_option("--workstations", season.workstations,
                         "Workstations, spread along the rows; each container goes to the "
                         "nearest (default 1)")
      ->check(CLI::Range(1, 64));
  season_cmd->add_option("--eto", season.eto_mm_per_day,
                         "Mean reference evapotranspiration, mm/day: the configured-ETo weather "
                         "instead of the greenhouse climate (both the world and the plan)")
      ->check(CLI::Range(0.0, 20.0));
  season_cmd->add_option("--policy", season.policy, "planner, timer or oracle")
      ->check(CLI::IsMember({"planner", "timer", "oracle"}));
  season_cmd
      ->add_option("--geometries", season.shared_geometries,
                   "Planner: 0 perceives each container in its own geometry; N > 0 lets the "
                   "containers share N (the soil's shading, the arm and the probe stay each "
                   "container's own; for seasons of hundreds of pots on one core). Default: 0 "
                   "up to " +
                       std::to_string(scheduler::SeasonOptions::kOwnGeometriesUpTo) +
                       " containers, " +
                       std::to_string(scheduler::SeasonOptions::kAutoSharedGeometries) +
                       " above")
      ->check(CLI::Range(0, 10000));
  season_cmd->add_option("--pairs", season.pairs_csv,
                         "Write every planner visit's assessment beside the world's truth (CSV)");
  auto* config_gh_flag =
      season_cmd->add_flag("--config-greenhouse", season.greenhouse_from_config,
                           "Simulate the config's greenhouse instead of --containers generated ones");
  containers_opt->excludes(config_gh_flag);
  season_cmd->add_option("--save-database", season.database,
                         "Keep the scheduler's database of the season in this new file");
  season_cmd->add_option("--references", season.references_csv,
                         "Write the world's VWC at every visit (CSV for `calibrate --run`)");
  season_cmd->add_flag("--json", json, "Print one JSON object (the only output format)");
  auto* report_cmd = app.add_subcommand(
      "report", "Write the Markdown report (and its -water.png plot) of the database's run");
  std::string report_out, truth_file;
  report_cmd->add_option("--out", report_out, "Report file (the plot goes beside it)")->required();
  report_cmd->add_option("--truth", truth_file,
                         "Simulation only: truth.csv of iwm_graph_eval, drawn beside the belief")
      ->check(CLI::ExistingFile);
  auto* cal_cmd = app.add_subcommand(
      "calibrate",
      "Fit the probe curve and the feel/appearance models from the database's visits against "
      "reference water contents; write the calibration file the probe and scheduler load");
  std::string references, cal_out;
  std::vector<std::string> cal_runs;
  scheduler::CalibrationOptions cal_opts;
  cal_cmd->add_option("--references", references,
                      "CSV container_id,time_s,vwc: reference samples of the --database's visits "
                      "(gravimetric, or the simulated world's truth from iwm_graph_eval)")
      ->check(CLI::ExistingFile);
  cal_cmd->add_option("--run", cal_runs,
                      "DATABASE,REFERENCES of another run to pool (repeatable; same greenhouse "
                      "layout, its containers kept apart)");
  cal_cmd->add_option("--out", cal_out, "Calibration YAML to write (default: print it)");
  cal_cmd->add_option("--max-gap", cal_opts.max_gap_s,
                      "Seconds a reference may lie from its visit's assessment")
      ->check(CLI::PositiveNumber);
  cal_cmd->add_option("--min-points", cal_opts.min_points,
                      "Fewer visits of a texture and modality keep the current model")
      ->check(CLI::Range(3, 100000));
  auto* eto_cmd = app.add_subcommand(
      "eto", "Reference evapotranspiration ETo, FAO-56 Penman-Monteith, daily or --hourly");
  EtoCli eto_cli;
  eto_cmd->add_flag("--hourly", eto_cli.hourly,
                    "The hourly form (eq. 53): --t --rh --rs (MJ/m2 per period) --hour instead "
                    "of the daily inputs");
  eto_cmd->add_option("--tmax", eto_cli.tmax, "Daily maximum air temperature, degC");
  eto_cmd->add_option("--tmin", eto_cli.tmin, "Daily minimum air temperature, degC");
  eto_cmd->add_option("--rh-max", eto_cli.rh_max, "Daily maximum relative humidity, %");
  eto_cmd->add_option("--rh-min", eto_cli.rh_min, "Daily minimum relative humidity, %");
  eto_cmd->add_option("--rs", eto_cli.rs,
                      "Solar radiation, MJ/m2/day (hourly: MJ/m2 in the period)");
  eto_cmd->add_option("--sunshine-hours", eto_cli.sunshine,
                      "Actual sunshine duration n, h (daily, instead of --rs)");
  eto_cmd->add_option("--wind", eto_cli.wind, "Mean wind speed, m/s (default 2)");
  eto_cmd->add_option("--wind-height", eto_cli.wind_height,
                      "Height of the wind measurement, m (default 2; eq. 47 converts)");
  eto_cmd->add_option("--altitude", eto_cli.altitude, "Altitude above sea level, m");
  eto_cmd->add_option("--latitude", eto_cli.latitude, "Latitude, degrees (north positive)");
  eto_cmd->add_option("--day-of-year", eto_cli.day, "Day of the year, 1-366");
  eto_cmd->add_option("--t", eto_cli.t, "Hourly: mean air temperature of the period, degC");
  eto_cmd->add_option("--rh", eto_cli.rh, "Hourly: mean relative humidity of the period, %");
  eto_cmd->add_option("--hour", eto_cli.hour,
                      "Hourly: standard clock time at the period's midpoint, h (14.5 for 14-15 h)");
  eto_cmd->add_option("--period", eto_cli.period, "Hourly: length of the period, h (default 1)");
  eto_cmd->add_option("--longitude", eto_cli.longitude, "Hourly: longitude, degrees east");
  eto_cmd->add_option("--utc-offset", eto_cli.utc_offset,
                      "Hourly: the standard clock's offset from UTC, h");
  eto_cmd->add_option("--night-rs-rso", eto_cli.night_rs_rso,
                      "Hourly: Rs/Rso used with the sun below the horizon (default 0.8)");
  eto_cmd->add_flag("--asce-standardized", eto_cli.asce,
                    "Hourly: the ASCE-EWRI 2005 standardized form (C_d 0.24 by day, 0.96 at "
                    "night) instead of FAO-56 eq. 53 (0.34)");
  eto_cmd->add_flag("--json", eto_cli.json, "Print one JSON object");
  CLI11_PARSE(app, argc, argv);
  // Needs no configuration or database: a weather calculation.
  if (*eto_cmd) return run_eto(eto_cli);

  try {
    common::init_logging("scheduler", opts.log_level);
    auto params = common::load_config_or_report(schema, opts);
    if (!params) return 2;
    const auto gh = common::load_greenhouse(opts.config_file);
    const std::string db = database.empty() ? params->get_string("database") : database;

    if (*season_cmd) {
      if (containers_opt->count() == 0 && !season.greenhouse_from_config) {
        std::cerr << "simulate-season: --containers N or --config-greenhouse is required\n";
        return 2;
      }
      if (!season.database.empty() && std::filesystem::exists(season.database)) {
        std::cerr << "simulate-season: --save-database " << season.database
                  << " exists (a season writes a new database)\n";
        return 2;
      }
      // The sensors, the world and the scheduler from one file: --config, else the shipped one.
      season.config_file =
          opts.config_file.empty() ? common::config_dir() + "/iwm.yaml" : opts.config_file;
      const auto season_params = schema.load_file(season.config_file);
      const auto wall0 = std::chrono::steady_clock::now();
      const auto r =
          scheduler::simulate_season(season, scheduler::scheduler_params_from(season_params));
      const double wall_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      if (!season.shared_geometries && r.sensing.geometries > 0) {  // the default chose it
        std::cerr << "simulate-season: " << r.containers << " containers: the sensing shared "
                  << r.sensing.geometries
                  << " perceived geometries among them (--geometries 0: one each)\n";
      }
      nlohmann::json j{{"policy", r.policy},         {"containers", r.containers},
                       {"days", season.days},         {"seed", season.seed},
                       {"eto_mm_per_day", r.eto_mm_per_day},
                       {"climate", r.climate},
                       {"water_l", r.water_l},        {"stress_days", r.stress_days},
                       {"drainage_l", r.drainage_l},  {"ugv_km", r.ugv_km},
                       {"visits", r.visits},          {"irrigations", r.irrigations},
                       {"assessment_rmse_pct", r.assessment_rmse_pct},
                       {"min_available_water_pct", r.min_available_water_pct},
                       {"ugvs", r.ugvs},              {"workstations", r.workstations},
                       {"wall_s", wall_s}};
      // Containers the fleet could not reach in time (planner: its belief's mean reaching RAW;
      // oracle: the truth), one per episode; empty when capacity sufficed.
      j["at_risk"] = nlohmann::json::array();
      for (const auto& a : r.at_risk) {
        j["at_risk"].push_back({{"container_id", a.container_id},
                                {"flagged_day", a.flagged_s / 86400.0},
                                {"reaches_raw_day", a.reaches_raw_s / 86400.0},
                                {"earliest_visit_day", a.earliest_visit_s / 86400.0}});
      }
      if (season.policy == "planner") {
        const auto& st = r.sensing;
        j["sensing"] = {{"visits", st.visits},     {"renders", st.renders},
                        {"pad_changes", st.pad_changes}, {"render_s", st.render_s},
                        {"colour_s", st.colour_s}, {"arm_s", st.arm_s},
                        {"probe_s", st.probe_s}, {"geometries", st.geometries}};
        j["truth"] = truth_score::to_json(r.truth);
        j["process_noise_mm2_per_day"] = r.process_noise_mm2_per_day;
      }
      std::cout << j.dump() << "\n";
      return 0;
    }
    if (*report_cmd) {
      write_report(gh, *params, db, report_out,
                   truth_file.empty() ? std::vector<scheduler::TruthPoint>{}
                                      : scheduler::read_truth_csv(truth_file));
      std::cout << "report: " << report_out << "\n";
      return 0;
    }
    if (*cal_cmd) {
      std::vector<scheduler::CalibrationRun> runs;
      if (!references.empty()) runs.push_back({db, references});
      for (const auto& r : cal_runs) {
        const auto comma = r.find(',');
        if (comma == std::string::npos || comma == 0 || comma + 1 == r.size()) {
          std::cerr << "error: --run expects DATABASE,REFERENCES, got '" << r << "'\n";
          return 2;
        }
        runs.push_back({r.substr(0, comma), r.substr(comma + 1)});
      }
      if (runs.empty()) {
        std::cerr << "error: calibrate needs --references (for --database) or --run DB,CSV\n";
        return 2;
      }
      return scheduler::run_calibrate(opts.config_file, runs, gh, *params, cal_out, cal_opts);
    }
    if (*status_cmd || *plan_cmd || *history_cmd) {
      scheduler::Store store(db);
      scheduler::Scheduler s(gh, scheduler::scheduler_params_from(*params), store);
      double now = 0;
      for (const auto& r : store.containers()) now = std::max(now, r.water.time_s);
      s.advance(now);
      if (*status_cmd) std::cout << scheduler::status_table(s);
      if (*plan_cmd) std::cout << scheduler::plan_table(s, now, horizon_days * 86400.0);
      if (*history_cmd) {
        if (gh.find(container) == nullptr) {
          std::cerr << "unknown container '" << container << "'\n";
          return 2;
        }
        std::cout << scheduler::history_table(store, container);
      }
      return 0;
    }

    common::install_shutdown_handlers();
    common::Params p = *params;
    p.set_string("database", db);
    scheduler::SchedulerNode node(opts, p, gh);
    const auto summary = node.run(run);
    if (!run.report_path.empty()) write_report(gh, p, db, run.report_path, {});
    std::printf("summary: %d visit(s), %d completed, %d failed, %.3f l irrigated%s%s\n",
                summary.visits, summary.completed, summary.failed, summary.water_l,
                summary.first_failure.empty() ? "" : "; first failure: ",
                summary.first_failure.c_str());
    if (node.restart_requested()) return iwm::dds::kWatchdogExitCode;
    if (run.max_visits > 0 && summary.completed < run.max_visits) return 1;
    return 0;
  } catch (const common::ConfigError& e) {
    std::cerr << "configuration rejected: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "iwm_scheduler: " << e.what() << "\n";
    return 1;
  }
}
