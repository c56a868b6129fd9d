// iwm_graph_eval: an outside DDS subscriber that scores the running graph against the world's
// truth. It records every SoilAssessment the scheduler publishes and the simulated world's
// SimTruth of each container, pairs each assessment with the container's available water at
// the assessment's time, and when it stops (SIGTERM/SIGINT or --timeout) writes:
//   pairs.csv        one row per assessment: truth, fused and per-modality estimates, errors
//   references.csv   container_id,time_s,vwc: the world's water content at each assessment, the
//                    reference samples `iwm_scheduler calibrate --references` takes
//   truth.csv        container_id,time_s,available_water_pct,vwc,kc,leaf_area_m2: every
//                    SimTruth received (the truth `iwm_scheduler report --truth` draws beside
//                    the belief; the world's Kc and leaf area score the scheduler's Kc)
//   summary.json     the scores (keys in docs/graph-eval.md), summary.md the same as a table
//   error-by-visit.png  fused error against each container's visit number
// It only listens: the graph does not know it is there.
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>

#include "CLI/CLI.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/plot.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/dds/convert.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/topics.hpp"
#include "iwm/scheduler/truth_score.hpp"

namespace {

namespace t = iwm::dds::topics;
namespace ge = iwm::truth_score;

struct Record {
  std::mutex mutex;
  std::vector<ge::Published> published;
  std::map<std::string, ge::TruthSeries> truths;
  std::map<std::string, std::string> textures;
};

double sim_seconds(const iwm::msg::Time& t) {
  return static_cast<double>(t.sec()) + 1e-9 * static_cast<double>(t.nanosec());
}

nlohmann::json to_json(const ge::Score& s, const std::string& label) {
  nlohmann::json j = ge::to_json(s);
  j["label"] = label;
  return j;
}

std::string markdown(const ge::Score& s, const std::string& label) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(2);
  o << "### Graph against the world's truth" << (label.empty() ? "" : ": " + label) << "\n\n";
  o << s.paired << " of " << s.published << " published assessments paired with the truth.\n\n";
  o << "| estimate | visits | RMSE pp | bias pp | within 2 sigma |\n|---|---|---|---|---|\n";
  auto row = [&](const std::string& name, const ge::ModalityScore& m) {
    o << "| " << name << " | " << m.n << " | " << m.rmse_pct << " | " << m.bias_pct << " | "
      << 100.0 * m.within_2sigma << " % |\n";
  };
  row("fused (published)", s.fused);
  for (const auto& [k, v] : s.modality) row(k, v);
  row("fused, visit 3 on", s.fused_from_third);
  for (const auto& [k, v] : s.by_texture) row("fused, " + k, v);
  o << "\nBand right: " << 100.0 * s.band_right << " %. Wrong band at confidence >= 0.7: "
    << s.wrong_band_confident << ". Worst |error|: " << s.max_abs_error_pct
    << " pp. Best single modality: " << (s.best_single.empty() ? "none" : s.best_single) << " ("
    << s.best_single_rmse_pct << " pp).\n";
  return o.str();
}

