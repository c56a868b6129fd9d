#pragma once
// The camera backend `ros2`: a ROS 2 camera driver on the same DDS domain (realsense-ros with
// its point cloud aligned to the colour stream) publishes sensor_msgs/PointCloud2 and
// CameraInfo; a capture takes the first organised cloud that arrives after it was asked (a
// frame taken with the arm at rest), decoded into the camera's own cloud type. Lives in the
// adapter: it is a DDS subscriber (iwm/dds/ros2.hpp has the ROS 2 types).

#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>

#include "iwm/camera/backend.hpp"
#include "iwm/camera/camera_config.hpp"
#include "iwm/dds/ros2.hpp"

namespace iwm::camera {

/// The cloud of a sensor_msgs/PointCloud2: float32 x, y, z (and an optional rgb: float32 or
/// uint32 holding 0x00RRGGBB), little-endian, point_step and row_step as declared. Throws
/// std::runtime_error saying what does not fit.
OrganizedCloud cloud_from_ros(const sensor_msgs::msg::dds_::PointCloud2_& m);
/// fx, fy, cx, cy and the size from a CameraInfo's K (depth range kept from `base`).
Intrinsics intrinsics_from_ros(const sensor_msgs::msg::dds_::CameraInfo_& m, Intrinsics base);

class Ros2CameraBackend final : public CameraBackend {
 public:
  Ros2CameraBackend(dds::Participant& p, const CameraConfig& config);
  std::string name() const override { return "ros2"; }
  Intrinsics intrinsics() const override;
  /// Throws std::runtime_error when no usable cloud arrives within ros2.wait_s.
  Frame capture(const Eigen::Isometry3d& T_base_camera, const CaptureContext& ctx) override;
  std::uint64_t clouds_received() const;

 private:
  CameraConfig config_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::optional<sensor_msgs::msg::dds_::PointCloud2_> latest_;
  std::uint64_t received_ = 0;
  Intrinsics intrinsics_;
  bool have_info_ = false;
  std::unique_ptr<dds::Reader<sensor_msgs::msg::dds_::PointCloud2_>> cloud_reader_;
  std::unique_ptr<dds::Reader<sensor_msgs::msg::dds_::CameraInfo_>> info_reader_;
};

}  // namespace iwm::camera
