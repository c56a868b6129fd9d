// iwm_sim and iwm_ugv adapters over real Fast DDS on loopback (domain 181): a FETCH brings a
// container to the workstation (SimTruth.at_workstation), an irrigation command is applied
// once (a repeated id republishes its event, the world gets the water once), a RETURN clears
// the flag, a malformed mission is rejected with a reason.
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/topics.hpp"
#include "iwm/sim/sim_node.hpp"
#include "iwm/ugv/ugv_node.hpp"

namespace {

using namespace std::chrono_literals;
namespace topics = iwm::dds::topics;
constexpr int kDomain = 181;

bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return pred();
}

TEST(SimUgvDds, FetchIrrigateReturnOverDds) {
  const auto gh =
      iwm::common::load_greenhouse(std::string(IWM_TEST_CONFIG_DIR) + "/sections/greenhouse.yaml");
  iwm::sim::WorldParams wp;
  wp.initial_depletion_raw_min = wp.initial_depletion_raw_max = 0.8;
  iwm::sim::SimNodeOptions so;
  so.domain = kDomain;
  so.service.speedup = 1.0;  // ET over the test's seconds is negligible
  so.service.wall_period_s = 0.02;
  so.service.truth_rate_hz = 2.0;
  iwm::sim::SimNode sim(iwm::sim::World(gh, wp, 1), so);

  iwm::ugv::UgvParams up;
  auto backend = std::make_unique<iwm::ugv::SimulatedBackend>(gh.layout.ugv_home, up.path,
                                                              up.speed_m_per_s, up.failures);
  iwm::ugv::UgvNodeOptions uo;
  uo.domain = kDomain;
  uo.service.time_scale = 200.0;
  iwm::ugv::UgvNode ugv(std::make_unique<iwm::ugv::UgvCore>(gh, up, std::move(backend)), uo);

  iwm::dds::ParticipantOptions po;
  po.domain = kDomain;
  po.name = "sim_ugv_test";
  iwm::dds::Participant p(po);
  std::mutex m;
  std::vector<iwm::msg::UgvStatus> statuses;
  std::vector<iwm::msg::IrrigationEvent> events;
  std::map<std::string, iwm::msg::SimTruth> truth;
  std::vector<iwm::msg::SimClock> clocks;
  iwm::dds::Reader<iwm::msg::UgvStatus> rs(p, topics::kUgvStatus, [&](const auto& s) {
    std::lock_guard<std::mutex> l(m);
    statuses.push_back(s);
  });
  iwm::dds::Reader<iwm::msg::IrrigationEvent> re(p, topics::kIrrigationEvent, [&](const auto& e) {
    std::lock_guard<std::mutex> l(m);
    events.push_back(e);
  });
  iwm::dds::Reader<iwm::msg::SimTruth> rt(p, topics::kSimTruth, [&](const auto& t) {
    std::lock_guard<std::mutex> l(m);
    truth[t.container_id()] = t;
  });
  iwm::dds::Reader<iwm::msg::SimClock> rc(p, topics::kSimClock, [&](const auto& c) {
    std::lock_guard<std::mutex> l(m);
    clocks.push_back(c);
  });
  iwm::dds::Writer<iwm::msg::UgvMission> wm(p, topics::kUgvMission);
  iwm::dds::Writer<iwm::msg::IrrigationCommand> wc(p, topics::kIrrigationCommand);
  sim.start();
  ugv.start();
  ASSERT_TRUE(wm.wait_for_matched(1, 5s));
  ASSERT_TRUE(wc.wait_for_matched(1, 5s));

  auto status_of = [&](const std::string& id, iwm::msg::MissionState st) {
    return [&, id, st] {
      std::lock_guard<std::mutex> l(m);
      for (const auto& s : statuses) {
        if (s.mission_id() == id && s.mission_state() == st) return true;
      }
      return false;
    };
  };
  auto truth_of = [&](const std::string& id) {
    std::lock_guard<std::mutex> l(m);
    return truth[id];
  };
  ASSERT_TRUE(wait_until([&] { return truth_of("pepper-01").container_id() == "pepper-01"; }, 5s));
  ASSERT_TRUE(wait_until(
      [&] {
        std::lock_guard<std::mutex> l(m);
        return !clocks.empty();
      },
      5s));
  EXPECT_FALSE(truth_of("pepper-01").at_workstation());

  iwm::msg::UgvMission fetch;
  fetch.mission_id("m1");
  fetch.type(iwm::msg::MissionType::MISSION_FETCH);
  fetch.container_id("pepper-01");
  wm.write(fetch);
  ASSERT_TRUE(wait_until(status_of("m1", iwm::msg::MissionState::MISSION_SUCCEEDED), 10s));
  ASSERT_TRUE(wait_until([&] { return truth_of("pepper-01").at_workstation(); }, 5s));
  EXPECT_FALSE(truth_of("pepper-02").at_workstation());

  const auto spec = *gh.find("pepper-01");
  const double before = truth_of("pepper-01").depletion_mm();
  ASSERT_GT(before, spec.raw_mm() * 0.7);
  iwm::msg::IrrigationCommand cmd;
  cmd.command_id("k1");
  cmd.container_id("pepper-01");
  cmd.volume_l(spec.litres_for_mm(3.0));
  wc.write(cmd);
  auto applied_count = [&] {
    std::lock_guard<std::mutex> l(m);
    int n = 0;
    for (const auto& e : events) n += e.command_id() == "k1" && e.status() == "applied";
    return n;
  };
  ASSERT_TRUE(wait_until([&] { return applied_count() >= 1; }, 10s));
  ASSERT_TRUE(wait_until([&] { return truth_of("pepper-01").depletion_mm() < before - 2.9; }, 5s));
  const double after = truth_of("pepper-01").depletion_mm();
  EXPECT_NEAR(after, before - 3.0, 0.05);

  // A repeated id: the event comes again, the water does not.
  wc.write(cmd);
  ASSERT_TRUE(wait_until([&] { return applied_count() >= 2; }, 5s));
  std::this_thread::sleep_for(1200ms);  // at least one periodic SimTruth
  EXPECT_NEAR(truth_of("pepper-01").depletion_mm(), after, 0.05);

  iwm::msg::UgvMission bad;
  bad.mission_id("m-bad");
  bad.type(iwm::msg::MissionType::MISSION_FETCH);
  bad.container_id("no-such-pot");
  wm.write(bad);
  ASSERT_TRUE(wait_until(status_of("m-bad", iwm::msg::MissionState::MISSION_REJECTED), 5s));
  {
    std::lock_guard<std::mutex> l(m);
    bool has_reason = false;
    for (const auto& s : statuses) {
      if (s.mission_id() == "m-bad") {
        has_reason |= s.reason().find("unknown container") != std::string::npos;
      }
    }
    EXPECT_TRUE(has_reason);
  }

  iwm::msg::UgvMission back;
  back.mission_id("m2");
  back.type(iwm::msg::MissionType::MISSION_RETURN);
  back.container_id("pepper-01");
  wm.write(back);
  ASSERT_TRUE(wait_until(status_of("m2", iwm::msg::MissionState::MISSION_SUCCEEDED), 10s));
  ASSERT_TRUE(wait_until([&] { return !truth_of("pepper-01").at_workstation(); }, 5s));
  {
    std::lock_guard<std::mutex> l(m);
    EXPECT_DOUBLE_EQ(clocks.back().speedup(), 1.0);
    EXPECT_EQ(statuses.back().ugv_id(), "ugv1");
  }
  ugv.stop();
  sim.stop();
}

}  // namespace
