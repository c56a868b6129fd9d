#include "render_command.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>
#include <vector>

#include "iwm/camera/cloud_io.hpp"
#include "iwm/camera/sim_renderer.hpp"

namespace iwm::camera {

namespace {
nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
}  // namespace

int render_command(const RenderArgs& a, const CameraConfig& cfg, const common::Workstation& ws,
                   std::ostream& out, std::ostream& err) {
  SceneParams scene = cfg.scene;
  scene.seed = a.seed;
  if (a.no_plant) scene.plant.enabled = false;
  if (a.neighbour) scene.neighbour = true;
  if (a.soil_height >= 0.0) {
    if (a.soil_height >= scene.pot.height_m) {
      err << "--soil-height must be below the pot height " << scene.pot.height_m << "\n";
      return 2;
    }
    scene.soil_surface_height_m = a.soil_height;
  }
  if (a.wetness >= 0.0) scene.wetness = std::min(1.0, a.wetness);
  Eigen::Isometry3d T = common::look_at(ws.observe_camera_position, ws.observe_look_at);
  if (!a.camera_pose.empty()) {
    std::string s = a.camera_pose;
    for (char& c : s) {
      if (c == ',') c = ' ';
    }
    std::istringstream is(s);
    std::vector<double> v;
    for (double x; is >> x;) v.push_back(x);
    if (v.size() != 16 || !is.eof()) {
      err << "--camera-pose needs 16 numbers\n";
      return 2;
    }
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) T.matrix()(r, c) = v[static_cast<std::size_t>(4 * r + c)];
    const Eigen::Matrix3d R = T.linear();
    if (!T.matrix().allFinite() ||
        (R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-4) {
      err << "--camera-pose is not a rigid transform\n";
      return 2;
    }
  }
  NoiseParams noise = cfg.noise;
  if (a.no_noise) noise.enabled = false;
  const SimRenderer renderer(cfg.intrinsics, noise);
  Frame f = renderer.render(scene, T, a.frame_seed);
  if (a.base_frame) {
    for (auto& p : f.cloud.xyz) {
      if (std::isfinite(p.z())) p = (T.cast<float>() * p);
    }
  }
  try {
    save_pcd(a.out_file, f.cloud, a.ascii);
  } catch (const std::exception& e) {
    err << e.what() << "\n";
    return 2;
  }
  const Eigen::Matrix4d M = (a.base_frame ? Eigen::Isometry3d::Identity() : T).matrix();
  std::ostringstream pose;
  pose.precision(9);
  for (int i = 0; i < 16; ++i) pose << (i ? " " : "") << M(i / 4, i % 4);
  const auto& t = *f.truth;
  nlohmann::json j = {{"out", a.out_file},
                      {"camera_pose", pose.str()},
                      {"table_z", scene.table_z},
                      {"pot_height", scene.pot.height_m},
                      {"pot_top_diameter", scene.pot.top_diameter_m},
                      {"truth",
                       {{"soil_center", vec(t.soil_center)},
                        {"g_min", vec(t.g_min)},
                        {"soil_radius_m", t.soil_radius_m},
                        {"rim_z_m", t.rim_z_m},
                        {"stem_xy", {t.stem_xy.x(), t.stem_xy.y()}},
                        {"wetness", t.wetness}}}};
  if (!std::isfinite(t.stem_xy.x())) j["truth"]["stem_xy"] = nullptr;
  if (a.json) {
    out << j.dump() << "\n";
  } else {
    out << "wrote " << a.out_file << "\ncamera pose: " << pose.str() << "\n";
  }
  return 0;
}

}  // namespace iwm::camera
