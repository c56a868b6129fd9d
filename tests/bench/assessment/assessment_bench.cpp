// Evaluation of the feel-and-appearance assessment on visits of the simulated world
// (world_visits.hpp): RMSE of available water per modality alone and fused, NRCS band
// confusion, degradation with pad corrosion drift, temperature error, the white patch and
// missing modalities. `--fit` instead calibrates the inverse models on the given seed and
// prints the YAML (the shipped defaults come from `--fit --seed 1 --fit-seeds 20`; evaluation on
// seed 2026). Prints a Markdown report (stdout or --md FILE) and a PNG scatter (--png FILE).

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "iwm/probe/assessment.hpp"
#include "iwm/probe/history.hpp"
#include "world_visits.hpp"

namespace {

using namespace iwm::probe;

/// The shipped coefficients came from `--fit --seed 1 --fit-seeds 20` (config/sections/probe.yaml).
constexpr std::uint32_t kFitSeedsLast = 20;
using eval::WorldVisit;

struct Stats {
  double rmse = 0.0;
  double bias = 0.0;
  double band_acc = 0.0;
  double confidence = 0.0;
  double sigma = 0.0;  // mean reported 1-sigma
  double z2 = 0.0;     // mean squared normalised error (1 when the sigma is right)
  int n = 0;
};

struct Run {
  Stats fused;
  std::array<Stats, 4> single;                    // probe, feel, appearance, prior
  std::array<std::array<int, 4>, 4> confusion{};  // [true band][estimated band]
  std::array<Stats, 4> fused_by_texture;
  Stats near_edge;  // truth within 5 pp of a band edge
  Stats late;       // visits from day 14 on (a container's history has >= 14 visits)
  std::vector<std::pair<double, double>> scatter;  // true, estimated (fused)
  std::vector<int> scatter_texture;
  std::vector<double> confidence;  // per visit (fused)
  double probe_flagged = 0.0;
  // History runs: RMS over containers of the drawn persistent offsets and of (learned - drawn)
  // at the end of the season, [feel, appearance], pp.
  std::array<double, 2> offset_rms_true{};
  std::array<double, 2> offset_rms_error{};
};

int band_of(const Assessment& a) {
  for (int i = 0; i < 4; ++i) {
    if (a.band == nrcs_band(12.5 + 25.0 * i)) return i;
  }
  return 0;
}

void add(Stats& s, const Assessment& a, double truth) {
  const double e = a.available_water_pct - truth;
  s.sigma += a.sigma_pct;
  s.rmse += e * e;
  s.bias += e;
  s.z2 += e * e / std::max(1e-6, a.sigma_pct * a.sigma_pct);
  s.band_acc += band_of(a) == nrcs_band_index(truth) ? 1.0 : 0.0;
  s.confidence += a.confidence;
  ++s.n;
}

void finish(Stats& s) {
  if (s.n == 0) return;
  s.rmse = std::sqrt(s.rmse / s.n);
  s.bias /= s.n;
  s.band_acc /= s.n;
  s.confidence /= s.n;
  s.sigma /= s.n;
  s.z2 /= s.n;
}

using Variant = std::function<VisitFeatures(const WorldVisit&, std::size_t)>;

/// Which water-balance prior a variant fuses with.
enum class PriorOf { None, Measured, History };

/// The visits with their probe read again (`reread[i]` for visit i) and the given prior.
Variant with_probe(const std::vector<ProbeFeature>& reread, PriorOf prior) {
  return [&reread, prior](const WorldVisit& v, std::size_t i) {
    VisitFeatures f = v.features;
    if (prior == PriorOf::Measured) f.prior = v.prior;
    if (prior == PriorOf::History) f.prior = v.prior_history;
    f.probe = reread[i];
    return f;
  };
}

/// `history`: remove each container's learned offsets, learning them visit by visit in the
/// visits' (time) order from the variant's own measurements, as the scheduler does.
Run evaluate(const std::vector<WorldVisit>& visits, const AssessmentParams& params,
             const Variant& variant, const HistoryParams* history = nullptr) {
  Run r;
  int flagged = 0;
  std::map<std::string, ContainerOffsets> offsets;
  std::map<std::string, Texture> textures;
  double last_t = -1e300;
  for (std::size_t i = 0; i < visits.size(); ++i) {
    const WorldVisit& v = visits[i];
    const VisitFeatures f = variant(v, i);
    const double t_s = v.day * 86400.0;
    if (t_s < last_t) throw std::logic_error("visits are not in time order");
    last_t = t_s;
    HistoryCorrection hc;
    const HistoryCorrection* hcp = nullptr;
    if (history != nullptr) {
      textures[v.container_id] = v.texture;
      std::vector<TexturedOffsets> all;
      for (const auto& [id, o] : offsets) all.push_back({textures.at(id), &o});
      const PopulationOffsets pop = population_offsets(all, *history, t_s);
      hc = history_correction(offsets[v.container_id], v.texture, *history, t_s, &pop);
      hcp = &hc;
    }
    const Assessment a = assess(f, params, hcp);
    const double t = v.true_available_water_pct;
    add(r.fused, a, t);
    add(r.fused_by_texture[static_cast<int>(v.texture)], a, t);
    double edge_dist = 100.0;
    for (double e : {25.0, 50.0, 75.0}) edge_dist = std::min(edge_dist, std::abs(t - e));
    if (edge_dist < 5.0) add(r.near_edge, a, t);
    if (v.day >= 14.0) add(r.late, a, t);
    r.confusion[nrcs_band_index(t)][band_of(a)]++;
    r.scatter.emplace_back(t, a.available_water_pct);
    r.scatter_texture.push_back(static_cast<int>(v.texture));
    r.confidence.push_back(a.confidence);
    if (f.probe && f.probe->quality != "ok") ++flagged;
    for (int m = 0; m < 4; ++m) {
      VisitFeatures only = f;
      if (m != 0) only.probe.reset();
      if (m != 1) only.feel.reset();
      if (m != 2) only.appearance.reset();
      if (m != 3) only.prior.reset();
      const Assessment s = assess(only, params, hcp);
      if (s.valid) add(r.single[m], s, t);
    }
    if (history != nullptr) {
      VisitFeatures measured = f;
      measured.prior.reset();
      update_offsets(offsets[v.container_id], measured, params, *history, t_s);
    }
  }
  if (history != nullptr) {
    // What was learned by the end, against the offsets the bench drew (never used above).
    double se_f = 0, se_a = 0, s0_f = 0, s0_a = 0;
    std::map<std::string, const WorldVisit*> last;
    for (const auto& v : visits) last[v.container_id] = &v;
    for (const auto& [id, v] : last) {
      const auto it = offsets.find(id);
      if (it == offsets.end()) continue;
      se_f += std::pow(it->second.feel.offset_pct - v->true_feel_offset_pct, 2);
      se_a += std::pow(it->second.appearance.offset_pct - v->true_appearance_offset_pct, 2);
      s0_f += v->true_feel_offset_pct * v->true_feel_offset_pct;
      s0_a += v->true_appearance_offset_pct * v->true_appearance_offset_pct;
    }
    const double nc = std::max<std::size_t>(1, last.size());
    r.offset_rms_true = {std::sqrt(s0_f / nc), std::sqrt(s0_a / nc)};
    r.offset_rms_error = {std::sqrt(se_f / nc), std::sqrt(se_a / nc)};
  }
  finish(r.fused);
  finish(r.near_edge);
  finish(r.late);
  for (auto& s : r.single) finish(s);
  for (auto& s : r.fused_by_texture) finish(s);
  r.probe_flagged = visits.empty() ? 0.0 : static_cast<double>(flagged) / visits.size();
  return r;
}

std::string f1(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}
std::string f2(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}
std::string pct(double v) { return f1(100.0 * v) + " %"; }

void draw_scatter(const Run& r, const std::string& title, const std::string& path) {
  const int w = 680, h = 680, m = 70;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double x, double y) {
    return cv::Point(m + static_cast<int>((w - 2 * m) * x / 100.0),
                     h - m - static_cast<int>((h - 2 * m) * y / 100.0));
  };
  // Right-band cells shaded.
  for (int b = 0; b < 4; ++b) {
    cv::rectangle(img, px(25.0 * b, 25.0 * (b + 1)), px(25.0 * (b + 1), 25.0 * b),
                  cv::Scalar(240, 248, 240), cv::FILLED);
  }
  for (int b = 0; b <= 4; ++b) {
    const double v = 25.0 * b;
    cv::line(img, px(v, 0), px(v, 100), cv::Scalar(200, 200, 200), 1);
    cv::line(img, px(0, v), px(100, v), cv::Scalar(200, 200, 200), 1);
    cv::putText(img, std::to_string(static_cast<int>(v)), px(v, 0) + cv::Point(-10, 20),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1);
    cv::putText(img, std::to_string(static_cast<int>(v)), px(0, v) + cv::Point(-30, 5),
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1);
  }
  cv::line(img, px(0, 0), px(100, 100), cv::Scalar(120, 120, 120), 1);
  // BGR: coarse orange, moderately coarse green, medium blue, fine purple.
  const cv::Scalar colours[4] = {cv::Scalar(0, 140, 255), cv::Scalar(0, 170, 0),
                                 cv::Scalar(200, 90, 0), cv::Scalar(160, 0, 150)};
  const char* names[4] = {"coarse", "moderately coarse", "medium", "fine"};
  for (std::size_t i = 0; i < r.scatter.size(); ++i) {
    cv::circle(img, px(r.scatter[i].first, r.scatter[i].second), 2, colours[r.scatter_texture[i]],
               cv::FILLED, cv::LINE_AA);
  }
  for (int t = 0; t < 4; ++t) {
    cv::circle(img, cv::Point(m + 12, m + 12 + 20 * t), 5, colours[t], cv::FILLED);
    cv::putText(img, names[t], cv::Point(m + 24, m + 17 + 20 * t), cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(0, 0, 0), 1);
  }
  cv::putText(img, "shaded: right NRCS band", cv::Point(m + 12, m + 100), cv::FONT_HERSHEY_SIMPLEX,
              0.45, cv::Scalar(60, 60, 60), 1);
  cv::putText(img, "true available water (simulated world), %", cv::Point(w / 2 - 170, h - 22),
              cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0), 1);
  cv::Mat ylabel(30, h - 2 * m, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(ylabel, "assessed available water, %", cv::Point(120, 20), cv::FONT_HERSHEY_SIMPLEX,
              0.55, cv::Scalar(0, 0, 0), 1);
  cv::Mat ylabel_rot;
  cv::rotate(ylabel, ylabel_rot, cv::ROTATE_90_COUNTERCLOCKWISE);
  ylabel_rot.copyTo(img(cv::Rect(8, m, 30, h - 2 * m)));
  cv::putText(img, title, cv::Point(m - 40, 35), cv::FONT_HERSHEY_SIMPLEX, 0.55,
              cv::Scalar(0, 0, 0), 1);
  cv::imwrite(path, img);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "iwm_assessment_bench: evaluate the assessment on visits of the simulated world "
      "(or --fit its inverse models)"};
  eval::WorldEvalParams wp;
  wp.seed = 2026;
  std::string md_path, png_path;
  bool fit = false, quick = false;
  int fit_seeds = 5;
  int eval_seeds = 5;
  app.add_option("--seed", wp.seed, "world and noise seed (the shipped fit: 1; evaluation: 2026)");
  app.add_option("--days", wp.days, "season length, days (one visit per container and day)")
      ->check(CLI::Range(1.0, 365.0));
  app.add_option("--per-texture", wp.containers_per_texture, "containers per texture")
      ->check(CLI::Range(1, 100));
  app.add_flag("--fit", fit,
               "fit the inverse models on seeds seed .. seed+fit-seeds-1 and print their YAML");
  app.add_option("--fit-seeds", fit_seeds, "number of world seeds pooled by --fit")
      ->check(CLI::Range(1, 100));
  app.add_option("--eval-seeds", eval_seeds,
                 "held-out world seeds seed .. seed+eval-seeds-1 summarised in one table (the "
                 "detailed tables are for --seed)")
      ->check(CLI::Range(1, 100));
  HistoryParams hist;  // shipped defaults (scheduler.assessment.history)
  app.add_option("--history-centre", hist.centre_on_population,
                 "history: centre the learned offsets on the greenhouse mean (default true; "
                 "false is the ablation)");
  app.add_flag("--quick", quick, "smoke run: 6 days, 2 containers per texture");
  app.add_option("--md", md_path, "write the Markdown report here (default stdout)");
  app.add_option("--png", png_path, "write the estimated-vs-true scatter PNG here");
  CLI11_PARSE(app, argc, argv);
  if (quick) {
    wp.days = 6;
    wp.containers_per_texture = 2;
    eval_seeds = 2;
  }

  const ProbeConfig cfg = probe_config_from(probe_schema().defaults());
  const AssessmentParams shipped = assessment_params_from(probe_schema().defaults());

  if (fit) {
    std::vector<WorldVisit> visits;
    for (int k = 0; k < fit_seeds; ++k) {
      eval::WorldEvalParams w = wp;
      w.seed = wp.seed + static_cast<std::uint32_t>(k);
      auto v = eval::make_world_visits(w, cfg, shipped);
      visits.insert(visits.end(), std::make_move_iterator(v.begin()),
                    std::make_move_iterator(v.end()));
    }
    const AssessmentParams fitted = eval::fit_params(visits, shipped);
    // The history prior about the shipped models (what the assessment runs with).
    const HistoryParams fitted_history = eval::fit_history(visits, shipped, HistoryParams());
    std::cout << "# fitted on " << visits.size() << " visits of world seeds " << wp.seed << ".."
              << wp.seed + static_cast<std::uint32_t>(fit_seeds) - 1 << "\n"
              << eval::params_yaml(fitted)
              << "# scheduler.assessment.history (about the shipped models above; defaults in "
                 "history.cpp)\n"
              << eval::history_yaml(fitted_history);
    return 0;
  }

  const auto visits = eval::make_world_visits(wp, cfg, shipped, hist);
  const std::size_t n = visits.size();
  std::ostringstream md;

  const Variant measured = [](const WorldVisit& v, std::size_t) { return v.features; };
  const Variant with_prior = [](const WorldVisit& v, std::size_t) {
    VisitFeatures f = v.features;
    f.prior = v.prior;
    return f;
  };
  // With history the scheduler's belief was updated by the corrected assessments.
  const Variant with_prior_h = [](const WorldVisit& v, std::size_t) {
    VisitFeatures f = v.features;
    f.prior = v.prior_history;
    return f;
  };
  const Run nominal = evaluate(visits, shipped, measured);
  const Run graph = evaluate(visits, shipped, with_prior);
  const Run nominal_h = evaluate(visits, shipped, measured, &hist);
  const Run graph_h = evaluate(visits, shipped, with_prior_h, &hist);

  std::string cmd = "iwm_assessment_bench --seed " + std::to_string(wp.seed);
  if (!quick) {
    cmd += " --days " + f1(wp.days) + " --per-texture " +
           std::to_string(wp.containers_per_texture);
  } else {
    cmd += " --quick";
  }
  md << "# Assessment evaluation (visits of the simulated world)\n\n";
  md << "Generated by `" << cmd
     << " --md docs/assessment-results.md --png docs/assessment-scatter.png` "
        "(tests/bench/assessment, build `iwm_assessment_bench`). "
     << n << " visits: " << 4 * wp.containers_per_texture
     << " containers (every texture) of iwm_sim_core's world, one visit per container and day "
        "for "
     << f1(wp.days)
     << " days. Truth: the world's available water. Probe: the probe's sim backend, reader and "
        "calibration; feel: the arm's sampler on its simulated arm (arm::run_scenario, 10 N, 2 s "
        "hold); appearance: soil_models L* under a camera gain on linear light with the white "
        "patch; prior: the scheduler's water balance (scheduler::WaterBalance). What is "
        "simulated and what is assumed: docs/assessment.md section 5. Inverse models fitted on "
        "world seeds 1.." << kFitSeedsLast << " (`iwm_assessment_bench --fit --seed 1 --fit-seeds " << kFitSeedsLast << "`), evaluated on "
        "seed "
     << wp.seed << ". These are simulations, not measurements of real soil.\n\n";
  {
    double best = 1e9;
    for (int m = 0; m < 3; ++m) best = std::min(best, nominal.single[m].rmse);
    double best_g = best;
    best_g = std::min(best_g, graph.single[3].rmse);
    auto met = [](bool b) { return b ? "met" : "NOT met"; };
    md << "Issue 5 targets (fused RMSE <= 5 pp and below the best single source; right NRCS band "
          ">= 90 %), seed "
       << wp.seed << ". \"History\": each container's persistent feel and appearance offsets "
          "learned from its own earlier visits and removed (scheduler.assessment.history, "
          "docs/assessment.md section 3a; the shipped default); \"no history\": the "
          "assessment alone. Both on the same visits in the same run.\n\n";
    auto line = [&](const char* what, const Run& r, double best_single) {
      md << "- " << what << ": RMSE " << f2(r.fused.rmse) << " pp (best single source "
         << f2(best_single) << "): " << met(r.fused.rmse <= 5.0 && r.fused.rmse < best_single)
         << "; band " << pct(r.fused.band_acc) << ": " << met(r.fused.band_acc >= 0.9) << ".\n";
    };
    line("as the scheduler runs it, with history (measurements + water-balance prior)", graph_h,
         best_g);
    line("as the scheduler runs it, no history", graph, best_g);
    line("measurements only (no prior), with history", nominal_h, best);
    line("measurements only (no prior), no history", nominal, best);
    md << "\nBest single source: the uncorrected modalities and the prior alone.\n\n";
  }

  auto table = [&](const Run& r, bool prior_row) {
    md << "| estimate | RMSE (pp) | bias (pp) | mean reported sigma (pp) | mean (err/sigma)^2 | "
          "right NRCS band | mean confidence |\n";
    md << "|---|---|---|---|---|---|---|\n";
    const char* names[4] = {"probe alone", "feel (compliance) alone", "appearance (L*) alone",
                            "water-balance prior alone"};
    for (int m = 0; m < (prior_row ? 4 : 3); ++m) {
      const Stats& s = r.single[m];
      md << "| " << names[m] << " | " << f2(s.rmse) << " | " << f2(s.bias) << " | " << f2(s.sigma)
         << " | " << f2(s.z2) << " | " << pct(s.band_acc) << " | " << f2(s.confidence) << " |\n";
    }
    md << "| **fused** | **" << f2(r.fused.rmse) << "** | " << f2(r.fused.bias) << " | "
       << f2(r.fused.sigma) << " | " << f2(r.fused.z2) << " | **" << pct(r.fused.band_acc)
       << "** | " << f2(r.fused.confidence) << " |\n\n";
    md << "Fused per texture: ";
    const char* tex[4] = {"coarse", "moderately_coarse", "medium", "fine"};
    for (int t = 0; t < 4; ++t) {
      md << tex[t] << " " << f2(r.fused_by_texture[t].rmse) << " pp / band "
         << pct(r.fused_by_texture[t].band_acc) << (t < 3 ? "; " : ".\n");
    }
    md << "Visits whose truth lies within 5 pp of a band edge: " << r.near_edge.n << " ("
       << pct(static_cast<double>(r.near_edge.n) / std::max<std::size_t>(1, n)) << "), right band "
       << pct(r.near_edge.band_acc) << "; the others: "
       << pct((r.fused.band_acc * r.fused.n - r.near_edge.band_acc * r.near_edge.n) /
              std::max(1, r.fused.n - r.near_edge.n))
       << ".\n\n";
    md << "NRCS band confusion (rows: true band, columns: assessed band):\n\n";
    md << "| true \\ assessed | 0-25 | 25-50 | 50-75 | 75-100 |\n|---|---|---|---|---|\n";
    const char* bands[4] = {"0-25", "25-50", "50-75", "75-100"};
    for (int i = 0; i < 4; ++i) {
      md << "| " << bands[i];
      for (int j = 0; j < 4; ++j) md << " | " << r.confusion[i][j];
      md << " |\n";
    }
    md << "\n";
  };
  {
    // The same season on other held-out seeds: how much the headline numbers move with the
    // world (weather, initial state, soil-to-soil variation) and the sensor noise.
    md << "## Held-out world seeds\n\n";
    md << "The shipped inverse models were fitted on world seeds 1.." << kFitSeedsLast << "; ";
    const std::uint32_t last = wp.seed + static_cast<std::uint32_t>(eval_seeds) - 1;
    if (wp.seed <= kFitSeedsLast) {
      md << "**these seeds overlap the fit seeds: not an independent evaluation.**\n\n";
    } else {
      md << "seeds " << wp.seed << ".." << last << " were not used by the fit.\n\n";
    }
    md << "As the scheduler runs it (measurements + water-balance prior), without and with the "
          "history correction, on the same visits (ratio: with / without):\n\n";
    md << "| seed | visits | RMSE no history (pp) | RMSE history (pp) | RMSE ratio | band no "
          "history | band history | band from day 14, history | wrong-band visits ratio | "
          "best single modality RMSE (pp) | which |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|\n";
    std::vector<double> rmse_g, band_g, rmse_n, band_n, best_s, rmse_gh, band_gh, rmse_nh,
        band_nh, late_gh;
    std::vector<std::string> rows_n;
    const char* mod_names[3] = {"probe", "feel", "appearance"};
    for (int k = 0; k < eval_seeds; ++k) {
      eval::WorldEvalParams w = wp;
      w.seed = wp.seed + static_cast<std::uint32_t>(k);
      const auto vs = k == 0 ? visits : eval::make_world_visits(w, cfg, shipped, hist);
      const Run rn = k == 0 ? nominal : evaluate(vs, shipped, measured);
      const Run rg = k == 0 ? graph : evaluate(vs, shipped, with_prior);
      const Run rnh = k == 0 ? nominal_h : evaluate(vs, shipped, measured, &hist);
      const Run rgh = k == 0 ? graph_h : evaluate(vs, shipped, with_prior_h, &hist);
      int best = 0;
      for (int m = 1; m < 3; ++m) {
        if (rn.single[m].rmse < rn.single[best].rmse) best = m;
      }
      rmse_g.push_back(rg.fused.rmse);
      band_g.push_back(rg.fused.band_acc);
      rmse_n.push_back(rn.fused.rmse);
      band_n.push_back(rn.fused.band_acc);
      rmse_gh.push_back(rgh.fused.rmse);
      band_gh.push_back(rgh.fused.band_acc);
      rmse_nh.push_back(rnh.fused.rmse);
      band_nh.push_back(rnh.fused.band_acc);
      late_gh.push_back(rgh.late.band_acc);
      best_s.push_back(rn.single[best].rmse);
      md << "| " << w.seed << " | " << vs.size() << " | " << f2(rg.fused.rmse) << " | "
         << f2(rgh.fused.rmse) << " | " << f2(rgh.fused.rmse / rg.fused.rmse) << " | "
         << pct(rg.fused.band_acc) << " | " << pct(rgh.fused.band_acc) << " | "
         << pct(rgh.late.band_acc) << " | "
         << f2((1.0 - rgh.fused.band_acc) / std::max(1e-9, 1.0 - rg.fused.band_acc)) << " | "
         << f2(rn.single[best].rmse) << " | " << mod_names[best] << " |\n";
      rows_n.push_back("| " + std::to_string(w.seed) + " | " + f2(rn.fused.rmse) + " | " +
                       f2(rnh.fused.rmse) + " | " + f2(rnh.fused.rmse / rn.fused.rmse) + " | " +
                       pct(rn.fused.band_acc) + " | " + pct(rnh.fused.band_acc) + " | " +
                       f1(rgh.offset_rms_true[0]) + " / " + f1(rgh.offset_rms_error[0]) + " | " +
                       f1(rgh.offset_rms_true[1]) + " / " + f1(rgh.offset_rms_error[1]) + " |\n");
    }
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      const std::size_t h = v.size() / 2;
      return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
    };
    auto lo = [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); };
    auto hi = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
    auto mr = [&](const std::vector<double>& v) {
      return f2(median(v)) + " (" + f2(lo(v)) + "-" + f2(hi(v)) + ")";
    };
    auto mp = [&](const std::vector<double>& v) {
      return pct(median(v)) + " (" + f1(100 * lo(v)) + "-" + pct(hi(v)) + ")";
    };
    md << "| **median** (min-max) | | " << mr(rmse_g) << " | **" << mr(rmse_gh) << "** | | "
       << mp(band_g) << " | **" << mp(band_gh) << "** | " << mp(late_gh) << " | | "
       << f2(median(best_s)) << " | |\n\n";
    int below = 0;
    for (double b : band_gh) below += b < 0.9 ? 1 : 0;
    md << "With history the band target (>= 90 %) is "
       << (below == 0 ? "met on every one of these seeds"
                      : "missed on " + std::to_string(below) + " of " +
                            std::to_string(band_gh.size()) + " seeds")
       << " (lowest " << pct(lo(band_gh)) << "); without history on "
       << [&] {
            int b0 = 0;
            for (double b : band_g) b0 += b < 0.9 ? 1 : 0;
            return std::to_string(b0);
          }()
       << " of " << band_g.size() << " it is missed (lowest " << pct(lo(band_g)) << ").\n\n";
    md << "Measurements only (no prior), same visits; and what the history learned: RMS over the "
          "containers of the persistent offset the bench drew / of the learned minus the drawn "
          "offset at the end of the season (pp):\n\n";
    md << "| seed | RMSE no history (pp) | RMSE history (pp) | RMSE ratio | band no history | "
          "band history | feel offset: drawn / error | appearance offset: drawn / error |\n"
          "|---|---|---|---|---|---|---|---|\n";
    for (const auto& r : rows_n) md << r;
    md << "| **median** (min-max) | " << mr(rmse_n) << " | **" << mr(rmse_nh) << "** | | "
       << mp(band_n) << " | **" << mp(band_nh) << "** | | |\n\n";
  }

  md << "## As the scheduler runs it, with history: probe, feel, appearance and the "
        "water-balance prior\n\n";
  md << "Each modality alone with its learned container offset removed (the probe is the anchor "
        "and has none).\n\n";
  table(graph_h, true);
  md << "## As the scheduler runs it, no history\n\n";
  table(graph, true);
  md << "## Measurements only (no prior), with history\n\n";
  table(nominal_h, false);
  md << "## Measurements only (no prior), no history\n\n";
  table(nominal, false);

  md << "## Pad corrosion drift\n\n";
  md << "Every visit read again with pads already used U times (resistance x (1 + 0.0005 U)); "
        "flagged drift_suspected from 400 uses (the assessment then doubles the probe sigma). "
        "Fused with the prior.\n\n";
  md << "| uses | probe alone RMSE | probe bias | fused RMSE | fused band | fused RMSE, history "
        "| fused band, history | flagged |\n";
  md << "|---|---|---|---|---|---|---|---|\n";
  for (std::uint64_t uses : {0ull, 200ull, 399ull, 800ull, 1600ull}) {
    std::vector<ProbeFeature> re;
    re.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      re.push_back(eval::reread_probe(visits[i], cfg, uses, 977u * static_cast<unsigned>(i) + 3u));
    }
    const Run r = evaluate(visits, shipped, with_probe(re, PriorOf::Measured));
    // The prior of the history run was assimilated with fresh pads: an approximation.
    const Run rh = evaluate(visits, shipped, with_probe(re, PriorOf::History), &hist);
    md << "| " << uses << " | " << f2(r.single[0].rmse) << " | " << f2(r.single[0].bias) << " | "
       << f2(r.fused.rmse) << " | " << pct(r.fused.band_acc) << " | " << f2(rh.fused.rmse)
       << " | " << pct(rh.fused.band_acc) << " | " << pct(r.probe_flagged) << " |\n";
  }
  md << "\n";

  md << "## White patch, missing and bad modalities\n\n";
  md << "Without history unless the column says so; the history columns learn the offsets "
        "from the scenario's own measurements (a missing modality learns nothing), with the "
        "history run's prior (assimilated from the nominal measurements: an approximation).\n\n";
  md << "| scenario | fused RMSE, no prior (pp) | right band | fused RMSE with prior (pp) | "
        "right band | mean confidence (with prior) | confidence below nominal (visits changed) "
        "| with prior and history: RMSE (pp) | right band |\n"
        "|---|---|---|---|---|---|---|---|---|\n";
  struct Sc {
    std::string name;
    std::function<void(VisitFeatures&, const WorldVisit&, std::size_t)> edit;
  };
  // Of the visits whose confidence the scenario changed, the share where it went down (the
  // assessment should be less sure when it falls back).
  auto lower_confidence = [&](const Run& r) -> std::string {
    int changed = 0, lower = 0;
    for (std::size_t i = 0; i < r.confidence.size(); ++i) {
      const double d = r.confidence[i] - graph.confidence[i];
      if (std::abs(d) > 1e-12) {
        ++changed;
        if (d < 0.0) ++lower;
      }
    }
    if (changed == 0) return "-";
    return pct(static_cast<double>(lower) / changed) + " (" + std::to_string(changed) + ")";
  };
  std::vector<Sc> scs = {
      {"all present, white patch seen (nominal)", [](VisitFeatures&, const WorldVisit&,
                                                     std::size_t) {}},
      {"no white patch (camera gain uncorrected)",
       [](VisitFeatures& f, const WorldVisit& v, std::size_t) {
         f.appearance->lightness = v.lightness_no_patch;
         f.appearance->reference_lightness = 0.0;
       }},
      {"probe missing", [](VisitFeatures& f, const WorldVisit&, std::size_t) { f.probe.reset(); }},
      {"feel missing", [](VisitFeatures& f, const WorldVisit&, std::size_t) { f.feel.reset(); }},
      {"appearance missing",
       [](VisitFeatures& f, const WorldVisit&, std::size_t) { f.appearance.reset(); }},
      {"stone in 30 % of visits (arm: rigid_obstacle)",
       [](VisitFeatures& f, const WorldVisit&, std::size_t i) {
         if ((i * 2654435761u) % 10 < 3) f.feel->status = "rigid_obstacle";
       }},
      {"image too dark in 30 % of visits (light x 0.01, white patch in the image)",
       [](VisitFeatures& f, const WorldVisit&, std::size_t i) {
         if ((i * 40503u + 7u) % 10 < 3) {
           auto dim = [](double l) {
             return lightness_from_luminance(0.01 * luminance_from_lightness(l));
           };
           f.appearance->lightness = dim(f.appearance->lightness);
           f.appearance->reference_lightness = dim(f.appearance->reference_lightness);
         }
       }},
      {"only the probe", [](VisitFeatures& f, const WorldVisit&, std::size_t) {
         f.feel.reset();
         f.appearance.reset();
       }}};
  for (const auto& sc : scs) {
    const Run a = evaluate(visits, shipped, [&](const WorldVisit& v, std::size_t i) {
      VisitFeatures f = v.features;
      sc.edit(f, v, i);
      return f;
    });
    const Run b = evaluate(visits, shipped, [&](const WorldVisit& v, std::size_t i) {
      VisitFeatures f = v.features;
      f.prior = v.prior;
      sc.edit(f, v, i);
      return f;
    });
    const Run c = evaluate(
        visits, shipped,
        [&](const WorldVisit& v, std::size_t i) {
          VisitFeatures f = v.features;
          f.prior = v.prior_history;
          sc.edit(f, v, i);
          return f;
        },
        &hist);
    md << "| " << sc.name << " | " << f2(a.fused.rmse) << " | " << pct(a.fused.band_acc) << " | "
       << f2(b.fused.rmse) << " | " << pct(b.fused.band_acc) << " | " << f2(b.fused.confidence)
       << " | " << lower_confidence(b) << " | " << f2(c.fused.rmse) << " | "
       << pct(c.fused.band_acc) << " |\n";
  }
  {
    std::vector<ProbeFeature> re;
    for (std::size_t i = 0; i < n; ++i) {
      re.push_back(eval::reread_probe(visits[i], cfg, 0, 131u * static_cast<unsigned>(i) + 5u, 8.0));
    }
    const Run a = evaluate(visits, shipped, with_probe(re, PriorOf::None));
    const Run b = evaluate(visits, shipped, with_probe(re, PriorOf::Measured));
    const Run c = evaluate(visits, shipped, with_probe(re, PriorOf::History), &hist);
    md << "| soil 8 degC warmer than the reader assumes | " << f2(a.fused.rmse) << " | "
       << pct(a.fused.band_acc) << " | " << f2(b.fused.rmse) << " | " << pct(b.fused.band_acc)
       << " | " << f2(b.fused.confidence) << " | " << lower_confidence(b) << " | "
       << f2(c.fused.rmse) << " | " << pct(c.fused.band_acc) << " |\n\n";
  }

  if (!png_path.empty()) {
    draw_scatter(graph_h,
                 std::to_string(n) + " visits, history: " + f2(graph_h.fused.rmse) + " pp, " +
                     pct(graph_h.fused.band_acc) + " (none: " + f2(graph.fused.rmse) + ", " +
                     pct(graph.fused.band_acc) + ")",
                 png_path);
  }
  if (md_path.empty()) {
    std::cout << md.str();
  } else {
    std::ofstream(md_path) << md.str();
    std::cerr << "wrote " << md_path << "\n";
  }
  return 0;
}
