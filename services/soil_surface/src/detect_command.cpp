#include "detect_command.hpp"

#include <cmath>
#include <iomanip>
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

}  // namespace

int detect_command(const DetectArgs& a, PipelineSettings settings, std::ostream& out,
                   std::ostream& err) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (!a.camera_pose.empty()) {
    std::vector<double> v;
    if (!parse_numbers(a.camera_pose, v) || v.size() != 16) {
      return fail("--camera-pose needs 16 finite numbers (row-major 4x4)", a.json, out, err);
    }
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = v[static_cast<std::size_t>(4 * r + c)];
    if (!is_rigid(M)) return fail("--camera-pose is not a rigid transform", a.json, out, err);
    T.matrix() = M;
  }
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
  camera::OrganizedCloud cloud;
  try {
    cloud = camera::load_cloud(a.cloud_file);
  } catch (const std::exception& e) {
    return fail(e.what(), a.json, out, err);
  }
  const SoilSurfacePipeline pipeline(settings);
  PotContext pot;
  pot.table_z = a.table_z;
  pot.pot_height_m = a.pot_height;
  pot.pot_top_diameter_m = a.pot_diameter;
  RgbView rgb{reinterpret_cast<const std::uint8_t*>(cloud.rgb.data()), cloud.rgb.size() * 3,
              cloud.width, cloud.height, 0};
  const Detection d = pipeline.detect(CloudView::from_points(cloud.xyz, cloud.width, cloud.height),
                                      T, pot, cloud.has_rgb() ? &rgb : nullptr);
  if (a.json) {
    out << to_json(d).dump() << "\n";
  } else {
    out << std::fixed << std::setprecision(4) << "status " << to_string(d.status)
        << (d.reason.empty() ? "" : " (" + d.reason + ")") << "\n"
        << "center " << d.center.transpose() << "\n"
        << "g_min  " << d.g_min.transpose() << "\n"
        << "target " << d.target.transpose() << "\n"
        << "plane  " << d.plane.transpose() << "  inliers " << d.inliers << "\n";
    for (const auto& t : d.timings) out << "  " << t.stage << " " << t.ms << " ms\n";
  }
  if (d.status == Status::Ok) return 0;
  return d.status == Status::BadInput ? 2 : 3;
}

}  // namespace iwm::soil_surface
