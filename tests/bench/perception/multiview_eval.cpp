// Multi-view perception against the renderer's truth (issue 13, item 8):
//   multiview_eval [--scenes 200] [--views 3] [--seed S] [--config config/iwm.yaml]
//                  [--octomap FILE.bt] [--csv FILE]
// Scenes with a canopy from sparse to closed; each rendered (D435 noise) from the views the
// arm's view planner gives; one view (today's pipeline, and the same view with the map
// deciding) against K views. Prints markdown; errors against the renderer's truth.
#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "bench_util.hpp"
#include "iwm/arm/views.hpp"
#include "iwm/camera/sim_renderer.hpp"
#include "iwm/common/workstation.hpp"
#include "iwm/soil_surface/multiview.hpp"
#include "iwm/soil_surface/soil_surface_config.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

using namespace iwm;
using iwm::bench::pct;

namespace {

/// One map drawn as voxels seen from the side and above the robot (isometric, far voxels first):
/// plant green, soil brown, pot and table grey; the chosen target's probe path in red.
void draw_map(const soil_surface::MultiViewDetection& m, const std::string& path, double soil_z,
              double pot_top_z) {
  const auto& map = *m.map;
  const double r = map.settings().resolution_m;
  const Eigen::Vector3d lo = map.box_lo(), hi = map.box_hi();
  const int W = 900, H = 700;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  // View from azimuth -60 deg (the robot's side, to the left), 35 deg above.
  const double az = -60.0 * M_PI / 180.0, el = 35.0 * M_PI / 180.0;
  const Eigen::Vector3d c = 0.5 * (lo + hi);
  const Eigen::Vector3d fwd(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), -std::sin(el));
  const Eigen::Vector3d right = fwd.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d up = right.cross(fwd);
  const double scale = 1900.0;  // px per m
  auto project = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d d = p - c;
    return cv::Point2d(W / 2 + scale * d.dot(right), H / 2 - scale * d.dot(up) + 40);
  };
  struct V {
    double depth;
    Eigen::Vector3d p;
    cv::Scalar colour;
  };
  std::vector<V> vs;
  for (double z = lo.z() + 0.5 * r; z < hi.z(); z += r) {
    for (double y = lo.y() + 0.5 * r; y < hi.y(); y += r) {
      for (double x = lo.x() + 0.5 * r; x < hi.x(); x += r) {
        const Eigen::Vector3f q(x, y, z);
        if (map.cell(q) != soil_surface::OccupancyMap::Cell::Occupied) continue;
        const Eigen::Vector3d p(x, y, z);
        const double rad = (p.head<2>() - c.head<2>()).norm();
        cv::Scalar col(150, 150, 150);                                       // pot, table
        if (z > soil_z + 0.015 && (rad < 0.09 || z > pot_top_z + 0.01)) col = cv::Scalar(60, 170, 40);  // plant (BGR)
        else if (std::abs(z - soil_z) < 0.012 && rad < 0.085) col = cv::Scalar(40, 80, 130);  // soil
        const double shade = 0.75 + 0.25 * (z - lo.z()) / (hi.z() - lo.z());
        vs.push_back({(p - c).dot(fwd), p, col * shade});
      }
    }
  }
  std::sort(vs.begin(), vs.end(), [](const V& a, const V& b) { return a.depth > b.depth; });
  const int s = std::max(2, static_cast<int>(std::lround(scale * r * 0.9)));
  for (const auto& v : vs) {
    const cv::Point2d q = project(v.p);
    cv::rectangle(img, cv::Point(q.x - s / 2, q.y - s / 2), cv::Point(q.x + s / 2, q.y + s / 2),
                  v.colour, cv::FILLED);
  }
  if (m.detection.target.allFinite()) {
    const Eigen::Vector3d t = m.detection.target;
    cv::line(img, project(t), project(t + Eigen::Vector3d(0, 0, 0.3)), cv::Scalar(0, 0, 220), 3);
  }
  char text[256];
  std::snprintf(text, sizeof text,
                "OctoMap 5 mm, %zu views: soil seen %.2f, canopy height %.0f mm, cover %.2f, "
                "clearance %.1f mm (%s)",
                m.views.size(), m.soil_seen_frac, 1e3 * m.canopy.height_m, m.canopy.cover_frac,
                1e3 * m.clearance_m, soil_surface::to_string(m.detection.status));
  cv::putText(img, text, cv::Point(15, 25), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::putText(img, "green: plant, brown: soil, grey: pot and table, red: the probe's path",
              cv::Point(15, 48), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(60, 60, 60), 1,
              cv::LINE_AA);
  cv::imwrite(path, img);
}

