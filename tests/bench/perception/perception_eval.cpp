// Evaluation of the soil-surface detection on rendered scenes (issue 3, items 1-3):
//   perception_eval table1 [--views 10] [--seed S]   the paper's Table I, clean and D435 noise
//   perception_eval sweep [--scenes 200] [--seed S]  randomised scenes, both estimators
//   perception_eval sweep-clean [--scenes N]         the same without sensor noise
//   perception_eval figures [--scenes 200] [--out docs]  docs/perception-bins.png (Fig. 2) and
//                                                    docs/perception-estimates.png (Fig. 4)
// Prints markdown. Errors in mm against the renderer's ground truth.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "bench_util.hpp"
#include "figures.hpp"
#include "iwm/camera/sim_renderer.hpp"
#include "iwm/common/workstation.hpp"
#include "iwm/soil_surface/pipeline.hpp"

using namespace iwm;

namespace {

struct Sample {
  bool ok = false;                           // estimate valid and target safe
  double dx = 0, dy = 0, dz = 0, dymin = 0;  // mm
  double x = 0, y = 0, ymin = 0, z = 0;      // mm, relative to pot axis / table (paper style)
  bool wall = false, stem = false;
};

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / v.size();
}
double stdev(const std::vector<double>& v) {
  if (v.size() < 2) return NAN;
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / (v.size() - 1));
}
using iwm::bench::pct;

Eigen::Isometry3d random_view(std::mt19937_64& rng, const Eigen::Vector3d& look) {
  std::uniform_real_distribution<double> dist(0.48, 0.62), elev(50.0, 70.0), az(-20.0, 20.0),
      jit(-0.01, 0.01);
  const double d = dist(rng), e = elev(rng) * M_PI / 180.0, a = az(rng) * M_PI / 180.0;
  const Eigen::Vector3d eye = look + d * Eigen::Vector3d(std::cos(e) * std::sin(a),
                                                         -std::cos(e) * std::cos(a), std::sin(e));
  return common::look_at(eye, look + Eigen::Vector3d(jit(rng), jit(rng), jit(rng)));
}

Sample assess(const soil_surface::Detection& det, const soil_surface::SurfaceEstimate& e,
              const camera::SceneTruth& t, const camera::SceneParams& s) {
  Sample out;
  using soil_surface::Status;
  const bool plane_ok = det.status == Status::Ok || det.status == Status::NoSafeTarget;
  out.ok = plane_ok && e.valid && e.target_safe;
  if (!plane_ok || !e.valid) return out;
  out.dx = 1e3 * (e.center.x() - t.soil_center.x());
  out.dy = 1e3 * (e.center.y() - t.soil_center.y());
  out.dz = 1e3 * (e.center.z() - t.soil_center.z());
  out.dymin = 1e3 * (e.g_min.y() - t.g_min.y());
  out.x = 1e3 * (e.center.x() - s.pot_center.x());
  out.y = 1e3 * (e.center.y() - s.pot_center.y());
  out.ymin = 1e3 * (e.g_min.y() - s.pot_center.y());
  out.z = 1e3 * (e.center.z() - s.table_z);
  if (e.target_safe) {
    const Eigen::Vector2d tg = e.target.head<2>();
    out.wall = (tg - s.pot_center).norm() > t.soil_radius_m - 0.005;  // probe pad radius 5 mm
    out.stem = std::isfinite(t.stem_xy.x()) && (tg - t.stem_xy).norm() < 0.02;
  }
  return out;
}

struct Result {
  soil_surface::Detection det;
  camera::SceneTruth truth;
};

