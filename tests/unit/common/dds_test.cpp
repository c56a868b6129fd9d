// The runtime over real Fast DDS on loopback. Each test has its own domain id (docs/testing.md
// lists the ranges) so tests can run in parallel without seeing each other.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <set>

#include "iwm/dds/convert.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/qos.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm::dds {
namespace {

using namespace std::chrono_literals;
namespace fdds = eprosima::fastdds::dds;

ParticipantOptions opts(int domain, const std::string& name) {
  ParticipantOptions o;
  o.domain = domain;
  o.name = name;
  return o;
}

TEST(Qos, EveryClassLoadsFromTheProfiles) {
  Participant p(opts(150, "qos"));
  EXPECT_EQ(writer_qos(p, QosClass::Sensor).reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(writer_qos(p, QosClass::Sensor).durability().kind, fdds::VOLATILE_DURABILITY_QOS);
  for (QosClass c : {QosClass::State, QosClass::Command, QosClass::Event}) {
    const auto w = writer_qos(p, c);
    const auto r = reader_qos(p, c);
    EXPECT_EQ(w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS) << qos_class_name(c);
    EXPECT_EQ(w.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS) << qos_class_name(c);
    EXPECT_EQ(r.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS) << qos_class_name(c);
    EXPECT_EQ(w.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
    EXPECT_EQ(w.history().depth, 1);
  }
}

TEST(Participant, MissingProfileIsAClearError) {
  ParticipantOptions o = opts(151, "bad");
  o.participant_profile = "no_such_profile";
  try {
    Participant p(o);
    FAIL();
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_profile"), std::string::npos);
  }
  o.participant_profile = "iwm_participant";
  o.profile_file = "/nonexistent.xml";
  EXPECT_THROW(Participant p(o), DdsError);
}

TEST(Participant, APerParticipantProfileTakesPrecedence) {
  const std::string path = ::testing::TempDir() + "iwm_per_participant.xml";
  {
    std::ofstream f(path);
    f << R"(<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"><profiles>
  <transport_descriptors><transport_descriptor>
    <transport_id>t_udp</transport_id><type>UDPv4</type>
    <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
  </transport_descriptor></transport_descriptors>
  <participant profile_name="t_base"><rtps>
    <useBuiltinTransports>false</useBuiltinTransports>
    <userTransports><transport_id>t_udp</transport_id></userTransports>
    <builtin><discovery_config><leaseDuration><sec>10</sec></leaseDuration></discovery_config>
    <initialPeersList><locator><udpv4><address>127.0.0.1</address></udpv4></locator></initialPeersList>
    </builtin></rtps></participant>
  <participant profile_name="t_base.special"><rtps>
    <useBuiltinTransports>false</useBuiltinTransports>
    <userTransports><transport_id>t_udp</transport_id></userTransports>
    <builtin><discovery_config><leaseDuration><sec>7</sec></leaseDuration></discovery_config>
    <initialPeersList><locator><udpv4><address>127.0.0.1</address></udpv4></locator></initialPeersList>
    </builtin></rtps></participant>
</profiles></dds>)";
  }
  ParticipantOptions o = opts(155, "special");
  o.profile_file = path;
  o.participant_profile = "t_base";
  Participant special(o);
  EXPECT_EQ(special.options().participant_profile, "t_base.special");
  EXPECT_EQ(special.get()->get_qos().wire_protocol().builtin.discovery_config.leaseDuration.seconds, 7);
  o.name = "other";
  Participant other(o);
  EXPECT_EQ(other.options().participant_profile, "t_base");
  EXPECT_EQ(other.get()->get_qos().wire_protocol().builtin.discovery_config.leaseDuration.seconds, 10);
}

TEST(Endpoints, StateIsDeliveredToALateJoinerPerKey) {
  Participant pub(opts(152, "pub"));
  Writer<msg::SoilSurface> writer(pub, topics::kSoilSurface);
  std::uint64_t seq = 0;
  for (const char* id : {"c1", "c2", "c1"}) {
    msg::SoilSurface s;
    s.container_id(id);
    s.header(make_header(common::from_seconds(1.0), "base", seq));
    s.status("ok");
    ASSERT_TRUE(writer.write(s));
  }
  // Joins after the writes: transient local must hand over the latest sample of each key.
  Participant sub(opts(152, "sub"));
  Reader<msg::SoilSurface> reader(sub, topics::kSoilSurface);
  ASSERT_TRUE(reader.wait_for_matched(1, 10s));
  std::map<std::string, std::uint64_t> latest;
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (latest.size() < 2 && std::chrono::steady_clock::now() < deadline) {
    if (auto s = reader.take_one(200ms)) latest[s->container_id()] = s->header().seq();
  }
  ASSERT_EQ(latest.size(), 2u);
  EXPECT_EQ(latest["c1"], 3u);  // the first c1 sample was replaced
  EXPECT_EQ(latest["c2"], 2u);
}

TEST(Endpoints, LargeCloudCrossesProcessesBoundaryFree) {
  Participant pub(opts(153, "pub"));
  Participant sub(opts(153, "sub"));
  std::atomic<std::size_t> got{0};
  Reader<msg::PointCloud> reader(sub, topics::kPointCloud,
                                 [&](const msg::PointCloud& c) { got = c.data().size(); });
  Writer<msg::PointCloud> writer(pub, topics::kPointCloud);
  ASSERT_TRUE(writer.wait_for_matched(1, 10s));
  msg::PointCloud c;
  c.width(640);
  c.height(480);
  c.point_step(16);
  c.row_step(640 * 16);
  c.data().assign(640u * 480u * 16u, 7);
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (got == 0 && std::chrono::steady_clock::now() < deadline) {
    writer.write(c);  // best effort: repeat until one arrives
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(got.load(), 640u * 480u * 16u);
}

// The camera streams are declared bounded: that is what lets Fast DDS deliver them between
// processes of one host by data-sharing (config/dds/qos.xml, iwm_stream_*). Losing the bound
// would silently fall back to copying 5 MB per frame through the transport.
TEST(Topics, CameraStreamsAreBoundedForDataSharing) {
  PubSubOf<msg::PointCloud>::type cloud;
  PubSubOf<msg::Image>::type image;
  EXPECT_TRUE(cloud.is_bounded());
  EXPECT_TRUE(image.is_bounded());
  EXPECT_FALSE(cloud.m_isGetKeyDefined);  // data-sharing needs unkeyed topics
  EXPECT_FALSE(image.m_isGetKeyDefined);
  EXPECT_EQ(cloud.m_typeSize, 8u + kMaxPointCloudDataBytes + kStreamMetadataBytes);
  EXPECT_EQ(image.m_typeSize, 8u + kMaxImageDataBytes + kStreamMetadataBytes);
  EXPECT_STREQ(cloud.getName(), "iwm::msg::PointCloud");  // same type for every DDS tool
  EXPECT_EQ(topics::kPointCloud.qos, QosClass::Stream);
  EXPECT_EQ(topics::kImage.qos, QosClass::Stream);
}

TEST(Qos, StreamClassUsesDataSharingWithASmallPool) {
  Participant p(opts(150, "qos_stream"));
  const auto w = writer_qos(p, QosClass::Stream);
  const auto r = reader_qos(p, QosClass::Stream);
  EXPECT_EQ(w.reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(w.data_sharing().kind(), fdds::AUTO);
  EXPECT_EQ(r.data_sharing().kind(), fdds::AUTO);
  // The pool is max_samples + extra_samples frames of the type's maximum size.
  EXPECT_EQ(w.resource_limits().max_samples, 2);
  EXPECT_EQ(w.resource_limits().extra_samples, 4);
  EXPECT_LE(r.history().depth, w.history().depth);
  EXPECT_EQ(w.endpoint().history_memory_policy,
            eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE);
  EXPECT_LE(w.reliability().max_blocking_time.seconds, 0);
  // Written from the camera's thread: no hop through an asynchronous sender.
  EXPECT_EQ(w.publish_mode().kind, fdds::SYNCHRONOUS_PUBLISH_MODE);
}

TEST(Endpoints, ACloudBeyondItsBoundIsRefusedNotSent) {
  Participant pub(opts(154, "pub"));
  Writer<msg::PointCloud> writer(pub, topics::kPointCloud);
  msg::PointCloud c;
  c.width(1);
  c.height(1);
  c.point_step(16);
  c.row_step(16);
  c.data().assign(kMaxPointCloudDataBytes + kStreamMetadataBytes, 1);
  EXPECT_FALSE(writer.write(c));
  c.data().assign(kMaxPointCloudDataBytes, 1);  // the largest cloud still goes
  EXPECT_TRUE(writer.write(c));
}

TEST(Convert, TimeAndTransformsRoundTrip) {
  for (common::TimeNs t : {0LL, 1LL, 1500000000LL, -1LL, -1500000001LL}) {
    EXPECT_EQ(from_msg_time(to_msg_time(t)), t);
    EXPECT_LT(to_msg_time(t).nanosec(), 1000000000u);
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.rotate(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  T.translation() = Eigen::Vector3d(0.1, -0.2, 0.3);
  const auto m = to_msg(T);
  EXPECT_TRUE(is_rigid(m));
  EXPECT_TRUE(from_msg(m).isApprox(T));
  msg::Transform bad = m;
  bad.m()[0] = 2.0;
  EXPECT_FALSE(is_rigid(bad));
  bad = m;
  bad.m()[5] = std::nan("");
  EXPECT_FALSE(is_rigid(bad));
}

}  // namespace
}  // namespace iwm::dds

namespace iwm::dds {
namespace {

TEST(Endpoints, RetiredCommandsAreNotReplayedToALateJoiner) {
  Participant pub(opts(154, "pub"));
  Writer<msg::UgvMission> writer(pub, topics::kUgvMission);
  std::uint64_t seq = 0;
  msg::UgvMission done, open;
  done.mission_id("m1");
  done.header(make_header(1, "greenhouse", seq));
  open.mission_id("m2");
  open.header(make_header(2, "greenhouse", seq));
  ASSERT_TRUE(writer.write(done));
  ASSERT_TRUE(writer.write(open));
  ASSERT_TRUE(writer.retire(done));
  Participant sub(opts(154, "sub"));
  Reader<msg::UgvMission> reader(sub, topics::kUgvMission);
  ASSERT_TRUE(reader.wait_for_matched(1, 10s));
  std::set<std::string> got;
  const auto deadline = std::chrono::steady_clock::now() + 3s;
  while (std::chrono::steady_clock::now() < deadline) {
    if (auto m = reader.take_one(100ms)) got.insert(m->mission_id());
  }
  EXPECT_EQ(got, std::set<std::string>{"m2"});
}

}  // namespace
}  // namespace iwm::dds
