// Evaluation of the feel-and-appearance assessment on seeded synthetic visits across the four
// NRCS texture groups: RMSE of available water per modality alone and fused, NRCS band
// confusion, degradation with pad corrosion drift, temperature error and missing modalities.
// Prints a Markdown report (stdout or --md FILE) and optionally a PNG scatter (--png FILE).

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "iwm/probe/assessment.hpp"
#include "iwm/probe/synthetic.hpp"

namespace {

using namespace iwm::probe;

struct Stats {
  double rmse = 0.0;
  double bias = 0.0;
  double band_acc = 0.0;
  double confidence = 0.0;
  double sigma = 0.0;  // mean reported 1-sigma
  int n = 0;
};

struct Run {
  Stats fused;
  std::array<Stats, 3> single;                    // probe, feel, appearance
  std::array<std::array<int, 4>, 4> confusion{};  // [true band][estimated band]
  std::array<Stats, 4> fused_by_texture;
  std::vector<std::pair<double, double>> scatter;  // true, estimated (fused)
  std::vector<int> scatter_texture;
  double probe_flagged = 0.0;
};

void add(Stats& s, double est, double truth, double conf, double sigma) {
  s.sigma += sigma;
  const double e = est - truth;
  s.rmse += e * e;
  s.bias += e;
  s.band_acc += nrcs_band_index(est) == nrcs_band_index(truth) ? 1.0 : 0.0;
  s.confidence += conf;
  ++s.n;
}

void finish(Stats& s) {
  if (s.n == 0) return;
  s.rmse = std::sqrt(s.rmse / s.n);
  s.bias /= s.n;
  s.band_acc /= s.n;
  s.confidence /= s.n;
  s.sigma /= s.n;
}

Run evaluate(const std::vector<SyntheticVisit>& visits, const AssessmentParams& params) {
  Run r;
  int flagged = 0;
  for (const auto& v : visits) {
    const Assessment a = assess(v.features, params);
    const double t = v.true_available_water_pct;
    add(r.fused, a.available_water_pct, t, a.confidence, a.sigma_pct);
    add(r.fused_by_texture[static_cast<int>(v.texture)], a.available_water_pct, t, a.confidence,
        a.sigma_pct);
    r.confusion[nrcs_band_index(t)][nrcs_band_index(a.available_water_pct)]++;
    r.scatter.emplace_back(t, a.available_water_pct);
    r.scatter_texture.push_back(static_cast<int>(v.texture));
    if (v.features.probe && v.features.probe->quality != "ok") ++flagged;
    for (int m = 0; m < 3; ++m) {
      VisitFeatures only = v.features;
      only.prior.reset();
      if (m != 0) only.probe.reset();
      if (m != 1) only.feel.reset();
      if (m != 2) only.appearance.reset();
      const Assessment s = assess(only, params);
      if (s.valid) add(r.single[m], s.available_water_pct, t, s.confidence, s.sigma_pct);
    }
  }
  finish(r.fused);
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

std::string cell(const Stats& s) { return s.n ? f2(s.rmse) : "n/a"; }

void draw_scatter(const Run& r, const std::string& path) {
  const int w = 640, h = 640, m = 60;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double x, double y) {
    return cv::Point(m + static_cast<int>((w - 2 * m) * x / 100.0),
                     h - m - static_cast<int>((h - 2 * m) * y / 100.0));
  };
  for (int b = 0; b <= 4; ++b) {
    const double v = 25.0 * b;
    cv::line(img, px(v, 0), px(v, 100), cv::Scalar(225, 225, 225), 1);
    cv::line(img, px(0, v), px(100, v), cv::Scalar(225, 225, 225), 1);
    cv::putText(img, std::to_string(static_cast<int>(v)), px(v, 0) + cv::Point(-10, 20),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1);
    cv::putText(img, std::to_string(static_cast<int>(v)), px(0, v) + cv::Point(-35, 5),
                cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1);
  }
  cv::line(img, px(0, 0), px(100, 100), cv::Scalar(120, 120, 120), 1);
  const cv::Scalar colours[4] = {cv::Scalar(0, 160, 230), cv::Scalar(0, 200, 0),
                                 cv::Scalar(200, 80, 0), cv::Scalar(60, 0, 180)};
  const char* names[4] = {"coarse", "moderately coarse", "medium", "fine"};
  for (std::size_t i = 0; i < r.scatter.size(); ++i) {
    cv::circle(img, px(r.scatter[i].first, r.scatter[i].second), 2, colours[r.scatter_texture[i]],
               cv::FILLED);
  }
  for (int t = 0; t < 4; ++t) {
    cv::circle(img, cv::Point(m + 10, m + 10 + 18 * t), 4, colours[t], cv::FILLED);
    cv::putText(img, names[t], cv::Point(m + 20, m + 15 + 18 * t), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 0), 1);
  }
  cv::putText(img, "true available water, %", cv::Point(w / 2 - 90, h - 15),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1);
  cv::putText(img, "fused estimate, % (RMSE " + f2(r.fused.rmse) + ")", cv::Point(m, 30),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1);
  cv::imwrite(path, img);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"iwm_assessment_bench: evaluate the assessment on seeded synthetic visits"};
  int n = 2000;
  unsigned seed = 2026;
  std::string md_path, png_path;
  app.add_option("--visits", n, "visits per scenario")->check(CLI::Range(4, 1000000));
  app.add_option("--seed", seed, "seed");
  app.add_option("--md", md_path, "write the Markdown report here (default stdout)");
  app.add_option("--png", png_path, "write the estimated-vs-true scatter PNG here");
  CLI11_PARSE(app, argc, argv);

  const ProbeConfig cfg = probe_config_from(probe_schema().defaults());
  const AssessmentParams params;
  std::ostringstream md;

  SyntheticVisitParams base;
  base.seed = seed;
  const Run nominal = evaluate(make_synthetic_visits(n, base, cfg), params);

  md << "# Assessment evaluation (synthetic visits)\n\n";
  md << "Generated by `iwm_assessment_bench --visits " << n << " --seed " << seed
     << " --md docs/assessment-results.md --png docs/assessment-scatter.png` "
        "(tests/bench/assessment). The visits are simulated with the forward models of "
        "iwm/probe/soil_models.hpp and the noise of docs/assessment.md section 5; these are not "
        "measurements of real soil.\n\n";
  {
    double best = 1e9;
    for (const auto& s1 : nominal.single) best = std::min(best, s1.rmse);
    md << "Issue 5 targets: fused RMSE <= 5 pp: " << (nominal.fused.rmse <= 5.0 ? "met" : "NOT met")
       << " (" << f2(nominal.fused.rmse) << "); better than the best single modality (" << f2(best)
       << "): " << (nominal.fused.rmse < best ? "met" : "NOT met")
       << "; right NRCS band in >= 90 % of visits: "
       << (nominal.fused.band_acc >= 0.9 ? "met" : "NOT met") << " (" << pct(nominal.fused.band_acc)
       << ").\n\n";
  }
  md << "## Nominal visits (" << n << ", seed " << seed << ", textures cycling)\n\n";
  md << "All three modalities present, white patch seen, fresh pads, soil 22 +/- 2 degC, no "
        "prior.\n\n";
  md << "| estimate | RMSE (pp) | bias (pp) | mean reported sigma (pp) | right NRCS band | "
        "mean confidence |\n";
  md << "|---|---|---|---|---|---|\n";
  const char* names[3] = {"probe alone", "feel (compliance) alone", "appearance (L*) alone"};
  for (int m = 0; m < 3; ++m) {
    const Stats& s = nominal.single[m];
    md << "| " << names[m] << " | " << f2(s.rmse) << " | " << f2(s.bias) << " | " << f2(s.sigma)
       << " | " << pct(s.band_acc) << " | " << f2(s.confidence) << " |\n";
  }
  md << "| **fused** | **" << f2(nominal.fused.rmse) << "** | " << f2(nominal.fused.bias) << " | "
     << f2(nominal.fused.sigma) << " | **" << pct(nominal.fused.band_acc) << "** | "
     << f2(nominal.fused.confidence) << " |\n\n";

  md << "Fused RMSE per texture (pp): ";
  const char* tex[4] = {"coarse", "moderately_coarse", "medium", "fine"};
  for (int t = 0; t < 4; ++t) {
    md << tex[t] << " " << f2(nominal.fused_by_texture[t].rmse) << " (band "
       << pct(nominal.fused_by_texture[t].band_acc) << ")" << (t < 3 ? ", " : "\n\n");
  }
  md << "NRCS band confusion (rows: true band, columns: fused estimate):\n\n";
  md << "| true \\ est | 0-25 | 25-50 | 50-75 | 75-100 |\n|---|---|---|---|---|\n";
  const char* bands[4] = {"0-25", "25-50", "50-75", "75-100"};
  for (int i = 0; i < 4; ++i) {
    md << "| " << bands[i];
    for (int j = 0; j < 4; ++j) md << " | " << nominal.confusion[i][j];
    md << " |\n";
  }
  md << "\n";

  // With the scheduler's water-balance prior.
  {
    SyntheticVisitParams sp = base;
    sp.prior_sigma_pct = 15.0;
    const Run r = evaluate(make_synthetic_visits(n, sp, cfg), params);
    md << "With a water-balance prior (sigma 15 pp, unbiased): fused RMSE " << f2(r.fused.rmse)
       << " pp, band " << pct(r.fused.band_acc) << ", confidence " << f2(r.fused.confidence)
       << ".\n\n";
  }

  md << "## Pad corrosion drift\n\n";
  md << "Pads already used U times (resistance x (1 + 0.0005 U)); flagged drift_suspected from "
        "400 uses (the assessment then doubles the probe sigma).\n\n";
  md << "| uses at start | probe alone RMSE | probe bias | fused RMSE | fused band | flagged |\n";
  md << "|---|---|---|---|---|---|\n";
  for (std::uint64_t uses : {0ull, 200ull, 399ull, 800ull, 1600ull}) {
    SyntheticVisitParams sp = base;
    sp.pad_uses_at_start = uses;
    Run r = evaluate(make_synthetic_visits(n, sp, cfg), params);
    md << "| " << uses << " | " << cell(r.single[0]) << " | " << f2(r.single[0].bias) << " | "
       << f2(r.fused.rmse) << " | " << pct(r.fused.band_acc) << " | " << pct(r.probe_flagged)
       << " |\n";
  }
  md << "\n";

  md << "## Missing and bad modalities\n\n";
  md << "| scenario | fused RMSE (pp) | right band | mean confidence |\n|---|---|---|---|\n";
  struct Sc {
    const char* name;
    SyntheticVisitParams p;
  };
  std::vector<Sc> scs;
  auto mk = [&](const char* name, auto f) {
    SyntheticVisitParams p = base;
    f(p);
    scs.push_back({name, p});
  };
  mk("all present (nominal)", [](SyntheticVisitParams&) {});
  mk("probe missing", [](SyntheticVisitParams& p) { p.p_missing_probe = 1.0; });
  mk("feel missing", [](SyntheticVisitParams& p) { p.p_missing_feel = 1.0; });
  mk("appearance missing", [](SyntheticVisitParams& p) { p.p_missing_appearance = 1.0; });
  mk("stone in 30 % of visits (rigid_obstacle)", [](SyntheticVisitParams& p) { p.p_stone = 0.3; });
  mk("no white patch (exposure +/- 8 % uncorrected)",
     [](SyntheticVisitParams& p) { p.reference_patch = false; });
  mk("soil 30 degC, reader assumes 22 degC",
     [](SyntheticVisitParams& p) { p.soil_temperature_mean_c = 30.0; });
  mk("only probe present", [](SyntheticVisitParams& p) {
    p.p_missing_feel = 1.0;
    p.p_missing_appearance = 1.0;
  });
  for (const auto& sc : scs) {
    const Run r = evaluate(make_synthetic_visits(n, sc.p, cfg), params);
    md << "| " << sc.name << " | " << f2(r.fused.rmse) << " | " << pct(r.fused.band_acc) << " | "
       << f2(r.fused.confidence) << " |\n";
  }
  md << "\n";

  if (!png_path.empty()) draw_scatter(nominal, png_path);
  if (md_path.empty()) {
    std::cout << md.str();
  } else {
    std::ofstream(md_path) << md.str();
    std::cerr << "wrote " << md_path << "\n";
  }
  return 0;
}
