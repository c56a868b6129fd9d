#include "ros2_backend.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "iwm/common/log.hpp"

namespace iwm::camera {

namespace {
namespace sm = ::sensor_msgs::msg::dds_;
constexpr std::uint8_t kUint32 = 6, kFloat32 = 7;

const sm::PointField_* field(const sm::PointCloud2_& m, const char* name) {
  for (const auto& f : m.fields()) {
    if (f.name() == name) return &f;
  }
  return nullptr;
}

float read_f32(const std::uint8_t* p) {
  float v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
}  // namespace

OrganizedCloud cloud_from_ros(const sm::PointCloud2_& m) {
  if (m.is_bigendian()) throw std::runtime_error("PointCloud2 is big-endian");
  const sm::PointField_* fx = field(m, "x");
  const sm::PointField_* fy = field(m, "y");
  const sm::PointField_* fz = field(m, "z");
  if (!fx || !fy || !fz) throw std::runtime_error("PointCloud2 has no x, y and z fields");
  for (const auto* f : {fx, fy, fz}) {
    if (f->datatype() != kFloat32 || f->offset() + 4 > m.point_step()) {
      throw std::runtime_error("PointCloud2 field " + f->name() +
                               " is not a float32 inside point_step");
    }
  }
  const sm::PointField_* frgb = field(m, "rgb");
  if (!frgb) frgb = field(m, "rgba");
  if (frgb && ((frgb->datatype() != kFloat32 && frgb->datatype() != kUint32) ||
               frgb->offset() + 4 > m.point_step())) {
    frgb = nullptr;  // an rgb we cannot read: the cloud without colour
  }
  const std::uint64_t w = m.width(), h = m.height();
  if (w == 0 || h == 0) throw std::runtime_error("PointCloud2 is empty");
  if (m.row_step() < w * m.point_step() ||
      m.data().size() < static_cast<std::size_t>(h * m.row_step())) {
    throw std::runtime_error("PointCloud2 data (" + std::to_string(m.data().size()) +
                             " bytes) shorter than height x row_step (" +
                             std::to_string(h * m.row_step()) + ")");
  }
  OrganizedCloud c;
  c.width = m.width();
  c.height = m.height();
  c.xyz.resize(w * h);
  if (frgb) c.rgb.resize(w * h);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::uint64_t r = 0; r < h; ++r) {
    for (std::uint64_t col = 0; col < w; ++col) {
      const std::uint8_t* p = m.data().data() + r * m.row_step() + col * m.point_step();
      const std::size_t i = r * w + col;
      Eigen::Vector3f v(read_f32(p + fx->offset()), read_f32(p + fy->offset()),
                        read_f32(p + fz->offset()));
      // realsense-ros marks no return with z = 0 (or NaN): the camera saw nothing there.
      if (!v.allFinite() || v.z() <= 0.0f) v = Eigen::Vector3f(nan, nan, nan);
      c.xyz[i] = v;
      if (frgb) {
        std::uint32_t packed;
        std::memcpy(&packed, p + frgb->offset(), 4);
        c.rgb[i] = {static_cast<std::uint8_t>((packed >> 16) & 0xFF),
                    static_cast<std::uint8_t>((packed >> 8) & 0xFF),
                    static_cast<std::uint8_t>(packed & 0xFF)};
      }
    }
  }
  return c;
}

Intrinsics intrinsics_from_ros(const sm::CameraInfo_& m, Intrinsics base) {
  const auto& k = m.k();
  if (!(k[0] > 0.0) || !(k[4] > 0.0) || m.width() == 0 || m.height() == 0) {
    throw std::runtime_error("CameraInfo without a focal length or size");
  }
  base.width = m.width();
  base.height = m.height();
  base.fx = k[0];
  base.fy = k[4];
  base.cx = k[2];
  base.cy = k[5];
  return base;
}

Ros2CameraBackend::Ros2CameraBackend(dds::Participant& p, const CameraConfig& config)
    : config_(config), intrinsics_(config.intrinsics) {
  const auto qos = dds::ros2_sensor_reader_qos(p);
  cloud_reader_ = std::make_unique<dds::Reader<sm::PointCloud2_>>(
      p, dds::Topic<sm::PointCloud2_>{config_.ros2_cloud_topic.c_str(), dds::QosClass::Sensor},
      qos, [this](sm::PointCloud2_& m) {
        {
          std::lock_guard<std::mutex> lock(mutex_);
          latest_ = std::move(m);  // megabytes at 30 Hz: moved, never copied
          ++received_;
        }
        cv_.notify_all();
      });
  info_reader_ = std::make_unique<dds::Reader<sm::CameraInfo_>>(
      p, dds::Topic<sm::CameraInfo_>{config_.ros2_info_topic.c_str(), dds::QosClass::Sensor}, qos,
      [this](const sm::CameraInfo_& m) {
        try {
          const Intrinsics k = intrinsics_from_ros(m, config_.intrinsics);
          std::lock_guard<std::mutex> lock(mutex_);
          intrinsics_ = k;
          have_info_ = true;
        } catch (const std::exception& e) {
          IWM_LOG_WARN("ros2_camera_info_rejected", "reason=\"{}\"", e.what());
        }
      });
  IWM_LOG_INFO("ros2_camera", "cloud_topic={} info_topic={}", config_.ros2_cloud_topic,
               config_.ros2_info_topic);
}

Intrinsics Ros2CameraBackend::intrinsics() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return intrinsics_;
}

std::uint64_t Ros2CameraBackend::clouds_received() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return received_;
}

Frame Ros2CameraBackend::capture(const Eigen::Isometry3d& T_base_camera, const CaptureContext&) {
  std::unique_lock<std::mutex> lock(mutex_);
  const std::uint64_t asked_at = received_;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(config_.ros2_wait_s));
  if (!cv_.wait_until(lock, deadline, [&] { return received_ > asked_at; })) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.2f s", config_.ros2_wait_s);
    throw std::runtime_error("no sensor_msgs/PointCloud2 on " + config_.ros2_cloud_topic +
                             " within " + buf + " (is the ROS 2 camera driver running on this "
                             "domain?)");
  }
  const sm::PointCloud2_ m = std::move(*latest_);
  latest_.reset();
  Frame f;
  f.intrinsics = intrinsics_;
  if (!have_info_) {
    IWM_LOG_WARN("ros2_camera_no_info", "topic={} intrinsics=configured",
                 config_.ros2_info_topic);
  }
  lock.unlock();
  f.cloud = cloud_from_ros(m);
  f.T_base_camera = T_base_camera;
  f.intrinsics.width = f.cloud.width;
  f.intrinsics.height = f.cloud.height;
  return f;
}

}  // namespace iwm::camera