Result run_one(const camera::SceneParams& s, const Eigen::Isometry3d& T, bool noise,
               std::uint64_t frame_seed) {
  camera::NoiseParams n;
  n.enabled = noise;
  const camera::SimRenderer r(camera::Intrinsics::d435(640, 480), n);
  const auto f = r.render(s, T, frame_seed);
  const auto& c = f.cloud;
  soil_surface::RgbView rgb{reinterpret_cast<const std::uint8_t*>(c.rgb.data()), c.rgb.size() * 3,
                            c.width, c.height, 0};
  soil_surface::PotContext pot{s.table_z, s.pot.height_m, s.pot.top_diameter_m};
  static const soil_surface::SoilSurfacePipeline pipe{soil_surface::PipelineSettings{}};
  Result res;
  res.det =
      pipe.detect(soil_surface::CloudView::from_points(c.xyz, c.width, c.height), T, pot, &rgb);
  res.truth = *f.truth;
  return res;
}

int table1(int views, std::uint64_t seed) {
  camera::SceneParams s;  // one plant, 20 cm pot
  s.seed = 7;
  const auto truth = camera::SimRenderer::truth(s);
  const Eigen::Vector3d look(s.pot_center.x(), s.pot_center.y(), truth.soil_center.z());
  std::printf("## Table I: one plant, %d random eye-in-hand views (seed %llu)\n\n", views,
              static_cast<unsigned long long>(seed));
  std::printf(
      "Pot axis at (%.0f, %.0f) mm; values relative to the axis (x, y) and the table (z),"
      " mm.\n\n",
      1e3 * s.pot_center.x(), 1e3 * s.pot_center.y());
  std::printf(
      "| noise | method | | ground truth | mean | std | max abs error | ok |\n"
      "|---|---|---|---|---|---|---|---|\n");
  for (bool noise : {false, true}) {
    std::mt19937_64 rng(seed);
    std::vector<Sample> paper, rim;
    for (int v = 0; v < views; ++v) {
      const auto T = random_view(rng, look);
      const auto r = run_one(s, T, noise, 100 + v);
      if (r.det.status != soil_surface::Status::Ok && std::getenv("IWM_EVAL_VERBOSE")) {
        std::fprintf(stderr, "view %d: %s %s | paper: %s | rim: %s\n", v,
                     soil_surface::to_string(r.det.status), r.det.reason.c_str(),
                     r.det.paper.target_reason.c_str(), r.det.improved.target_reason.c_str());
      }
      paper.push_back(assess(r.det, r.det.paper, r.truth, s));
      rim.push_back(assess(r.det, r.det.improved, r.truth, s));
    }
    const double gt[4] = {1e3 * (truth.soil_center.x() - s.pot_center.x()),
                          1e3 * (truth.soil_center.y() - s.pot_center.y()),
                          1e3 * (truth.g_min.y() - s.pot_center.y()),
                          1e3 * (truth.soil_center.z() - s.table_z)};
    for (const auto* set : {&paper, &rim}) {
      std::vector<double> col[4];
      int ok = 0;
      for (const auto& x : *set) {
        ok += x.ok;
        if (!x.ok && x.x == 0 && x.z == 0) continue;
        col[0].push_back(x.x);
        col[1].push_back(x.y);
        col[2].push_back(x.ymin);
        col[3].push_back(x.z);
      }
      const char* names[4] = {"x_median", "y_median", "y_min", "z_median"};
      for (int k = 0; k < 4; ++k) {
        double maxe = 0;
        for (double v : col[k]) maxe = std::max(maxe, std::abs(v - gt[k]));
        std::printf("| %s | %s | %s | %.1f | %.1f | %.1f | %.1f | %d/%d |\n",
                    noise ? "D435" : "none", set == &paper ? "paper" : "rim", names[k], gt[k],
                    mean(col[k]), stdev(col[k]), maxe, ok, views);
      }
    }
  }
  std::printf(
      "\n(The improved estimator's x_median/y_median are the rim-circle centre, its "
      "y_min the soil disk's near edge.)\n");
  return 0;
}

perception_eval::ErrorScatter g_scatter;

