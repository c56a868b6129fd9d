#include "convert.hpp"

#include <cmath>
#include <cstring>

#include "iwm/dds/convert.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm::camera {

namespace {
msg::PointField field(const char* name, std::uint32_t offset) {
  msg::PointField f;
  f.name(name);
  f.offset(offset);
  f.datatype(msg::POINT_FIELD_FLOAT32);
  f.count(1);
  return f;
}
}  // namespace

msg::PointCloud to_cloud_msg(const Frame& f) {
  msg::PointCloud m;
  const auto& c = f.cloud;
  m.width(c.width);
  m.height(c.height);
  m.fields({field("x", 0), field("y", 4), field("z", 8), field("rgb", 12)});
  m.is_bigendian(false);
  constexpr std::uint32_t kStep = 16;
  m.point_step(kStep);
  m.row_step(kStep * c.width);
  auto& data = m.data();
  data.resize(static_cast<std::size_t>(kStep) * c.size());
  bool dense = true;
  for (std::size_t i = 0; i < c.size(); ++i) {
    std::uint8_t* p = data.data() + i * kStep;
    std::memcpy(p, c.xyz[i].data(), 12);
    dense = dense && std::isfinite(c.xyz[i].z());
    const std::uint32_t rgb = c.has_rgb()
                                  ? (static_cast<std::uint32_t>(c.rgb[i][0]) << 16) |
                                        (static_cast<std::uint32_t>(c.rgb[i][1]) << 8) | c.rgb[i][2]
                                  : 0u;
    std::memcpy(p + 12, &rgb, 4);
  }
  m.is_dense(dense);
  m.T_base_camera(dds::to_msg(f.T_base_camera));
  return m;
}

msg::Image to_image_msg(const Frame& f) {
  msg::Image m;
  const auto& c = f.cloud;
  m.width(c.width);
  m.height(c.height);
  m.encoding("rgb8");
  m.is_bigendian(false);
  m.step(3 * c.width);
  auto& data = m.data();
  data.assign(static_cast<std::size_t>(3) * c.size(), 0);
  if (c.has_rgb()) std::memcpy(data.data(), c.rgb.data(), data.size());
  return m;
}

std::string bounds_error(const msg::PointCloud& cloud, const msg::Image& image) {
  using CloudType = dds::PubSubOf<msg::PointCloud>::type;
  using ImageType = dds::PubSubOf<msg::Image>::type;
  if (cloud.data().size() > dds::kMaxPointCloudDataBytes) {
    return "cloud of " + std::to_string(cloud.width()) + "x" + std::to_string(cloud.height()) +
           " points has " + std::to_string(cloud.data().size()) + " bytes, more than the " +
           std::to_string(dds::kMaxPointCloudDataBytes) +
           " its topic carries; downsample it or use a smaller depth mode";
  }
  if (image.data().size() > dds::kMaxImageDataBytes) {
    return "image has " + std::to_string(image.data().size()) + " bytes, more than the " +
           std::to_string(dds::kMaxImageDataBytes) + " its topic carries";
  }
  // 4 bytes of CDR encapsulation on top of the members.
  if (msg::PointCloud::getCdrSerializedSize(cloud) + 4 > CloudType::kMaxSerializedBytes ||
      msg::Image::getCdrSerializedSize(image) + 4 > ImageType::kMaxSerializedBytes) {
    return "ids, point fields and joint positions of the frame exceed the " +
           std::to_string(dds::kStreamMetadataBytes) + " bytes its topics allow";
  }
  return {};
}

msg::CameraInfo to_info_msg(const Intrinsics& k, const Eigen::Isometry3d& T_flange_camera,
                            const std::string& camera_id) {
  msg::CameraInfo m;
  m.camera_id(camera_id);
  m.width(k.width);
  m.height(k.height);
  m.fx(k.fx);
  m.fy(k.fy);
  m.cx(k.cx);
  m.cy(k.cy);
  m.distortion_model("none");
  m.T_flange_camera(dds::to_msg(T_flange_camera));
  m.depth_min_m(k.depth_min_m);
  m.depth_max_m(k.depth_max_m);
  return m;
}

std::string scene_from_truth(const msg::SimTruth& t, SceneParams& s) {
  ContainerScene c;
  c.pot_height_m = t.pot_height_m();
  c.pot_top_diameter_m = t.pot_top_diameter_m();
  c.pot_bottom_diameter_m = t.pot_bottom_diameter_m();
  c.soil_surface_height_m = t.soil_surface_height_m();
  c.vwc = t.vwc();
  c.field_capacity = t.field_capacity();
  c.wilting_point = t.wilting_point();
  c.soil_reflectance = t.soil_reflectance();
  c.light_gain = t.light_gain();
  c.seed = t.seed();
  c.leaf_area_m2 = t.leaf_area_m2();
  c.plant_height_m = t.plant_height_m();
  return apply_container(c, s);
}

}  // namespace iwm::camera
