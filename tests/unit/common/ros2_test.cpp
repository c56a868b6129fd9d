// The ROS 2 mirror over real Fast DDS on loopback (domain 218): a plain participant subscribes
// with ROS 2's topic names, type names and layouts, as `ros2 topic echo` would through
// rmw_fastrtps (reliable, volatile, keep last 10), and reads what the mirrors publish.
#include "iwm/dds/ros2.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "iwm/dds/convert.hpp"

namespace iwm::dds {
namespace {

using namespace std::chrono_literals;
namespace fdds = eprosima::fastdds::dds;
namespace rt = ::iwm_msgs::msg::dds_;
namespace gm = ::geometry_msgs::msg::dds_;

constexpr int kDomain = 218;

ParticipantOptions opts(const std::string& name) {
  ParticipantOptions o;
  o.domain = kDomain;
  o.name = name;
  return o;
}

/// What `ros2 topic echo` asks for by default.
fdds::DataReaderQos echo_qos(const Participant& p) {
  fdds::DataReaderQos q = reader_qos(p, QosClass::State);
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 10;
  q.data_sharing().off();
  return q;
}

msg::Header header(long long sec, std::uint32_t ns, const std::string& frame) {
  msg::Header h;
  msg::Time t;
  t.sec(sec);
  t.nanosec(ns);
  h.stamp(t);
  h.frame_id(frame);
  h.seq(77);
  return h;
}

msg::Vector3 v3(double x, double y, double z) {
  msg::Vector3 v;
  v.x(x);
  v.y(y);
  v.z(z);
  return v;
}

template <class T>
std::optional<T> take_within(Reader<T>& r, std::chrono::milliseconds timeout = 5000ms) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto s = r.take_one(100ms)) return s;
  }
  return std::nullopt;
}

TEST(Ros2, TypeAndTopicNamesAreRos2s) {
  EXPECT_EQ(std::string(rt::SoilSurface_PubSubType().getName()), "iwm_msgs::msg::dds_::SoilSurface_");
  EXPECT_EQ(std::string(rt::SoilAssessment_PubSubType().getName()),
            "iwm_msgs::msg::dds_::SoilAssessment_");
  EXPECT_EQ(std::string(rt::ContainerStatus_PubSubType().getName()),
            "iwm_msgs::msg::dds_::ContainerStatus_");
  EXPECT_EQ(std::string(gm::PointStamped_PubSubType().getName()),
            "geometry_msgs::msg::dds_::PointStamped_");
  EXPECT_EQ(ros2_topic_name(topics::kSoilSurface.name), "rt/iwm/soil/surface");
}

TEST(Ros2, OffByDefaultAndTheSectionIsChecked) {
  EXPECT_FALSE(load_ros2_options("").enabled);
  const auto dir = std::filesystem::temp_directory_path() /
                   ("iwm-ros2-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "on.yaml") << "ros2:\n  enabled: true\n";
  std::ofstream(dir / "none.yaml") << "probe:\n  backend: sim\n";
  std::ofstream(dir / "bad.yaml") << "ros2:\n  enabled: maybe\n";
  EXPECT_TRUE(load_ros2_options((dir / "on.yaml").string()).enabled);
  EXPECT_FALSE(load_ros2_options((dir / "none.yaml").string()).enabled);
  try {
    load_ros2_options((dir / "bad.yaml").string());
    FAIL() << "a bad ros2.enabled was accepted";
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("ros2.enabled"), std::string::npos) << e.what();
  }
  Participant p(opts("ros2_off"));
  EXPECT_EQ(make_ros2_mirror<Ros2SoilSurfaceMirror>(p, Ros2Options{}), nullptr);
  std::filesystem::remove_all(dir);
}

TEST(Ros2, SoilSurfaceReachesARos2Subscriber) {
  Participant pub(opts("ros2_pub"));
  Participant sub(opts("ros2_echo"));
  const Topic<rt::SoilSurface_> surface_topic{"rt/iwm/soil/surface", QosClass::State};
  const Topic<gm::PointStamped_> target_topic{"rt/iwm/soil/surface/target", QosClass::State};
  Reader<rt::SoilSurface_> surfaces(sub, surface_topic, echo_qos(sub), {});
  Reader<gm::PointStamped_> targets(sub, target_topic, echo_qos(sub), {});
  auto mirror = make_ros2_mirror<Ros2SoilSurfaceMirror>(pub, Ros2Options{true});
  ASSERT_NE(mirror, nullptr);
  ASSERT_TRUE(surfaces.wait_for_matched(1, 5s));
  ASSERT_TRUE(targets.wait_for_matched(1, 5s));

  msg::SoilSurface s;
  s.container_id("c3");
  s.header(header(1766500000, 250000000, "base"));
  s.request_id("visit-9/capture");
  s.status("ok");
  s.center(v3(0.01, 0.55, 0.14));
  s.g_min(v3(0.01, 0.46, 0.14));
  s.target(v3(0.012, 0.49, 0.141));
  s.plane({0.0, 0.01, 0.9999, -0.14});
  s.inliers(6900);
  s.soil_lightness(35.2);
  // The echo reader is volatile: until the mirror's writer has discovered it, a sample is not
  // for it. Published again until both topics have delivered (discovery is not symmetric).
  std::optional<rt::SoilSurface_> got;
  std::optional<gm::PointStamped_> point;
  for (int i = 0; i < 50 && !(got && point); ++i) {
    mirror->publish(s);
    if (!got) got = take_within(surfaces, 100ms);
    if (!point) point = take_within(targets, 100ms);
  }
  ASSERT_TRUE(got);
  EXPECT_EQ(got->container_id(), "c3");
  EXPECT_EQ(got->header().frame_id(), "base");
  EXPECT_EQ(got->header().stamp().sec(), 1766500000);
  EXPECT_EQ(got->header().stamp().nanosec(), 250000000u);
  EXPECT_DOUBLE_EQ(got->target().y(), 0.49);
  EXPECT_DOUBLE_EQ(got->plane()[2], 0.9999);
  EXPECT_EQ(got->inliers(), 6900u);
  EXPECT_DOUBLE_EQ(got->soil_lightness(), 35.2);
  ASSERT_TRUE(point);
  EXPECT_DOUBLE_EQ(point->point().x(), 0.012);
  EXPECT_EQ(point->header().frame_id(), "base");

  // A surface that is not ok: the record, no points to draw.
  while (take_within(surfaces, 300ms) || take_within(targets, 300ms)) {
  }  // the repeats of the first
  s.status("no_plane");
  s.request_id("visit-10/capture");
  mirror->publish(s);
  const auto refused = take_within(surfaces);
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status(), "no_plane");
  EXPECT_FALSE(take_within(targets, 500ms));
}