int sweep(int scenes, std::uint64_t seed, bool noise) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Sample> paper, rim;
  std::vector<double> total_ms, stage_ms[8];
  const char* stages[8] = {"transform_crop", "octree", "bins",       "ransac",
                           "estimate",       "target", "appearance", "total"};
  int status_ok = 0, ok_unsafe = 0;
  std::map<std::string, int> statuses;
  for (int i = 0; i < scenes; ++i) {
    camera::SceneParams s;
    s.seed = static_cast<std::uint32_t>(1000 + i);
    s.pot.top_diameter_m = 0.16 + 0.10 * u(rng);
    s.pot.bottom_diameter_m = s.pot.top_diameter_m * (0.65 + 0.15 * u(rng));
    s.pot.height_m = 0.14 + 0.10 * u(rng);
    s.soil_surface_height_m = s.pot.height_m * (0.45 + 0.40 * u(rng));
    s.pot_center = Eigen::Vector2d(0.04 * (u(rng) - 0.5), 0.55 + 0.04 * (u(rng) - 0.5));
    s.wetness = u(rng);
    s.plant.enabled = u(rng) > 0.1;
    s.plant.leaves = static_cast<int>(2 + 12 * u(rng));
    s.plant.leaf_length_m = 0.04 + 0.05 * u(rng);
    s.plant.stem_height_m = 0.12 + 0.15 * u(rng);
    s.neighbour = u(rng) < 0.3;
    s.neighbour_offset_x_m =
        (u(rng) < 0.5 ? -1 : 1) * (s.pot.top_diameter_m + 0.03 + 0.03 * u(rng));
    const auto truth = camera::SimRenderer::truth(s);
    const Eigen::Vector3d look(s.pot_center.x(), s.pot_center.y(), truth.soil_center.z());
    const auto T = random_view(rng, look);
    const auto r = run_one(s, T, noise, i);
    status_ok += r.det.status == soil_surface::Status::Ok;
    ++statuses[soil_surface::to_string(r.det.status)];
    if (r.det.status == soil_surface::Status::Ok) {
      // What the service reports: its target, given as safe. Unsafe: on the wall, within
      // 2 cm of the stem, or on a layer 5 mm or more away from the soil.
      const Eigen::Vector2d tg = r.det.target.head<2>();
      const bool wall = (tg - s.pot_center).norm() > r.truth.soil_radius_m - 0.005;
      const bool stem = std::isfinite(r.truth.stem_xy.x()) && (tg - r.truth.stem_xy).norm() < 0.02;
      const bool layer = std::abs(r.det.center.z() - r.truth.soil_center.z()) > 0.005;
      ok_unsafe += wall || stem || layer;
    }
    if (std::getenv("IWM_EVAL_VERBOSE")) {
      const auto& e = r.det.improved.valid ? r.det.improved : r.det.paper;
      const double dz = 1e3 * (e.center.z() - r.truth.soil_center.z());
      const bool stem = std::isfinite(r.truth.stem_xy.x()) &&
                        (e.target.head<2>() - r.truth.stem_xy).norm() < 0.02;
      const bool wall = e.target_safe &&
                        (e.target.head<2>() - s.pot_center).norm() > r.truth.soil_radius_m - 0.005;
      if (r.det.status != soil_surface::Status::Ok || std::abs(dz) > 5.0 ||
          (e.target_safe && stem) || wall) {
        std::fprintf(stderr,
                     "  rim: %s | wall=%d target=(%.4f %.4f) r_est=%.1f center_err=(%.1f %.1f)\n",
                     r.det.improved.target_reason.c_str(), wall, e.target.x(), e.target.y(),
                     1e3 * e.soil_radius_m, 1e3 * (e.center.x() - s.pot_center.x()),
                     1e3 * (e.center.y() - s.pot_center.y()));
        std::fprintf(
            stderr,
            "scene %d: %s (%s) method=%s dz=%.1f stem=%d d_stem_axis=%.1f mm r_soil=%.1f "
            "pot=%.2f/%.2f soil=%.3f nb=%d leaves=%d bins_z=[%.3f]\n",
            i, soil_surface::to_string(r.det.status), r.det.reason.c_str(), e.method.c_str(), dz,
            stem, 1e3 * (e.target.head<2>() - r.truth.stem_xy).norm(), 1e3 * r.truth.soil_radius_m,
            s.pot.top_diameter_m, s.pot.height_m, s.soil_surface_height_m, s.neighbour,
            s.plant.leaves, r.det.bins.empty() ? 0.0 : r.det.bins.back().z_lo);
      }
    }
    paper.push_back(assess(r.det, r.det.paper, r.truth, s));
    rim.push_back(assess(r.det, r.det.improved.valid ? r.det.improved : r.det.paper, r.truth, s));
    if (paper.back().ok) g_scatter.paper_mm.emplace_back(paper.back().dx, paper.back().dy);
    if (rim.back().ok) g_scatter.rim_mm.emplace_back(rim.back().dx, rim.back().dy);
    for (const auto& t : r.det.timings) {
      for (int k = 0; k < 8; ++k)
        if (t.stage == stages[k]) stage_ms[k].push_back(t.ms);
    }
  }
  std::printf("## Sweep: %d random scenes, %s (seed %llu)\n\n", scenes,
              noise ? "D435 noise" : "no noise", static_cast<unsigned long long>(seed));
  std::printf(
      "Pot top 16-26 cm, height 14-24 cm, soil 45-85 %% of the height, pot +-2 cm, 10 %%"
      " without plant, 2-14 leaves, 30 %% with a neighbour, camera 0.48-0.62 m at "
      "50-70 deg elevation, +-20 deg azimuth.\n\n");
  std::printf(
      "| method | success | centre x p50/p95 | centre y p50/p95 | centre z p50/p95 | "
      "y_min p50/p95 | target on wall | target < 2 cm from stem | wrong layer (|dz| > 5 mm) |\n"
      "|---|---|---|---|---|---|---|---|---|\n");
  for (const auto* set : {&paper, &rim}) {
    std::vector<double> ax, ay, az, am;
    int ok = 0, wall = 0, stem = 0, gross = 0;
    for (const auto& x : *set) {
      if (!x.ok) continue;
      ++ok;
      ax.push_back(std::abs(x.dx));
      ay.push_back(std::abs(x.dy));
      az.push_back(std::abs(x.dz));
      am.push_back(std::abs(x.dymin));
      wall += x.wall;
      stem += x.stem;
      gross += std::abs(x.dz) > 5.0;
    }
    std::printf(
        "| %s | %.1f %% | %.1f / %.1f | %.1f / %.1f | %.2f / %.2f | %.1f / %.1f | %d | %d | %d |\n",
        set == &paper ? "paper (median, min y)" : "rim circle (ours)", 100.0 * ok / scenes,
        pct(ax, 0.5), pct(ax, 0.95), pct(ay, 0.5), pct(ay, 0.95), pct(az, 0.5), pct(az, 0.95),
        pct(am, 0.5), pct(am, 0.95), wall, stem, gross);
  }
  std::printf(
      "\nErrors in mm (absolute) over the successful scenes; success = plane found, "
      "estimate valid and a safe target (status ok for the pipeline: %d/%d).\n\n",
      status_ok, scenes);
  std::string hist;
  for (const auto& [k, v] : statuses)
    hist += (hist.empty() ? "" : ", ") + k + " " + std::to_string(v);
  std::printf(
      "Pipeline status: %s. Status ok with an unsafe target (on the wall, < 2 cm from the stem "
      "or |dz| > 5 mm): %d.\n\n",
      hist.c_str(), ok_unsafe);
  std::printf(
      "Pipeline time per frame on these scenes (ms, one thread, this machine):\n\n"
      "| stage | p50 | p95 |\n|---|---|---|\n");
  for (int k = 0; k < 8; ++k) {
    std::printf("| %s | %.2f | %.2f |\n", stages[k], pct(stage_ms[k], 0.5), pct(stage_ms[k], 0.95));
  }
  std::printf("\n");
  return 0;
}