void write_outputs(const std::string& dir, const std::vector<ge::Pair>& pairs, const ge::Score& s,
                   const std::string& label, const std::map<std::string, ge::TruthSeries>& truths) {
  std::filesystem::create_directories(dir);
  {
    std::ofstream tr(dir + "/truth.csv");
    tr << "container_id,time_s,available_water_pct,vwc,kc,leaf_area_m2\n" << std::setprecision(8);
    for (const auto& [id, series] : truths) {
      for (const auto& x : series.samples()) {
        tr << id << "," << x.t_s << "," << x.aw_pct << "," << x.vwc << "," << x.kc << ","
           << x.leaf_area_m2 << "\n";
      }
    }
  }
  std::ofstream csv(dir + "/pairs.csv");
  csv << "container_id,texture,visit_id,visit_number,time_s,truth_pct,truth_vwc,fused_pct,"
         "sigma_pct,confidence,band,truth_band,error_pct";
  const char* mods[] = {"probe", "feel", "appearance", "prior"};
  for (const char* m : mods) csv << "," << m << "_valid," << m << "_pct," << m << "_sigma_pct";
  csv << "\n" << std::setprecision(6);
  std::ofstream ref(dir + "/references.csv");
  ref << "container_id,time_s,vwc\n" << std::setprecision(8);
  for (const auto& p : pairs) {
    csv << p.a.container_id << "," << p.a.texture << "," << p.a.visit_id << "," << p.visit_number
        << "," << p.a.t_s << "," << p.truth.aw_pct << "," << p.truth.vwc << "," << p.a.aw_pct << ","
        << p.a.sigma_pct << "," << p.a.confidence << "," << p.a.band << ","
        << ge::band_of(p.truth.aw_pct) << "," << p.a.aw_pct - p.truth.aw_pct;
    for (const char* m : mods) {
      auto it = p.a.modalities.find(m);
      if (it == p.a.modalities.end()) {
        csv << ",0,,";
      } else {
        csv << "," << (it->second.valid ? 1 : 0) << "," << it->second.aw_pct << ","
            << it->second.sigma_pct;
      }
    }
    csv << "\n";
    ref << p.a.container_id << "," << p.a.t_s << "," << p.truth.vwc << "\n";
  }
  std::ofstream(dir + "/summary.json") << to_json(s, label).dump(2) << "\n";
  std::ofstream(dir + "/summary.md") << markdown(s, label);
  // Error against the visit number, one series per texture plus the RMSE per visit number.
  iwm::plot::Panel panel{"published available water less the world's truth, by visit",
                         "visit number of the container", "error, pp", {}};
  const std::map<std::string, cv::Scalar> colour{{"coarse", {40, 160, 230}},
                                                 {"moderately_coarse", {60, 180, 60}},
                                                 {"medium", {200, 120, 40}},
                                                 {"fine", {60, 60, 200}}};
  std::map<std::string, iwm::plot::Series> points;
  for (const auto& p : pairs) {
    auto& ser = points[p.a.texture];
    ser.x.push_back(p.visit_number);
    ser.y.push_back(p.a.aw_pct - p.truth.aw_pct);
  }
  for (auto& [tex, ser] : points) {
    ser.markers = true;  // the errors of different containers are not a line
    ser.label = tex == "moderately_coarse" ? "moderately coarse" : tex;
    auto c = colour.find(tex);
    if (c != colour.end()) ser.color = c->second;
    panel.series.push_back(ser);
  }
  if (!s.rmse_by_visit_number.empty()) {
    iwm::plot::Series zero{{1.0, static_cast<double>(s.rmse_by_visit_number.size())}, {0.0, 0.0},
                           {170, 170, 170}, 1, true, false, ""};
    panel.series.push_back(zero);
  }
  iwm::plot::Series rmse;
  for (std::size_t i = 0; i < s.rmse_by_visit_number.size(); ++i) {
    rmse.x.push_back(static_cast<double>(i + 1));
    rmse.y.push_back(s.rmse_by_visit_number[i]);
  }
  rmse.color = cv::Scalar(20, 20, 20);
  rmse.label = "RMSE of the visit number";
  panel.series.push_back(rmse);
  iwm::plot::write_png(dir + "/error-by-visit.png", {panel}, 720, 420);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "iwm_graph_eval: pairs every SoilAssessment the running graph publishes with the simulated "
      "world's truth at that moment and scores it (RMSE, bands, 2-sigma share)"};
  int domain = 0;
  std::string profile, out = "graph-eval", label;
  double timeout_s = 0.0;
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--profile", profile, "Fast DDS XML profiles")->check(CLI::ExistingFile);
  app.add_option("--out", out, "output directory (pairs.csv, references.csv, summary.json/.md)");
  app.add_option("--label", label, "what this run is (seed, world), written into the summary");
  app.add_option("--timeout", timeout_s, "stop after this many wall seconds (0: on SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  iwm::common::init_logging("graph_eval", "info");
  iwm::common::install_shutdown_handlers();

  Record rec;
  {
    iwm::dds::ParticipantOptions po;
    po.domain = domain;
    po.name = "iwm_graph_eval";
    po.profile_file = profile;
    iwm::dds::Participant p(po);
    iwm::dds::Reader<iwm::msg::SimTruth> truths(p, t::kSimTruth, [&](const iwm::msg::SimTruth& m) {
      std::lock_guard<std::mutex> lock(rec.mutex);
      rec.truths[m.container_id()].add(
          {sim_seconds(m.header().stamp()), m.available_water_pct(), m.vwc(),
           m.crop_coefficient(), m.leaf_area_m2()});
      rec.textures[m.container_id()] = m.texture();
    });
    iwm::dds::Reader<iwm::msg::SoilAssessment> assessments(
        p, t::kSoilAssessment, [&](const iwm::msg::SoilAssessment& a) {
          ge::Published x;
          x.container_id = a.container_id();
          x.visit_id = a.visit_id();
          x.t_s = sim_seconds(a.header().stamp());
          x.aw_pct = a.available_water_pct();
          x.sigma_pct = a.sigma_pct();
          x.confidence = a.confidence();
          x.band = a.band();
          for (const auto& m : a.modalities()) {
            x.modalities[m.modality()] = {m.valid(), m.available_water_pct(), m.sigma_pct()};
          }
          std::lock_guard<std::mutex> lock(rec.mutex);
          IWM_LOG_INFO("assessment", "container={} visit={} published_pct={:.1f} sigma_pct={:.1f}",
                       x.container_id, x.visit_id, x.aw_pct, x.sigma_pct);
          rec.published.push_back(std::move(x));
        });
    IWM_LOG_INFO("ready", "service=graph_eval domain={} out={}", domain, out);
    const auto start = std::chrono::steady_clock::now();
    while (!iwm::common::wait_for_shutdown(std::chrono::milliseconds(200))) {
      if (timeout_s > 0.0 &&
          std::chrono::steady_clock::now() - start > std::chrono::duration<double>(timeout_s)) {
        break;
      }
    }
  }
  std::lock_guard<std::mutex> lock(rec.mutex);
  for (auto& x : rec.published) x.texture = rec.textures[x.container_id];
  const auto pairs = ge::pair_all(rec.published, rec.truths);
  const ge::Score s = ge::score(pairs, static_cast<int>(rec.published.size()));
  write_outputs(out, pairs, s, label, rec.truths);
  std::cout << markdown(s, label);
  IWM_LOG_INFO("done", "published={} paired={} fused_rmse_pct={:.2f} out={}", s.published,
               s.paired, s.fused.rmse_pct, out);
  return 0;
}