struct Args {
  int scenes = 200;
  int views = 3;
  std::uint64_t seed = 1;
  std::string config;
  std::string octomap;
  std::string csv;
  std::string png;  ///< a picture of one scene's map (the middle scene's)
  double body_radius = -1.0, tool_length = -1.0, edge_filter = -1.0;
  bool no_camera = false;  ///< leave the camera body out of the swept volume
  bool fixed_yaw = false;  ///< only the first approach yaw (0)
  bool default_plant = false;  ///< the camera's default plant (the graph's) in every scene
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto val = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", k.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (k == "--scenes") a.scenes = std::atoi(val().c_str());
    else if (k == "--views") a.views = std::atoi(val().c_str());
    else if (k == "--seed") a.seed = std::strtoull(val().c_str(), nullptr, 10);
    else if (k == "--config") a.config = val();
    else if (k == "--octomap") a.octomap = val();
    else if (k == "--csv") a.csv = val();
    else if (k == "--png") a.png = val();
    else if (k == "--default-plant") a.default_plant = true;
    else if (k == "--body-radius") a.body_radius = std::atof(val().c_str());
    else if (k == "--tool-length") a.tool_length = std::atof(val().c_str());
    else if (k == "--edge-filter") a.edge_filter = std::atof(val().c_str());
    else if (k == "--no-camera") a.no_camera = true;
    else if (k == "--fixed-yaw") a.fixed_yaw = true;
    else if (k == "--help" || k == "-h") {
      std::printf(
          "multiview_eval [--scenes N] [--views K] [--seed S] [--config FILE] [--octomap FILE.bt] "
          "[--csv FILE] [--png FILE] [--body-radius M] [--tool-length M] [--edge-filter M] [--default-plant] "
          "[--no-camera] [--fixed-yaw]\n  single view against K views on scenes with a canopy from sparse to "
          "closed; markdown on stdout. The occupancy settings are the config's "
          "soil_surface.occupancy (the shipped ones without --config); --no-camera leaves the "
          "camera body out, --fixed-yaw tries only the first approach yaw.\n");
      std::exit(0);
    } else {
      std::fprintf(stderr, "unknown option %s (--help)\n", k.c_str());
      std::exit(2);
    }
  }
  if (a.scenes < 1 || a.views < 1 || a.views > 8) {
    std::fprintf(stderr, "--scenes >= 1 and --views in 1..8\n");
    std::exit(2);
  }
  return a;
}

/// How the truth judges a target: does the probe (from the soil up), the flange body (from
/// tool length above the insertion depth up) or the camera beside it (its stadium at the
/// path's yaw, from its lowest point up) meet the plant?
struct PathTruth {
  double probe_clear = INFINITY, body_clear = INFINITY, camera_clear = INFINITY;  // m beyond
  bool meets_probe() const { return probe_clear < 0.0; }
  bool meets_camera() const { return camera_clear < 0.0; }
  bool meets() const { return probe_clear < 0.0 || body_clear < 0.0 || camera_clear < 0.0; }
};