/// Fig. 2 and Fig. 4 of the paper for our scenes: docs/perception-bins.png and
/// docs/perception-estimates.png (the scatter from a sweep of `scenes`).
int figures(const std::string& dir, int scenes, std::uint64_t seed) {
  camera::SceneParams s;  // the Table I scene
  s.seed = 7;
  const auto truth = camera::SimRenderer::truth(s);
  const Eigen::Vector3d look(s.pot_center.x(), s.pot_center.y(), truth.soil_center.z());
  std::mt19937_64 rng(seed);
  const auto T = random_view(rng, look);
  camera::NoiseParams n;
  const camera::SimRenderer r(camera::Intrinsics::d435(640, 480), n);
  const auto f = r.render(s, T, 100);
  const auto view =
      soil_surface::CloudView::from_points(f.cloud.xyz, f.cloud.width, f.cloud.height);
  const soil_surface::PipelineSettings ps;
  const soil_surface::SoilSurfacePipeline pipe{ps};
  const soil_surface::PotContext pot{s.table_z, s.pot.height_m, s.pot.top_diameter_m};
  const auto det = pipe.detect(view, T, pot);
  auto cs = ps.crop;
  cs.table_z = s.table_z;
  cs.pot_height_m = s.pot.height_m;
  const auto cropped = soil_surface::CropFilter(cs).apply(view, T);
  const auto filtered = soil_surface::OctreeFilter(ps.octree).apply(cropped.points);
  perception_eval::BinsFigure bf;
  const double z_top = s.table_z + s.pot.height_m;
  for (const auto& p : filtered.kept) {
    if (p.z() < z_top - ps.bins.below_top_m) bf.points.push_back(p);
  }
  bf.bins = det.bins;
  bf.true_soil_z = truth.soil_center.z();
  bf.rim_z = z_top;
  bf.table_z = s.table_z;
  const std::string bins_png = dir + "/perception-bins.png";
  const bool ok1 = perception_eval::write_bins_png(bins_png, bf);

  perception_eval::TopViewFigure tv;
  for (const auto& p : cropped.points) {
    const bool soil = std::abs(soil_surface::plane_distance(det.plane, p.cast<double>())) <=
                      ps.plane.distance_threshold_m;
    (soil ? tv.soil : tv.other).push_back(p);
  }
  tv.true_center = truth.soil_center.head<2>();
  tv.true_radius = truth.soil_radius_m;
  tv.true_gmin_y = truth.g_min.y();
  tv.paper_center = det.paper.center.head<2>();
  tv.paper_gmin_y = det.paper.g_min.y();
  tv.rim_center = det.improved.center.head<2>();
  tv.rim_radius = det.improved.soil_radius_m;
  tv.rim_gmin_y = det.improved.g_min.y();
  tv.target = det.target.head<2>();
  g_scatter = {};
  sweep(scenes, seed, true);
  const std::string est_png = dir + "/perception-estimates.png";
  const bool ok2 = perception_eval::write_estimates_png(est_png, tv, g_scatter);
  std::printf("figures: %s %s, %s %s (status of the shown scene: %s)\n", bins_png.c_str(),
              ok1 ? "written" : "FAILED", est_png.c_str(), ok2 ? "written" : "FAILED",
              soil_surface::to_string(det.status));
  return ok1 && ok2 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string mode = argc > 1 ? argv[1] : "all";
  int n = -1;
  std::uint64_t seed = 42;
  for (int i = 2; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--views") || !std::strcmp(argv[i], "--scenes"))
      n = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--seed")) seed = std::strtoull(argv[i + 1], nullptr, 10);
  }
  if (mode == "table1" || mode == "all") table1(n > 0 ? n : 10, seed);
  if (mode == "sweep" || mode == "all") {
    sweep(n > 0 ? n : 200, seed, true);
  }
  if (mode == "sweep-clean") sweep(n > 0 ? n : 200, seed, false);
  if (mode == "figures") {
    std::string dir = "docs";
    for (int i = 2; i + 1 < argc; i += 2) {
      if (!std::strcmp(argv[i], "--out")) dir = argv[i + 1];
    }
    return figures(dir, n > 0 ? n : 200, seed);
  }
  return 0;
}
