#pragma once
// ROS 2's conventions on the same DDS (`ros2.enabled`, default false; docs/interop.md): the
// services also publish their soil data as ROS 2 topics, so that `ros2 topic echo`, rviz2 and
// Foxglove see them without a bridge. A ROS 2 topic /a/b is the DDS topic "rt/a/b"; its type
// <pkg>/msg/<Type> is the DDS type "<pkg>::msg::dds_::<Type>_" (rmw_fastrtps, rmw_cyclonedds);
// Header and Time are ROS 2's (no seq). The messages are in idl/ros2/ (standard ones, and
// iwm_msgs, whose ROS 2 package is deploy/ros2/iwm_msgs).
//
//   iwm topic                         ROS 2 topic                          ROS 2 type
//   iwm/soil/surface                  /iwm/soil/surface                    iwm_msgs/msg/SoilSurface
//                                     /iwm/soil/surface/target, /center   geometry_msgs/msg/PointStamped
//   iwm/soil/assessment               /iwm/soil/assessment                 iwm_msgs/msg/SoilAssessment
//   iwm/greenhouse/container_status   /iwm/greenhouse/container_status     iwm_msgs/msg/ContainerStatus

#include <memory>
#include <string>

#include "builtin_interfaces.h"
#include "builtin_interfacesPubSubTypes.h"
#include "geometry_msgs.h"
#include "geometry_msgsPubSubTypes.h"
#include "iwm/common/config.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm_msgs.h"
#include "iwm_msgsPubSubTypes.h"
#include "sensor_msgs.h"
#include "sensor_msgsPubSubTypes.h"
#include "std_msgs.h"
#include "std_msgsPubSubTypes.h"

namespace iwm::dds {

#define IWM_ROS2_PUBSUB(PKG, T)                    \
  template <>                                      \
  struct PubSubOf<::PKG::msg::dds_::T> {           \
    using type = ::PKG::msg::dds_::T##PubSubType;  \
  };
IWM_ROS2_PUBSUB(geometry_msgs, PointStamped_)
IWM_ROS2_PUBSUB(sensor_msgs, PointCloud2_)
IWM_ROS2_PUBSUB(sensor_msgs, CameraInfo_)
IWM_ROS2_PUBSUB(sensor_msgs, JointState_)
IWM_ROS2_PUBSUB(iwm_msgs, SoilSurface_)
IWM_ROS2_PUBSUB(iwm_msgs, SoilAssessment_)
IWM_ROS2_PUBSUB(iwm_msgs, ContainerStatus_)
#undef IWM_ROS2_PUBSUB

/// The `ros2` config section.
struct Ros2Options {
  bool enabled = false;
};
const common::Schema& ros2_schema();
/// The section of `config_file` (defaults when the file is empty or has no `ros2:`). Throws
/// common::ConfigError naming the key.
Ros2Options load_ros2_options(const std::string& config_file);

/// "rt/" + the iwm topic name: the DDS name of the ROS 2 topic "/<iwm topic>".
std::string ros2_topic_name(const std::string& iwm_topic);

namespace ros2 {
builtin_interfaces::msg::dds_::Time_ to_ros(const msg::Time& t);
std_msgs::msg::dds_::Header_ to_ros(const msg::Header& h);
iwm_msgs::msg::dds_::SoilSurface_ to_ros(const msg::SoilSurface& s);
iwm_msgs::msg::dds_::SoilAssessment_ to_ros(const msg::SoilAssessment& a);
iwm_msgs::msg::dds_::ContainerStatus_ to_ros(const msg::ContainerStatus& c);
}  // namespace ros2

/// Writer QoS of the mirrored topics: reliable, transient local, the last 10 samples (matches
/// `ros2 topic echo`'s default and a transient-local subscriber alike).
eprosima::fastdds::dds::DataWriterQos ros2_writer_qos(const Participant& p);

/// What iwm_soil_surface mirrors.
class Ros2SoilSurfaceMirror {
 public:
  explicit Ros2SoilSurfaceMirror(Participant& p);
  /// The full record, and its target and centre as points rviz2 draws (a surface that is not
  /// ok carries no points: only the record is published).
  void publish(const msg::SoilSurface& s);

 private:
  Writer<iwm_msgs::msg::dds_::SoilSurface_> surface_;
  Writer<geometry_msgs::msg::dds_::PointStamped_> target_, center_;
};

/// What iwm_scheduler mirrors.
class Ros2GreenhouseMirror {
 public:
  explicit Ros2GreenhouseMirror(Participant& p);
  void publish(const msg::SoilAssessment& a);
  void publish(const msg::ContainerStatus& c);

 private:
  Writer<iwm_msgs::msg::dds_::SoilAssessment_> assessment_;
  Writer<iwm_msgs::msg::dds_::ContainerStatus_> status_;
};

/// What iwm_arm mirrors: its joint state as sensor_msgs/msg/JointState on /joint_states
/// (panda_joint1..7, as franka_ros2 names them), one per ArmState.
class Ros2JointStateMirror {
 public:
  explicit Ros2JointStateMirror(Participant& p);
  void publish(const msg::ArmState& s);

 private:
  Writer<sensor_msgs::msg::dds_::JointState_> joints_;
  std::vector<std::string> names_;
};

/// The ROS 2 reader QoS realsense-ros's publishers match (its default "sensor data"-like
/// profile is reliable or best effort depending on the version: best effort matches both).
eprosima::fastdds::dds::DataReaderQos ros2_sensor_reader_qos(const Participant& p);

/// A mirror when `options.enabled`, else nullptr. Creating it never stops the service: a
/// failure (DDS Security permissions without the rt/ topics) is logged with the reason and the
/// service runs without it.
template <class Mirror>
std::unique_ptr<Mirror> make_ros2_mirror(Participant& p, const Ros2Options& options);

}  // namespace iwm::dds