/// `judge_camera`: the camera body the truth holds the path to (the shipped one, also when the
/// planner was run without it).
PathTruth judge(const std::vector<Eigen::Vector3d>& plant, const soil_surface::OccupancySettings& o,
                const soil_surface::OccupancySettings& judge_camera, const Eigen::Vector3d& target,
                double yaw_rad, double soil_z) {
  PathTruth t;
  if (!target.allFinite()) return t;
  t.probe_clear = camera::PlantTruth::horizontal_clearance(plant, target.head<2>(), soil_z + 0.002,
                                                           1e9) -
                  o.probe_radius_m;
  const double z_tip = soil_z - o.insertion_depth_m;
  t.body_clear = camera::PlantTruth::horizontal_clearance(plant, target.head<2>(),
                                                          z_tip + o.tool_length_m, 1e9) -
                 o.body_radius_m;
  const auto& c = judge_camera;
  if (c.camera_radius_m > 0.0) {
    const Eigen::Rotation2Dd rot(yaw_rad);
    const Eigen::Vector2d a = target.head<2>() + rot * c.camera_a;
    const Eigen::Vector2d b = target.head<2>() + rot * c.camera_b;
    for (int k = 0; k <= 45; ++k) {  // every 2 mm along the 9 cm camera
      const Eigen::Vector2d p = a + (b - a) * (k / 45.0);
      t.camera_clear = std::min(
          t.camera_clear, camera::PlantTruth::horizontal_clearance(
                              plant, p, z_tip + c.camera_bottom_m, 1e9) - c.camera_radius_m);
    }
  }
  return t;
}

struct Row {
  double cover_true = 0;
  // single view (today), single view with the map deciding, K views
  std::string st1, st1m, stk;
  double seen1 = 0, seenk = 0;
  double c1 = NAN, ck = NAN, y1 = NAN, yk = NAN;  // centre / y_min error, mm
  bool ok1 = false, ok1m = false, okk = false;
  PathTruth p1, p1m, pk;
  double clear_k = NAN;
  double yaw_k = NAN;  ///< deg, K views' path
  double height_true = 0, height_k = NAN, cover_k = NAN, vol_true = 0, vol_k = NAN;
  double insert_ms = 0, total_ms = 0, single_ms = 0;
};

}  // namespace

