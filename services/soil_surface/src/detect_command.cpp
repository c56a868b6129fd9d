#include "detect_command.hpp"

#include <cmath>
#include <iomanip>
#include <optional>
#include <ostream>
#include <sstream>
#include <vector>

#include "iwm/camera/cloud_io.hpp"
#include "iwm/soil_surface/detection_json.hpp"

namespace iwm::soil_surface {

namespace {

/// Numbers separated by spaces and/or commas; false on anything else.
bool parse_numbers(const std::string& text, std::vector<double>& out) {
  std::string s = text;
  for (char& c : s) {
    if (c == ',') c = ' ';
  }
  std::istringstream is(s);
  std::string tok;
  while (is >> tok) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(tok, &used);
    } catch (const std::exception&) {
      return false;
    }
    if (used != tok.size() || !std::isfinite(v)) return false;
    out.push_back(v);
  }
  return true;
}

int fail(const std::string& reason, bool json, std::ostream& out, std::ostream& err) {
  Detection d;
  d.status = Status::BadInput;
  d.reason = reason;
  if (json) {
    out << to_json(d).dump() << "\n";
  } else {
    err << "bad_input: " << reason << "\n";
  }
  return 2;
}

std::optional<Eigen::Isometry3d> parse_pose(const std::string& text) {
  std::vector<double> v;
  if (!parse_numbers(text, v) || v.size() != 16) return std::nullopt;
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = v[static_cast<std::size_t>(4 * r + c)];
  if (!is_rigid(M)) return std::nullopt;
  Eigen::Isometry3d T;
  T.matrix() = M;
  return T;
}

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

}  // namespace