TEST(Ros2, AssessmentAndContainerStatusReachARos2Subscriber) {
  Participant pub(opts("ros2_pub_gh"));
  Participant sub(opts("ros2_echo_gh"));
  Reader<rt::SoilAssessment_> assessments(
      sub, Topic<rt::SoilAssessment_>{"rt/iwm/soil/assessment", QosClass::State}, echo_qos(sub), {});
  Reader<rt::ContainerStatus_> statuses(
      sub, Topic<rt::ContainerStatus_>{"rt/iwm/greenhouse/container_status", QosClass::State},
      echo_qos(sub), {});
  auto mirror = make_ros2_mirror<Ros2GreenhouseMirror>(pub, Ros2Options{true});
  ASSERT_NE(mirror, nullptr);
  ASSERT_TRUE(assessments.wait_for_matched(1, 5s));
  ASSERT_TRUE(statuses.wait_for_matched(1, 5s));

  msg::SoilAssessment a;
  a.container_id("c1");
  a.header(header(100, 5, "greenhouse"));
  a.available_water_pct(41.5);
  a.sigma_pct(2.7);
  a.band("25-50");
  msg::ModalityEstimate m;
  m.modality("probe");
  m.valid(true);
  m.available_water_pct(39.0);
  a.modalities({m});
  msg::ContainerStatus c;
  c.container_id("c1");
  c.header(header(100, 5, "greenhouse"));
  c.depletion_mm(12.5);
  msg::Time far;
  far.sec(5'000'000'000LL);  // beyond int32: clamped, not wrapped
  c.next_visit_due(far);
  c.visits(4);
  std::optional<rt::SoilAssessment_> ga;
  std::optional<rt::ContainerStatus_> gc;
  for (int i = 0; i < 50 && !(ga && gc); ++i) {  // until both writers have discovered the echo
    mirror->publish(a);
    mirror->publish(c);
    if (!ga) ga = take_within(assessments, 100ms);
    if (!gc) gc = take_within(statuses, 100ms);
  }
  ASSERT_TRUE(ga);
  EXPECT_DOUBLE_EQ(ga->available_water_pct(), 41.5);
  EXPECT_EQ(ga->band(), "25-50");
  ASSERT_EQ(ga->modalities().size(), 1u);
  EXPECT_EQ(ga->modalities()[0].modality(), "probe");
  EXPECT_TRUE(ga->modalities()[0].valid());
  ASSERT_TRUE(gc);
  EXPECT_DOUBLE_EQ(gc->depletion_mm(), 12.5);
  EXPECT_EQ(gc->visits(), 4u);
  EXPECT_EQ(gc->next_visit_due().sec(), std::numeric_limits<std::int32_t>::max());
}

TEST(Ros2, ArmStateReachesARos2SubscriberAsJointState) {
  Participant pub(opts("ros2_pub_arm"));
  Participant sub(opts("ros2_echo_arm"));
  namespace sm = ::sensor_msgs::msg::dds_;
  fdds::DataReaderQos q = echo_qos(sub);
  q.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;  // joint_states is best effort
  Reader<sm::JointState_> joints(
      sub, Topic<sm::JointState_>{"rt/joint_states", QosClass::Sensor}, q, {});
  auto mirror = make_ros2_mirror<Ros2JointStateMirror>(pub, Ros2Options{true});
  ASSERT_NE(mirror, nullptr);
  ASSERT_TRUE(joints.wait_for_matched(1, 5s));
  msg::ArmState s;
  s.arm_id("panda");
  s.header(header(9, 1, "base"));
  std::array<double, 7> qa{0.1, -0.7, 0.0, -2.3, 0.0, 1.6, 0.8}, dqa{};
  s.q(qa);
  s.dq(dqa);
  std::optional<sm::JointState_> got;
  for (int i = 0; i < 20 && !got; ++i) {  // best effort: a few tries
    mirror->publish(s);
    got = take_within(joints, 200ms);
  }
  ASSERT_TRUE(got);
  ASSERT_EQ(got->name().size(), 7u);
  EXPECT_EQ(got->name()[0], "panda_joint1");
  EXPECT_EQ(got->name()[6], "panda_joint7");
  ASSERT_EQ(got->position().size(), 7u);
  EXPECT_DOUBLE_EQ(got->position()[3], -2.3);
  EXPECT_EQ(got->velocity().size(), 7u);
}

}  // namespace
}  // namespace iwm::dds
