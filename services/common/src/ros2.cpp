#include "iwm/dds/ros2.hpp"

#include <algorithm>
#include <limits>
#include <yaml-cpp/yaml.h>

#include "iwm/common/log.hpp"

namespace iwm::dds {

namespace {
namespace rt = ::iwm_msgs::msg::dds_;
namespace gm = ::geometry_msgs::msg::dds_;

// The ROS 2 topics are the native ones under rt/ (a native rename carries over).
const std::string kSurfaceName = ros2_topic_name(topics::kSoilSurface.name);
const std::string kTargetName = kSurfaceName + "/target";
const std::string kCenterName = kSurfaceName + "/center";
const std::string kAssessmentName = ros2_topic_name(topics::kSoilAssessment.name);
const std::string kStatusName = ros2_topic_name(topics::kContainerStatus.name);
constexpr Topic<sensor_msgs::msg::dds_::JointState_> kJointStates{"rt/joint_states",
                                                                  QosClass::Sensor};

gm::Point_ point(const msg::Vector3& v) {
  gm::Point_ p;
  p.x(v.x());
  p.y(v.y());
  p.z(v.z());
  return p;
}

gm::PointStamped_ stamped(const msg::Header& h, const msg::Vector3& v) {
  gm::PointStamped_ p;
  p.header(ros2::to_ros(h));
  p.point(point(v));
  return p;
}
}  // namespace

const common::Schema& ros2_schema() {
  static const common::Schema schema = [] {
    common::Schema s("ros2");
    s.add_bool("enabled", false,
               "also publish the soil surface, the assessments and the container status as ROS 2 "
               "topics (rt/iwm/..., ROS 2 type names and layouts; docs/interop.md)");
    return s;
  }();
  return schema;
}

Ros2Options load_ros2_options(const std::string& config_file) {
  const common::Params p = config_file.empty() ? ros2_schema().defaults()
                                               : ros2_schema().load_file(config_file);
  Ros2Options o;
  o.enabled = p.get_bool("enabled");
  return o;
}

std::string ros2_topic_name(const std::string& iwm_topic) { return "rt/" + iwm_topic; }

namespace ros2 {

builtin_interfaces::msg::dds_::Time_ to_ros(const msg::Time& t) {
  builtin_interfaces::msg::dds_::Time_ r;
  // ROS 2's seconds are int32: wall and simulated stamps fit until 2038.
  r.sec(static_cast<std::int32_t>(std::clamp<long long>(
      t.sec(), std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::max())));
  r.nanosec(t.nanosec());
  return r;
}

std_msgs::msg::dds_::Header_ to_ros(const msg::Header& h) {
  std_msgs::msg::dds_::Header_ r;
  r.stamp(to_ros(h.stamp()));
  r.frame_id(h.frame_id());
  return r;
}

rt::SoilSurface_ to_ros(const msg::SoilSurface& s) {
  rt::SoilSurface_ r;
  r.header(to_ros(s.header()));
  r.container_id(s.container_id());
  r.request_id(s.request_id());
  r.status(s.status());
  r.reason(s.reason());
  r.center(point(s.center()));
  r.g_min(point(s.g_min()));
  r.target(point(s.target()));
  r.plane(s.plane());
  r.inliers(s.inliers());
  r.residual_m(s.residual_m());
  r.tilt_deg(s.tilt_deg());
  r.soil_pixels(s.soil_pixels());
  r.soil_lightness(s.soil_lightness());
  r.soil_chroma(s.soil_chroma());
  r.reference_lightness(s.reference_lightness());
  r.soil_texture(s.soil_texture());
  return r;
}

rt::SoilAssessment_ to_ros(const msg::SoilAssessment& a) {
  rt::SoilAssessment_ r;
  r.header(to_ros(a.header()));
  r.container_id(a.container_id());
  r.visit_id(a.visit_id());
  r.available_water_pct(a.available_water_pct());
  r.sigma_pct(a.sigma_pct());
  r.band(a.band());
  r.band_description(a.band_description());
  r.confidence(a.confidence());
  std::vector<rt::ModalityEstimate_> mods;
  for (const auto& m : a.modalities()) {
    rt::ModalityEstimate_ e;
    e.modality(m.modality());
    e.valid(m.valid());
    e.available_water_pct(m.available_water_pct());
    e.sigma_pct(m.sigma_pct());
    e.note(m.note());
    mods.push_back(std::move(e));
  }
  r.modalities(std::move(mods));
  r.vwc(a.vwc());
  r.compliance_m_per_n(a.compliance_m_per_n());
  r.lightness(a.lightness());
  return r;
}

rt::ContainerStatus_ to_ros(const msg::ContainerStatus& c) {
  rt::ContainerStatus_ r;
  r.header(to_ros(c.header()));
  r.container_id(c.container_id());
  r.slot(c.slot());
  r.texture(c.texture());
  r.location(c.location());
  r.depletion_mm(c.depletion_mm());
  r.depletion_sigma_mm(c.depletion_sigma_mm());
  r.taw_mm(c.taw_mm());
  r.raw_mm(c.raw_mm());
  r.available_water_pct(c.available_water_pct());
  r.last_visit(to_ros(c.last_visit()));
  r.next_visit_due(to_ros(c.next_visit_due()));
  r.last_irrigation_l(c.last_irrigation_l());
  r.visits(c.visits());
  r.operator_hold(c.operator_hold());
  return r;
}

}  // namespace ros2

eprosima::fastdds::dds::DataWriterQos ros2_writer_qos(const Participant& p) {
  namespace f = eprosima::fastdds::dds;
  f::DataWriterQos q = writer_qos(p, QosClass::State);
  q.reliability().kind = f::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = f::TRANSIENT_LOCAL_DURABILITY_QOS;
  q.history().kind = f::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 10;
  // ROS 2's readers know nothing of data-sharing pools: keep to the transports.
  q.data_sharing().off();
  return q;
}

Ros2SoilSurfaceMirror::Ros2SoilSurfaceMirror(Participant& p)
    : surface_(p, Topic<rt::SoilSurface_>{kSurfaceName.c_str(), QosClass::State},
               ros2_writer_qos(p)),
      target_(p, Topic<gm::PointStamped_>{kTargetName.c_str(), QosClass::State},
              ros2_writer_qos(p)),
      center_(p, Topic<gm::PointStamped_>{kCenterName.c_str(), QosClass::State},
              ros2_writer_qos(p)) {}

void Ros2SoilSurfaceMirror::publish(const msg::SoilSurface& s) {
  surface_.write(ros2::to_ros(s));
  if (s.status() != "ok") return;
  target_.write(stamped(s.header(), s.target()));
  center_.write(stamped(s.header(), s.center()));
}

Ros2GreenhouseMirror::Ros2GreenhouseMirror(Participant& p)
    : assessment_(p, Topic<rt::SoilAssessment_>{kAssessmentName.c_str(), QosClass::State},
                  ros2_writer_qos(p)),
      status_(p, Topic<rt::ContainerStatus_>{kStatusName.c_str(), QosClass::State},
              ros2_writer_qos(p)) {}

void Ros2GreenhouseMirror::publish(const msg::SoilAssessment& a) {
  assessment_.write(ros2::to_ros(a));
}

void Ros2GreenhouseMirror::publish(const msg::ContainerStatus& c) {
  status_.write(ros2::to_ros(c));
}

Ros2JointStateMirror::Ros2JointStateMirror(Participant& p)
    : joints_(p, kJointStates, [&p] {
        namespace f = eprosima::fastdds::dds;
        f::DataWriterQos q = ros2_writer_qos(p);
        q.reliability().kind = f::BEST_EFFORT_RELIABILITY_QOS;  // a state stream, as ROS 2's
        q.durability().kind = f::VOLATILE_DURABILITY_QOS;       // joint_state_broadcaster
        return q;
      }()),
      names_{"panda_joint1", "panda_joint2", "panda_joint3", "panda_joint4",
             "panda_joint5", "panda_joint6", "panda_joint7"} {}

void Ros2JointStateMirror::publish(const msg::ArmState& s) {
  sensor_msgs::msg::dds_::JointState_ j;
  j.header(ros2::to_ros(s.header()));
  j.name(names_);
  j.position(std::vector<double>(s.q().begin(), s.q().end()));
  j.velocity(std::vector<double>(s.dq().begin(), s.dq().end()));
  joints_.write(j);
}

eprosima::fastdds::dds::DataReaderQos ros2_sensor_reader_qos(const Participant& p) {
  namespace f = eprosima::fastdds::dds;
  f::DataReaderQos q = reader_qos(p, QosClass::Sensor);
  q.reliability().kind = f::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = f::VOLATILE_DURABILITY_QOS;
  q.history().kind = f::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 2;
  q.data_sharing().off();
  return q;
}

template <class Mirror>
std::unique_ptr<Mirror> make_ros2_mirror(Participant& p, const Ros2Options& options) {
  if (!options.enabled) return nullptr;
  try {
    auto m = std::make_unique<Mirror>(p);
    IWM_LOG_INFO("ros2_mirror", "enabled=true prefix=rt/");
    return m;
  } catch (const std::exception& e) {
    IWM_LOG_ERROR("ros2_mirror_unavailable", "reason=\"{}\" (the service runs without it)",
                  e.what());
    return nullptr;
  }
}

template std::unique_ptr<Ros2SoilSurfaceMirror> make_ros2_mirror(Participant&, const Ros2Options&);
template std::unique_ptr<Ros2GreenhouseMirror> make_ros2_mirror(Participant&, const Ros2Options&);
template std::unique_ptr<Ros2JointStateMirror> make_ros2_mirror(Participant&, const Ros2Options&);

}  // namespace iwm::dds