int main(int argc, char** argv) {
  const Args a = parse(argc, argv);
  const std::string config =
      a.config.empty() ? std::string(IWM_SOURCE_DIR) + "/config/iwm.yaml" : a.config;
  const common::Workstation ws = common::load_workstation(config);
  arm::ViewPlanSettings vs;
  vs.views = a.views;
  std::string why;
  const auto planned = arm::plan_views(ws, arm::PandaKinematics{}, vs, &why);
  if (planned.empty()) {
    std::fprintf(stderr, "no views: %s\n", why.c_str());
    return 1;
  }
  std::fprintf(stderr, "views planned: %zu\n", planned.size());
  for (const auto& v : planned) {
    std::fprintf(stderr, "  azimuth %6.1f deg, elevation %4.1f deg, camera at %.3f %.3f %.3f\n",
                 v.azimuth_deg, v.elevation_deg, v.T_base_camera.translation().x(),
                 v.T_base_camera.translation().y(), v.T_base_camera.translation().z());
  }
  const camera::SimRenderer renderer(camera::Intrinsics::d435(640, 480), camera::NoiseParams{});
  soil_surface::PipelineSettings ps;
  ps.crop.pot_center = ws.pot_center;
  soil_surface::MultiViewSettings mv = soil_surface::multiview_settings_from(
      soil_surface::soil_surface_schema().load_file(config), ws);
  const soil_surface::OccupancySettings shipped_camera = mv.occupancy;
  if (a.no_camera) mv.occupancy.camera_radius_m = 0.0;
  if (a.fixed_yaw) mv.occupancy.approach_yaws_rad = {mv.occupancy.approach_yaws_rad.front()};
  if (a.body_radius >= 0.0) mv.occupancy.body_radius_m = a.body_radius;
  if (a.tool_length > 0.0) mv.occupancy.tool_length_m = a.tool_length;
  if (a.edge_filter >= 0.0) mv.occupancy.edge_filter_m = a.edge_filter;
  const soil_surface::MultiViewPerception multi(ps, mv);
  soil_surface::MultiViewSettings mv1 = mv;
  mv1.single_view_uses_map = true;
  const soil_surface::MultiViewPerception single_map(ps, mv1);
  const soil_surface::SoilSurfacePipeline& single = multi.pipeline();
  const auto& oc = mv.occupancy;

  std::mt19937_64 rng(a.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Row> rows;
  for (int n = 0; n < a.scenes; ++n) {
    camera::SceneParams s;
    s.pot_center = ws.pot_center + Eigen::Vector2d(0.01 * (u(rng) - 0.5), 0.01 * (u(rng) - 0.5));
    s.table_z = ws.table_z;
    s.seed = static_cast<std::uint32_t>(1000 + n);
    s.wetness = u(rng);
    // Sparse to closed: the canopy's density spread evenly over the scenes.
    const double g = (n + u(rng)) / a.scenes;
    s.plant.enabled = true;
    s.plant.leaves = static_cast<int>(std::lround(3 + 17 * g));
    s.plant.leaf_length_m = 0.045 + 0.065 * g;
    s.plant.leaf_width_m = 0.03 + 0.025 * g;
    s.plant.stem_height_m = 0.12 + 0.12 * g + 0.03 * u(rng);
    s.plant.leaf_height_min = 0.45 - 0.25 * g;
    if (a.default_plant) s.plant = camera::PlantParams{};
    const camera::SceneTruth truth = camera::SimRenderer::truth(s);
    const auto plant = truth.plant.sample();
    Row r;
    r.cover_true = camera::PlantTruth::cover_fraction(plant, s.pot_center, 0.5 * s.pot.top_diameter_m);
    r.height_true = truth.plant.top_z() - truth.soil_center.z();
    r.vol_true = truth.plant.volume_m3(truth.soil_center.z());

    std::vector<camera::Frame> frames;
    for (std::size_t v = 0; v < planned.size(); ++v) {
      frames.push_back(renderer.render(s, planned[v].T_base_camera, 17 + v));
    }
    std::vector<soil_surface::RgbView> rgbs;
    std::vector<soil_surface::ViewInput> views;
    rgbs.reserve(frames.size());
    for (const auto& f : frames) {
      const auto& c = f.cloud;
      rgbs.push_back({reinterpret_cast<const std::uint8_t*>(c.rgb.data()), c.rgb.size() * 3,
                      c.width, c.height, 0});
    }
    for (std::size_t v = 0; v < frames.size(); ++v) {
      const auto& c = frames[v].cloud;
      views.push_back({soil_surface::CloudView::from_points(c.xyz, c.width, c.height),
                       frames[v].T_base_camera, &rgbs[v]});
    }
    soil_surface::PotContext pot{s.table_z, s.pot.height_m, s.pot.top_diameter_m};
    pot.expected_center = ws.pot_center;
    const double soil_z = truth.soil_center.z();
    auto score = [&](const soil_surface::Detection& d, double& c_err, double& y_err) {
      if (!d.center.allFinite()) return;
      c_err = 1e3 * (d.center.head<2>() - truth.soil_center.head<2>()).norm();
      y_err = 1e3 * std::abs(d.g_min.y() - truth.g_min.y());
    };
    // Today's single view.
    const auto t1 = std::chrono::steady_clock::now();
    const auto d1 = single.detect(views[0].cloud, views[0].T_base_camera, pot, views[0].rgb);
    r.single_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
    r.st1 = soil_surface::to_string(d1.status);
    r.ok1 = d1.status == soil_surface::Status::Ok;
    score(d1, r.c1, r.y1);
    if (r.ok1) r.p1 = judge(plant, oc, shipped_camera, d1.target, 0.0, soil_z);
    // One view, the map deciding.
    const auto m1 = single_map.detect({views[0]}, pot);
    r.st1m = soil_surface::to_string(m1.detection.status);
    r.ok1m = m1.detection.status == soil_surface::Status::Ok;
    r.seen1 = m1.soil_seen_frac;
    if (r.ok1m) {
      r.p1m = judge(plant, oc, shipped_camera, m1.detection.target, m1.detection.approach_yaw_rad,
                    soil_z);
    }
    // K views.
    const auto mk = multi.detect(views, pot);
    r.stk = soil_surface::to_string(mk.detection.status);
    r.okk = mk.detection.status == soil_surface::Status::Ok;
    r.seenk = mk.soil_seen_frac;
    score(mk.detection, r.ck, r.yk);
    if (r.okk) {
      r.pk = judge(plant, oc, shipped_camera, mk.detection.target, mk.detection.approach_yaw_rad,
                   soil_z);
      r.yaw_k = mk.detection.approach_yaw_rad * 180.0 / M_PI;
    }
    r.clear_k = mk.clearance_m;
    r.height_k = mk.canopy.height_m;
    r.cover_k = mk.canopy.cover_frac;
    r.vol_k = mk.canopy.volume_m3;
    for (const auto& v : mk.views) r.insert_ms += v.insert.ms / mk.views.size();
    for (const auto& t : mk.timings) {
      if (t.stage == "total") r.total_ms = t.ms;
    }
    if (!a.png.empty() && n == a.scenes / 2 && mk.map) {
      draw_map(mk, a.png, soil_z, s.table_z + s.pot.height_m);
    }
    if (!a.octomap.empty() && n == a.scenes / 2 && mk.map) {
      std::string err;
      if (!mk.map->write_bt(a.octomap, &err)) std::fprintf(stderr, "%s\n", err.c_str());
    }
    rows.push_back(r);
    if ((n + 1) % 20 == 0) std::fprintf(stderr, "  %d / %d scenes\n", n + 1, a.scenes);
  }

  if (!a.csv.empty()) {
    std::ofstream f(a.csv);
    f << "cover_true,st1,st1m,stk,seen1,seenk,c1,ck,y1,yk,meets1,meets1m,meetsk,probe1,clear_k,"
         "height_true,height_k,cover_k,vol_true,vol_k,insert_ms,total_ms,yaw_k,camera_meets_k,"
         "camera_meets1\n";
    for (const auto& r : rows) {
      f << r.cover_true << "," << r.st1 << "," << r.st1m << "," << r.stk << "," << r.seen1 << ","
        << r.seenk << "," << r.c1 << "," << r.ck << "," << r.y1 << "," << r.yk << ","
        << (r.ok1 && r.p1.meets()) << "," << (r.ok1m && r.p1m.meets()) << ","
        << (r.okk && r.pk.meets()) << "," << (r.ok1 && r.p1.meets_probe()) << "," << r.clear_k
        << "," << r.height_true << "," << r.height_k << "," << r.cover_k << "," << r.vol_true
        << "," << r.vol_k << "," << r.insert_ms << "," << r.total_ms << "," << r.yaw_k << ","
        << (r.okk && r.pk.meets_camera()) << "," << (r.ok1 && r.p1.meets_camera()) << "\n";
    }
  }

  // Bands of true cover.
  struct Band {
    const char* name;
    double lo, hi;
  };
  const Band bands[] = {{"sparse (cover < 0.3)", 0.0, 0.3},
                        {"medium (0.3-0.6)", 0.3, 0.6},
                        {"closed (>= 0.6)", 0.6, 1.01},
                        {"all", 0.0, 1.01}};
  std::printf("| scenes | n | soil seen 1 / K | centre err p50 1 / K (mm) | y_min err p50 1 / K "
              "(mm) | ok 1 / 1+map / K | target meets plant: 1 (probe only) / 1+map / K | "
              "1+map none, K clear |\n|---|---|---|---|---|---|---|---|\n");
  for (const auto& b : bands) {
    std::vector<double> s1, sk, c1, ck, y1, yk;
    int n = 0, ok1 = 0, ok1m = 0, okk = 0, m1 = 0, m1p = 0, m1m = 0, mk = 0, rescued = 0;
    for (const auto& r : rows) {
      if (r.cover_true < b.lo || r.cover_true >= b.hi) continue;
      ++n;
      s1.push_back(r.seen1);
      sk.push_back(r.seenk);
      if (std::isfinite(r.c1)) c1.push_back(r.c1), y1.push_back(r.y1);
      if (std::isfinite(r.ck)) ck.push_back(r.ck), yk.push_back(r.yk);
      ok1 += r.ok1;
      ok1m += r.ok1m;
      okk += r.okk;
      m1 += r.ok1 && r.p1.meets();
      m1p += r.ok1 && r.p1.meets_probe();
      m1m += r.ok1m && r.p1m.meets();
      mk += r.okk && r.pk.meets();
      rescued += !r.ok1m && r.okk;
    }
    if (n == 0) continue;
    std::printf("| %s | %d | %.2f / %.2f | %.1f / %.1f | %.1f / %.1f | %d / %d / %d | %d (%d) / %d / %d | %d |\n",
                b.name, n, pct(s1, 0.5), pct(sk, 0.5), pct(c1, 0.5), pct(ck, 0.5), pct(y1, 0.5),
                pct(yk, 0.5), ok1, ok1m, okk, m1, m1p, m1m, mk, rescued);
  }
  int turned = 0, okk = 0, cam_k = 0, cam_1 = 0, ok1 = 0;
  for (const auto& r : rows) {
    okk += r.okk;
    ok1 += r.ok1;
    turned += r.okk && std::abs(r.yaw_k) > 1e-6;
    cam_k += r.okk && r.pk.meets_camera();
    cam_1 += r.ok1 && r.p1.meets_camera();
  }
  std::printf("\nThe camera beside the flange (%s, %zu yaw%s): K views' targets with the flange "
              "turned %d of %d; targets whose camera meets the true plant: K %d of %d, today's "
              "single view %d of %d.\n",
              oc.camera_radius_m > 0.0 ? "in the swept volume" : "left out of the planner",
              oc.approach_yaws_rad.size(), oc.approach_yaws_rad.size() == 1 ? "" : "s", turned,
              okk, cam_k, okk, cam_1, ok1);
  std::vector<double> ins, tot, one, dh, dc, dv;
  for (const auto& r : rows) {
    ins.push_back(r.insert_ms);
    tot.push_back(r.total_ms);
    one.push_back(r.single_ms);
    if (std::isfinite(r.height_k)) {
      dh.push_back(1e3 * std::abs(r.height_k - r.height_true));
      dc.push_back(std::abs(r.cover_k - r.cover_true));
      dv.push_back(r.vol_true > 0 ? r.vol_k / r.vol_true : NAN);
    }
  }
  std::printf("\nTime (one core): OctoMap insertion per view p50 %.1f ms, p95 %.1f ms; the whole "
              "K-view perception p50 %.1f ms, p95 %.1f ms; today's single view p50 %.1f ms.\n",
              pct(ins, 0.5), pct(ins, 0.95), pct(tot, 0.5), pct(tot, 0.95), pct(one, 0.5));
  std::printf("Canopy from the map against the truth: height |error| p50 %.1f mm, p95 %.1f mm; "
              "cover |error| p50 %.3f, p95 %.3f; volume map/true p50 %.2f.\n",
              pct(dh, 0.5), pct(dh, 0.95), pct(dc, 0.5), pct(dc, 0.95), pct(dv, 0.5));
  return 0;
}
