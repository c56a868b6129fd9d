// The camera backend `ros2` over real Fast DDS on loopback (domain 219): a plain participant
// publishes sensor_msgs/PointCloud2 and CameraInfo with ROS 2's topic and type names, as
// realsense-ros does; the backend decodes them.
#include "adapter/ros2_backend.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <future>
#include <thread>

namespace iwm::camera {
namespace {

using namespace std::chrono_literals;
namespace sm = ::sensor_msgs::msg::dds_;
constexpr int kDomain = 219;

sm::PointField_ pf(const std::string& name, std::uint32_t offset, std::uint8_t type) {
  sm::PointField_ f;
  f.name(name);
  f.offset(offset);
  f.datatype(type);
  f.count(1);
  return f;
}

/// A w x h cloud as realsense-ros lays it out: x, y, z, rgb float32, point_step 16.
sm::PointCloud2_ cloud(std::uint32_t w, std::uint32_t h) {
  sm::PointCloud2_ m;
  m.header().frame_id("camera_color_optical_frame");
  m.width(w);
  m.height(h);
  m.fields({pf("x", 0, 7), pf("y", 4, 7), pf("z", 8, 7), pf("rgb", 12, 7)});
  m.is_bigendian(false);
  m.point_step(16);
  m.row_step(16 * w);
  std::vector<std::uint8_t> data(16 * w * h);
  for (std::uint32_t i = 0; i < w * h; ++i) {
    const float xyz[3] = {0.01f * static_cast<float>(i), -0.02f, i == 1 ? 0.0f : 0.4f};
    const std::uint32_t rgb = (10u + i) << 16 | (20u << 8) | 30u;
    std::memcpy(&data[16 * i], xyz, 12);
    std::memcpy(&data[16 * i + 12], &rgb, 4);
  }
  m.data(std::move(data));
  m.is_dense(false);
  return m;
}

TEST(Ros2CameraBackend, DecodesAPointCloud2AndRefusesWhatDoesNotFit) {
  const OrganizedCloud c = cloud_from_ros(cloud(3, 2));
  ASSERT_EQ(c.width, 3u);
  ASSERT_EQ(c.height, 2u);
  ASSERT_TRUE(c.valid_layout());
  ASSERT_TRUE(c.has_rgb());
  EXPECT_FLOAT_EQ(c.xyz[2].x(), 0.02f);
  EXPECT_FLOAT_EQ(c.xyz[2].z(), 0.4f);
  EXPECT_TRUE(std::isnan(c.xyz[1].z()));  // z = 0: no return
  EXPECT_EQ(c.rgb[4][0], 14);
  EXPECT_EQ(c.rgb[4][1], 20);
  EXPECT_EQ(c.rgb[4][2], 30);

  sm::PointCloud2_ no_z = cloud(3, 2);
  no_z.fields({pf("x", 0, 7), pf("y", 4, 7)});
  EXPECT_THROW(cloud_from_ros(no_z), std::runtime_error);
  sm::PointCloud2_ short_data = cloud(3, 2);
  short_data.data().resize(40);
  try {
    cloud_from_ros(short_data);
    FAIL() << "a short cloud was decoded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("shorter than height x row_step"), std::string::npos);
  }
  sm::PointCloud2_ big = cloud(3, 2);
  big.is_bigendian(true);
  EXPECT_THROW(cloud_from_ros(big), std::runtime_error);
  sm::PointCloud2_ f64 = cloud(3, 2);
  f64.fields({pf("x", 0, 8), pf("y", 4, 7), pf("z", 8, 7)});
  EXPECT_THROW(cloud_from_ros(f64), std::runtime_error);
  EXPECT_THROW(cloud_from_ros(cloud(0, 0)), std::runtime_error);
}

TEST(Ros2CameraBackend, CapturesTheNextCloudOfARos2Driver) {
  CameraConfig cfg;
  cfg.backend = "ros2";
  cfg.ros2_cloud_topic = "rt/camera/camera/depth/color/points";
  cfg.ros2_info_topic = "rt/camera/camera/color/camera_info";
  cfg.ros2_wait_s = 0.5;
  dds::ParticipantOptions po;
  po.domain = kDomain;
  po.name = "ros2_camera_backend";
  dds::Participant p(po);
  Ros2CameraBackend backend(p, cfg);
  EXPECT_EQ(backend.name(), "ros2");

  // No driver: the capture says so within ros2.wait_s.
  const auto t0 = std::chrono::steady_clock::now();
  try {
    backend.capture(Eigen::Isometry3d::Identity(), CaptureContext{});
    FAIL() << "a frame without a driver";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no sensor_msgs/PointCloud2 on rt/camera/camera/depth/"
                                         "color/points within 0.50 s"),
              std::string::npos)
        << e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);

  // The driver, as a plain participant with ROS 2's names and its sensor QoS.
  po.name = "fake_realsense";
  dds::Participant driver(po);
  namespace f = eprosima::fastdds::dds;
  f::DataWriterQos q = dds::writer_qos(driver, dds::QosClass::Sensor);
  q.reliability().kind = f::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = f::VOLATILE_DURABILITY_QOS;
  q.data_sharing().off();
  dds::Writer<sm::PointCloud2_> clouds(
      driver, dds::Topic<sm::PointCloud2_>{cfg.ros2_cloud_topic.c_str(), dds::QosClass::Sensor}, q);
  dds::Writer<sm::CameraInfo_> infos(
      driver, dds::Topic<sm::CameraInfo_>{cfg.ros2_info_topic.c_str(), dds::QosClass::Sensor}, q);
  ASSERT_TRUE(clouds.wait_for_matched(1, 5s));
  ASSERT_TRUE(infos.wait_for_matched(1, 5s));
  sm::CameraInfo_ info;
  info.width(3);
  info.height(2);
  info.k({615.0, 0.0, 321.5, 0.0, 614.0, 242.5, 0.0, 0.0, 1.0});
  // A driver publishes its CameraInfo with every frame: until the backend has it.
  for (int i = 0; i < 250 && backend.intrinsics().fx != 615.0; ++i) {
    ASSERT_TRUE(infos.write(info));
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_DOUBLE_EQ(backend.intrinsics().fx, 615.0);
  ASSERT_TRUE(clouds.write(cloud(3, 2)));  // before the capture: not taken
  for (int i = 0; i < 500 && backend.clouds_received() < 1; ++i) std::this_thread::sleep_for(10ms);
  ASSERT_EQ(backend.clouds_received(), 1u);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.0, 0.22, 0.62);
  auto frame = std::async(std::launch::async,
                          [&] { return backend.capture(T, CaptureContext{}); });
  std::this_thread::sleep_for(100ms);
  ASSERT_TRUE(clouds.write(cloud(3, 2)));
  const Frame fr = frame.get();
  EXPECT_EQ(backend.clouds_received(), 2u);
  EXPECT_EQ(fr.cloud.size(), 6u);
  EXPECT_FLOAT_EQ(fr.cloud.xyz[5].x(), 0.05f);
  EXPECT_TRUE(fr.T_base_camera.isApprox(T));
  EXPECT_DOUBLE_EQ(fr.intrinsics.fx, 615.0);
  EXPECT_DOUBLE_EQ(fr.intrinsics.cy, 242.5);
  EXPECT_DOUBLE_EQ(backend.intrinsics().fy, 614.0);
}

}  // namespace
}  // namespace iwm::camera
