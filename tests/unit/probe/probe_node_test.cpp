// The probe adapter over real Fast DDS on loopback (domain 164, see docs/testing.md).
#include "iwm/probe/probe_node.hpp"

#include <gtest/gtest.h>

#include "pty_device.hpp"
#include "temp_db.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/topics.hpp"
#include "iwm/probe/serial.hpp"

namespace iwm::probe {
namespace {

using namespace std::chrono_literals;

constexpr int kDomain = 164;

std::optional<msg::ProbeReading> wait_for(dds::Reader<msg::ProbeReading>& r,
                                          const std::string& request_id,
                                          std::uint64_t min_seq = 0) {
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  while (std::chrono::steady_clock::now() < deadline) {
    auto s = r.take_one(200ms);
    if (s && s->request_id() == request_id && s->header().seq() >= min_seq) return s;
  }
  return std::nullopt;
}

msg::ProbeRequest request(const std::string& id, const std::string& container, double depth) {
  msg::ProbeRequest q;
  q.request_id(id);
  q.container_id(container);
  q.insertion_depth_m(depth);
  q.window_s(0.2);
  return q;
}

using iwm::testing::temp_db;

ProbeConfig test_config(const std::string& db) {
  ProbeConfig cfg = probe_config_from(probe_schema().defaults());
  cfg.pace_realtime = false;
  cfg.state.database = db;
  cfg.state_scope = "domain-164";
  return cfg;
}

TEST(ProbeNode, ReadsRejectsAndDeduplicatesOverDds) {
  dds::ParticipantOptions po;
  po.domain = kDomain;
  po.name = "probe_node_test";
  dds::Participant node_participant(po);
  ProbeNode node(node_participant, test_config(":memory:"));

  po.name = "probe_node_test_peer";
  dds::Participant peer(po);
  dds::Writer<msg::SimTruth> truth(peer, dds::topics::kSimTruth);
  dds::Writer<msg::ProbeRequest> requests(peer, dds::topics::kProbeRequest);
  dds::Reader<msg::ProbeReading> readings(peer, dds::topics::kProbeReading);
  ASSERT_TRUE(requests.wait_for_matched(1, 5s));
  ASSERT_TRUE(readings.wait_for_matched(1, 5s));

  msg::SimTruth t;
  t.container_id("c7");
  t.texture("fine");
  t.vwc(0.30);
  ASSERT_TRUE(truth.write(t));
  std::this_thread::sleep_for(300ms);  // truth before the request (different topics)

  ASSERT_TRUE(requests.write(request("r1", "c7", 0.03)));
  auto r1 = wait_for(readings, "r1");
  ASSERT_TRUE(r1);
  EXPECT_EQ(r1->container_id(), "c7");
  EXPECT_EQ(r1->quality(), "ok") << r1->reason();
  EXPECT_EQ(r1->texture(), "fine");
  EXPECT_NEAR(r1->vwc(), 0.30, 0.03);
  EXPECT_EQ(r1->samples(), 10u);

  // The same id again: the stored reading comes back, not a new read (new noise would differ).
  ASSERT_TRUE(requests.write(request("r1", "c7", 0.03)));
  auto again = wait_for(readings, "r1");
  ASSERT_TRUE(again);
  EXPECT_DOUBLE_EQ(again->raw(), r1->raw());
  EXPECT_EQ(again->header().seq(), r1->header().seq());

  ASSERT_TRUE(requests.write(request("r2", "c7", 0.0)));  // arm never touched the soil
  auto r2 = wait_for(readings, "r2");
  ASSERT_TRUE(r2);
  EXPECT_EQ(r2->quality(), "not_inserted");

  ASSERT_TRUE(requests.write(request("r3", "ghost", 0.03)));
  auto r3 = wait_for(readings, "r3");
  ASSERT_TRUE(r3);
  EXPECT_EQ(r3->quality(), "rejected");
  EXPECT_NE(r3->reason().find("ghost"), std::string::npos);

  msg::ProbeRequest bad = request("r4", "c7", std::nan(""));
  ASSERT_TRUE(requests.write(bad));
  auto r4 = wait_for(readings, "r4");
  ASSERT_TRUE(r4);
  EXPECT_EQ(r4->quality(), "rejected");
  EXPECT_NE(r4->reason().find("not finite"), std::string::npos) << r4->reason();
  node.stop();
}

// A probe restarted on the same state file republishes the stored reading of an executed
// request id instead of reading again; the same id with another container/depth is refused.
// (The sim backend is seeded: a fresh read after a restart would repeat the first raw value,
// so "not read again" is checked by the executed count and the original stamp.)
TEST(ProbeNode, RepeatedIdAfterRestartRepublishesTheStoredReading) {
  const std::string db = temp_db("restart.db");
  dds::ParticipantOptions po;
  po.domain = kDomain;
  po.name = "probe_restart_peer";
  dds::Participant peer(po);
  dds::Writer<msg::SimTruth> truth(peer, dds::topics::kSimTruth);
  dds::Writer<msg::ProbeRequest> requests(peer, dds::topics::kProbeRequest);
  dds::Reader<msg::ProbeReading> readings(peer, dds::topics::kProbeReading);
  msg::SimTruth t;
  t.container_id("c9");
  t.texture("coarse");
  t.vwc(0.12);

  std::optional<msg::ProbeReading> first;
  for (int run = 0; run < 2; ++run) {
    po.name = "probe_restart_node";
    dds::Participant node_participant(po);
    ProbeNode node(node_participant, test_config(db));
    EXPECT_EQ(node.state_path(), db);
    ASSERT_TRUE(requests.wait_for_matched(1, 5s));
    ASSERT_TRUE(readings.wait_for_matched(1, 5s));
    ASSERT_TRUE(truth.write(t));
    std::this_thread::sleep_for(300ms);
    ASSERT_TRUE(requests.write(request("visit-1/probe-1", "c9", 0.004)));
    auto r = wait_for(readings, "visit-1/probe-1");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->quality(), "ok") << r->reason();
    if (run == 0) {
      first = r;
      EXPECT_EQ(node.readings_executed(), 1u);
    } else {
      // Not read again: the very same sample (a new read would carry new noise and seq).
      EXPECT_EQ(node.readings_executed(), 0u);
      EXPECT_DOUBLE_EQ(r->raw(), first->raw());
      EXPECT_DOUBLE_EQ(r->vwc(), first->vwc());
      EXPECT_EQ(r->header().seq(), first->header().seq());
      EXPECT_EQ(r->header().stamp().sec(), first->header().stamp().sec());
      EXPECT_EQ(r->header().stamp().nanosec(), first->header().stamp().nanosec());
      // The id reused for another depth: refused (a later seq), nothing read.
      ASSERT_TRUE(requests.write(request("visit-1/probe-1", "c9", 0.005)));
      auto other = wait_for(readings, "visit-1/probe-1", first->header().seq() + 1);
      ASSERT_TRUE(other);
      EXPECT_EQ(node.readings_executed(), 0u);
      EXPECT_EQ(other->quality(), "rejected");
      EXPECT_NE(other->reason().find("reused"), std::string::npos) << other->reason();
      EXPECT_GT(other->header().seq(), first->header().seq());
      EXPECT_EQ(node.ledger_stats().conflicts, 1u);
    }
    node.stop();
  }
}

}  // namespace
}  // namespace iwm::probe

