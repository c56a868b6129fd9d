// Writes serialized PointCloud payloads (CDR, as on the wire) into a directory: the seeds of
// pointcloud_fuzz. A valid organised xyz+rgb cloud, an unorganised one and an empty one.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>

#include "cameraPubSubTypes.h"

namespace {
iwm::msg::PointCloud cloud(std::uint32_t w, std::uint32_t h, bool rgb) {
  iwm::msg::PointCloud m;
  m.header().frame_id("camera");
  m.camera_id("sim");
  m.request_id("cap-1");
  m.container_id("pepper-01");
  m.width(w);
  m.height(h);
  const char* names[] = {"x", "y", "z", "rgb"};
  const int n = rgb ? 4 : 3;
  for (int i = 0; i < n; ++i) {
    iwm::msg::PointField f;
    f.name(names[i]);
    f.offset(static_cast<std::uint32_t>(4 * i));
    f.datatype(iwm::msg::POINT_FIELD_FLOAT32);
    f.count(1);
    m.fields().push_back(f);
  }
  m.point_step(rgb ? 16 : 12);
  m.row_step(w * m.point_step());
  m.data().resize(static_cast<std::size_t>(m.row_step()) * h);
  for (std::uint32_t i = 0; i < w * h; ++i) {
    const float p[4] = {0.01f * static_cast<float>(i % w), 0.01f * static_cast<float>(i / w),
                        i == 1 ? NAN : 0.4f, 0.0f};
    std::memcpy(m.data().data() + static_cast<std::size_t>(i) * m.point_step(), p,
                m.point_step());
  }
  m.is_dense(false);
  for (int i = 0; i < 16; ++i) m.T_base_camera().m()[static_cast<std::size_t>(i)] = i % 5 == 0;
  m.joint_positions({0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8});
  return m;
}

bool write(const std::string& path, iwm::msg::PointCloud m) {
  iwm::msg::PointCloudPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&m)());
  if (!type.serialize(&m, &payload)) return false;
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(payload.data), payload.length);
  return static_cast<bool>(out);
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: pointcloud_seeds DIR\n";
    return 2;
  }
  const std::string dir = argv[1];
  const bool ok = write(dir + "/organised_xyzrgb_4x3", cloud(4, 3, true)) &&
                  write(dir + "/unorganised_xyz_5", cloud(5, 1, false)) &&
                  write(dir + "/empty", cloud(0, 0, false));
  return ok ? 0 : 1;
}