int detect_command(const DetectArgs& a, PipelineSettings settings, MultiViewSettings mv,
                   std::ostream& out, std::ostream& err) {
  if (a.cloud_files.empty()) return fail("--cloud is required", a.json, out, err);
  const bool base_frame = a.cloud_files.size() == 1 && a.camera_poses.empty();
  if (!base_frame && a.camera_poses.size() != a.cloud_files.size()) {
    return fail("each --cloud needs its --camera-pose (" + std::to_string(a.cloud_files.size()) +
                    " clouds, " + std::to_string(a.camera_poses.size()) + " poses)",
                a.json, out, err);
  }
  std::vector<Eigen::Isometry3d> poses;
  for (std::size_t i = 0; i < a.camera_poses.size(); ++i) {
    const auto T = parse_pose(a.camera_poses[i]);
    const std::string which = a.camera_poses.size() == 1 ? "" : " (view " + std::to_string(i) + ")";
    if (!T) {
      std::vector<double> v;
      const bool sixteen = parse_numbers(a.camera_poses[i], v) && v.size() == 16;
      return fail(sixteen ? "--camera-pose is not a rigid transform" + which
                          : "--camera-pose needs 16 finite numbers (row-major 4x4)" + which,
                  a.json, out, err);
    }
    poses.push_back(*T);
  }
  if (base_frame) poses.push_back(Eigen::Isometry3d::Identity());
  if (!a.reach.empty()) {
    std::vector<double> v;
    if (!parse_numbers(a.reach, v) || v.size() != 3 || !(v[0] < v[1])) {
      return fail("--reach needs XMIN,XMAX,YMAX with XMIN < XMAX", a.json, out, err);
    }
    settings.crop.x_min = v[0];
    settings.crop.x_max = v[1];
    settings.crop.y_max = v[2];
  }
  if (!std::isfinite(a.table_z) || !(a.pot_height > 0.0) || !std::isfinite(a.pot_height)) {
    return fail("--table-z must be finite and --pot-height > 0", a.json, out, err);
  }
  std::vector<camera::OrganizedCloud> clouds;
  for (std::size_t i = 0; i < a.cloud_files.size(); ++i) {
    try {
      clouds.push_back(camera::load_cloud(a.cloud_files[i]));
    } catch (const std::exception& e) {
      return fail(e.what(), a.json, out, err);
    }
  }
  if (!a.octomap.empty() && !mv.occupancy.enabled) {
    return fail("--octomap needs soil_surface.occupancy.enabled", a.json, out, err);
  }
  const MultiViewPerception perception(settings, mv);
  PotContext pot;
  pot.table_z = a.table_z;
  pot.pot_height_m = a.pot_height;
  pot.pot_top_diameter_m = a.pot_diameter;
  pot.expected_center = settings.crop.pot_center;
  std::vector<RgbView> rgb;
  rgb.reserve(clouds.size());
  std::vector<ViewInput> views;
  for (std::size_t i = 0; i < clouds.size(); ++i) {
    const auto& c = clouds[i];
    rgb.push_back({reinterpret_cast<const std::uint8_t*>(c.rgb.data()), c.rgb.size() * 3, c.width,
                   c.height, 0});
    views.push_back({CloudView::from_points(c.xyz, c.width, c.height), poses[i],
                     c.has_rgb() ? &rgb.back() : nullptr});
  }
  const MultiViewDetection m = perception.detect(views, pot);
  const Detection& d = m.detection;
  std::string octomap_error;
  if (!a.octomap.empty() && m.map && !m.map->write_bt(a.octomap, &octomap_error)) {
    return fail(octomap_error, a.json, out, err);
  }
  if (a.json) {
    nlohmann::json j = to_json(d);
    nlohmann::json vs = nlohmann::json::array();
    for (const auto& v : m.views) {
      vs.push_back({{"points", v.points},
                    {"flying", v.insert.flying},
                    {"endpoints", v.insert.endpoints},
                    {"rays", v.insert.rays},
                    {"soil_seen_frac", v.soil_seen_frac},
                    {"insert_ms", v.insert.ms}});
    }
    j["views"] = vs;
    j["soil_seen_frac"] = m.soil_seen_frac;
    j["clearance_m"] = m.map ? finite_or_null(m.clearance_m) : nlohmann::json();
    j["canopy"] = {{"height_m", m.canopy.height_m},
                   {"cover_frac", m.canopy.cover_frac},
                   {"volume_m3", m.canopy.volume_m3}};
    nlohmann::json mt;
    for (const auto& t : m.timings) mt[t.stage] = t.ms;
    j["views_timings_ms"] = mt;
    if (!a.octomap.empty() && m.map) {
      j["octomap"] = {{"file", a.octomap},
                      {"resolution_m", mv.occupancy.resolution_m},
                      {"frame_id", "base"},
                      {"leaves", m.map->leaf_count()}};
    }
    out << j.dump() << "\n";
  } else {
    out << std::fixed << std::setprecision(4) << "status " << to_string(d.status)
        << (d.reason.empty() ? "" : " (" + d.reason + ")") << "\n"
        << "center " << d.center.transpose() << "\n"
        << "g_min  " << d.g_min.transpose() << "\n"
        << "target " << d.target.transpose() << "\n"
        << "plane  " << d.plane.transpose() << "  inliers " << d.inliers << "\n"
        << "views  " << m.views.size() << ", soil seen " << m.soil_seen_frac << ", clearance "
        << m.clearance_m << " m\n"
        << "canopy height " << m.canopy.height_m << " m, cover " << m.canopy.cover_frac
        << ", volume " << m.canopy.volume_m3 << " m3\n";
    for (const auto& t : d.timings) out << "  " << t.stage << " " << t.ms << " ms\n";
    for (const auto& t : m.timings) out << "  views." << t.stage << " " << t.ms << " ms\n";
    if (!a.octomap.empty()) out << "octomap written to " << a.octomap << "\n";
  }
  if (d.status == Status::Ok) return 0;
  return d.status == Status::BadInput ? 2 : 3;
}

}  // namespace iwm::soil_surface