namespace iwm::probe {
namespace {

/// A device backend over DDS: the serial probe on a pty peer streaming at 100 Hz. The node
/// takes the container's texture from the registry and never subscribes to the world's truth
/// (only the simulated backend does); a port that cannot be opened stops the node with the
/// reason.
TEST(ProbeNode, SerialBackendReadsTheDeviceAndNotTheTruth) {
  const std::filesystem::path dir = std::filesystem::path(temp_db("serial")).parent_path();
  const std::filesystem::path link = dir / "ttyIWMNODE";
  ProbeConfig cfg = test_config(":memory:");
  cfg.backend = "serial";
  cfg.serial.device = link.string();
  cfg.serial.connect_timeout_s = 0.5;

  dds::ParticipantOptions po;
  po.domain = kDomain;
  po.name = "probe_serial_node";
  dds::Participant node_participant(po);
  try {
    ProbeNode absent(node_participant, cfg, {{"c1", Texture::Medium}});
    FAIL() << "a node without its port started";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("'serial' cannot start"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cannot open " + link.string()), std::string::npos)
        << e.what();
  }

  iwm::testing::PtyDevice dev(link);
  std::atomic<bool> streaming{true};
  std::thread firmware([&] {
    for (std::uint32_t seq = 0; streaming; ++seq) {
      dev.send(format_serial_line({seq & 0xFFFFu, 1900 + static_cast<int>(seq % 3), 23.0}) +
               "\r\n");
      std::this_thread::sleep_for(10ms);
    }
  });
  struct Join {
    std::atomic<bool>& flag;
    std::thread& t;
    ~Join() {
      flag = false;
      t.join();
    }
  } join{streaming, firmware};

  ProbeNode node(node_participant, cfg, {{"c1", Texture::Medium}});
  po.name = "probe_serial_peer";
  dds::Participant peer(po);
  dds::Writer<msg::SimTruth> truth(peer, dds::topics::kSimTruth);
  dds::Writer<msg::ProbeRequest> requests(peer, dds::topics::kProbeRequest);
  dds::Reader<msg::ProbeReading> readings(peer, dds::topics::kProbeReading);
  ASSERT_TRUE(requests.wait_for_matched(1, 5s));
  ASSERT_TRUE(readings.wait_for_matched(1, 5s));

  ASSERT_TRUE(requests.write(request("s1", "c1", 0.01)));
  auto r1 = wait_for(readings, "s1");
  ASSERT_TRUE(r1);
  EXPECT_EQ(r1->quality(), "ok") << r1->reason();
  EXPECT_EQ(r1->texture(), "medium");
  EXPECT_EQ(r1->samples(), 10u);
  EXPECT_GE(r1->raw(), 1900.0);
  EXPECT_LE(r1->raw(), 1902.0);
  EXPECT_NEAR(r1->temperature_c(), 23.0, 1e-9);

  ASSERT_TRUE(requests.write(request("s2", "nowhere", 0.01)));
  auto r2 = wait_for(readings, "s2");
  ASSERT_TRUE(r2);
  EXPECT_EQ(r2->quality(), "rejected");
  EXPECT_NE(r2->reason().find("not in the greenhouse registry"), std::string::npos)
      << r2->reason();
  // This node reads no truth; a sim-backend node on the same domain does (the check can fail).
  EXPECT_FALSE(truth.wait_for_matched(1, 1s));
  node.stop();
  ProbeNode sim(node_participant, test_config(":memory:"));
  EXPECT_TRUE(truth.wait_for_matched(1, 5s));
  sim.stop();
}

}  // namespace
}  // namespace iwm::probe
