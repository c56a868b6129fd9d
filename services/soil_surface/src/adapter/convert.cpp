#include "convert.hpp"

#include <cmath>

namespace iwm::soil_surface {

CloudMsgView view_of(const msg::PointCloud& m) {
  CloudMsgView out;
  if (m.is_bigendian()) {
    out.error = "big-endian clouds are not supported";
    return out;
  }
  bool found[3] = {false, false, false};
  std::uint32_t off[3] = {0, 0, 0};
  const char* names[3] = {"x", "y", "z"};
  for (const auto& f : m.fields()) {
    for (int k = 0; k < 3; ++k) {
      if (f.name() != names[k]) continue;
      if (f.datatype() != msg::POINT_FIELD_FLOAT32 || f.count() != 1) {
        out.error = std::string("field ") + names[k] + " is not one float32";
        return out;
      }
      found[k] = true;
      off[k] = f.offset();
    }
  }
  if (!found[0] || !found[1] || !found[2]) {
    out.error = "cloud lacks an x, y or z field";
    return out;
  }
  out.view.data = m.data().data();
  out.view.size_bytes = m.data().size();
  out.view.width = m.width();
  out.view.height = m.height();
  out.view.point_step = m.point_step();
  out.view.row_step = m.row_step();
  out.view.x_offset = off[0];
  out.view.y_offset = off[1];
  out.view.z_offset = off[2];
  out.error = out.view.check();
  return out;
}

ImageMsgView view_of(const msg::Image& m) {
  ImageMsgView out;
  if (m.encoding() != "rgb8") {
    out.error = "image encoding '" + m.encoding() + "' is not rgb8";
    return out;
  }
  out.view.data = m.data().data();
  out.view.size_bytes = m.data().size();
  out.view.width = m.width();
  out.view.height = m.height();
  out.view.step = m.step();
  out.error = out.view.check();
  return out;
}

namespace {
msg::Vector3 v3(const Eigen::Vector3d& v) {
  msg::Vector3 m;
  m.x(v.x());
  m.y(v.y());
  m.z(v.z());
  return m;
}
}  // namespace

msg::SoilSurface to_msg(const Detection& d, const std::string& container_id,
                        const std::string& request_id) {
  msg::SoilSurface m;
  m.container_id(container_id);
  m.request_id(request_id);
  m.status(to_string(d.status));
  m.reason(d.reason.empty() ? std::string() : d.reason);
  m.center(v3(d.center));
  m.g_min(v3(d.g_min));
  m.target(v3(d.target));
  m.approach_yaw_rad(d.approach_yaw_rad);
  for (int i = 0; i < 4; ++i) m.plane()[static_cast<std::size_t>(i)] = d.plane[i];
  m.inliers(static_cast<std::uint32_t>(d.inliers));
  m.residual_m(d.residual_m);
  m.tilt_deg(d.tilt_deg);
  for (const auto& t : d.timings) {
    msg::StageTiming st;
    st.stage(t.stage);
    st.ms(t.ms);
    m.timings().push_back(st);
  }
  m.soil_pixels(static_cast<std::uint32_t>(d.appearance.pixels));
  m.soil_lightness(d.appearance.lightness);
  m.soil_chroma(d.appearance.chroma);
  m.reference_lightness(d.appearance.reference_lightness);
  m.soil_texture(d.appearance.texture);
  return m;
}

}  // namespace iwm::soil_surface
