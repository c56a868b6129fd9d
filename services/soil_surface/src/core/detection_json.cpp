#include "iwm/soil_surface/detection_json.hpp"

#include <cmath>

namespace iwm::soil_surface {

namespace {
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }
nlohmann::json vec(const Eigen::Vector3d& v) {
  return nlohmann::json::array({num(v.x()), num(v.y()), num(v.z())});
}
nlohmann::json estimate(const SurfaceEstimate& e) {
  return {{"valid", e.valid},
          {"method", e.method},
          {"center", vec(e.center)},
          {"g_min", vec(e.g_min)},
          {"target", vec(e.target)},
          {"target_safe", e.target_safe},
          {"target_reason", e.target_reason},
          {"soil_radius_m", num(e.soil_radius_m)},
          {"rim_radius_m", num(e.rim_radius_m)},
          {"rim_points", e.rim_points}};
}
}  // namespace

nlohmann::json to_json(const Detection& d) {
  nlohmann::json timings = nlohmann::json::object();
  for (const auto& t : d.timings) timings[t.stage] = t.ms;
  return {{"status", to_string(d.status)},
          {"reason", d.reason},
          {"method", d.method},
          {"center", vec(d.center)},
          {"g_min", vec(d.g_min)},
          {"target", vec(d.target)},
          {"approach_yaw_deg", num(d.approach_yaw_rad * 180.0 / M_PI)},
          {"plane", nlohmann::json::array(
                        {num(d.plane[0]), num(d.plane[1]), num(d.plane[2]), num(d.plane[3])})},
          {"inliers", d.inliers},
          {"residual_m", num(d.residual_m)},
          {"tilt_deg", num(d.tilt_deg)},
          {"timings_ms", timings},
          {"paper", estimate(d.paper)},
          {"improved", estimate(d.improved)},
          {"appearance",
           {{"pixels", d.appearance.pixels},
            {"lightness", num(d.appearance.lightness)},
            {"chroma", num(d.appearance.chroma)},
            {"texture", num(d.appearance.texture)},
            {"reference_lightness", num(d.appearance.reference_lightness)}}},
          {"points",
           {{"input", d.input_points},
            {"finite", d.finite_points},
            {"cropped", d.cropped_points},
            {"filtered", d.filtered_points},
            {"segmented", d.segmented_points}}}};
}

}  // namespace iwm::soil_surface
