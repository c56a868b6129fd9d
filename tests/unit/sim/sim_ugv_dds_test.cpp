// iwm_sim and iwm_ugv adapters over real Fast DDS on loopback (domain 181): a FETCH brings a
// container to the workstation (SimTruth.at_workstation), an irrigation command is applied
// once (a repeated id republishes its event, the world gets the water once), a RETURN clears
// the flag, a malformed mission is rejected with a reason.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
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
  fetch.ugv_id("ugv1");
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
  cmd.ugv_id("ugv1");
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
  bad.ugv_id("ugv1");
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

  // A fleet shares the topic: a mission for another UGV is not this one's (no status, the
  // container stays); one that names no UGV is refused with the reason.
  iwm::msg::UgvMission other;
  other.mission_id("m-other");
  other.type(iwm::msg::MissionType::MISSION_RETURN);
  other.container_id("pepper-01");
  other.ugv_id("ugv2");
  wm.write(other);
  iwm::msg::UgvMission nobody = other;
  nobody.mission_id("m-nobody");
  nobody.ugv_id("");
  wm.write(nobody);
  ASSERT_TRUE(wait_until(status_of("m-nobody", iwm::msg::MissionState::MISSION_REJECTED), 5s));
  std::this_thread::sleep_for(500ms);
  {
    std::lock_guard<std::mutex> l(m);
    bool says_why = false;
    for (const auto& s : statuses) {
      EXPECT_NE(s.mission_id(), "m-other") << "a mission for ugv2 answered by ugv1";
      if (s.mission_id() == "m-nobody") says_why |= s.reason().find("ugv_id is empty") != std::string::npos;
    }
    EXPECT_TRUE(says_why);
  }
  EXPECT_TRUE(truth_of("pepper-01").at_workstation());

  iwm::msg::UgvMission back;
  back.mission_id("m2");
  back.type(iwm::msg::MissionType::MISSION_RETURN);
  back.container_id("pepper-01");
  back.ugv_id("ugv1");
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

// The climate station and the forecast on the wire (domain 182): samples every
// station_period_s of simulated time with sim-time stamps and plausible values, a 48-hour
// forecast of consecutive hours, both what another DDS tool subscribes to.
TEST(SimDds, PublishesTheClimateStationAndItsForecast) {
  constexpr int kClimateDomain = 182;
  const auto gh =
      iwm::common::load_greenhouse(std::string(IWM_TEST_CONFIG_DIR) + "/sections/greenhouse.yaml");
  iwm::sim::WorldParams wp;
  wp.start_time_s = 10 * 3600.0;  // 10 h: the sun is up
  iwm::sim::SimNodeOptions so;
  so.domain = kClimateDomain;
  so.service.speedup = 6000.0;  // a sample every 0.1 s of wall time
  so.service.wall_period_s = 0.02;
  iwm::sim::SimNode sim(iwm::sim::World(gh, wp, 3), so);

  iwm::dds::ParticipantOptions po;
  po.domain = kClimateDomain;
  po.name = "climate_test";
  iwm::dds::Participant p(po);
  std::mutex m;
  std::vector<iwm::msg::ClimateSample> samples;
  std::vector<iwm::msg::ClimateForecast> forecasts;
  iwm::dds::Reader<iwm::msg::ClimateSample> rs(p, topics::kClimate, [&](const auto& s) {
    std::lock_guard<std::mutex> l(m);
    samples.push_back(s);
  });
  iwm::dds::Reader<iwm::msg::ClimateForecast> rf(p, topics::kClimateForecast, [&](const auto& f) {
    std::lock_guard<std::mutex> l(m);
    forecasts.push_back(f);
  });
  sim.start();
  ASSERT_TRUE(wait_until(
      [&] {
        std::lock_guard<std::mutex> l(m);
        return samples.size() >= 20 && !forecasts.empty();
      },
      20s));
  sim.stop();
  std::lock_guard<std::mutex> l(m);
  double last = -1.0;
  for (const auto& s : samples) {
    EXPECT_EQ(s.station_id(), "greenhouse");
    const double t = static_cast<double>(s.header().stamp().sec()) + s.header().stamp().nanosec() * 1e-9;
    EXPECT_GE(t, 10 * 3600.0 - 1.0);
    if (last >= 0.0) {  // on the station's 600 s grid, in order (best effort may drop one)
      EXPECT_GT(t, last);
      EXPECT_NEAR(std::remainder(t - last, 600.0), 0.0, 1e-3);
    }
    last = t;
    EXPECT_GT(s.air_temperature_c(), 10.0);
    EXPECT_LT(s.air_temperature_c(), 45.0);
    EXPECT_GE(s.relative_humidity_pct(), 0.0);
    EXPECT_LE(s.relative_humidity_pct(), 100.0);
    EXPECT_GE(s.solar_radiation_w_m2(), 0.0);
    EXPECT_LT(s.solar_radiation_w_m2(), 1000.0);
  }
  const auto& f = forecasts.front();
  ASSERT_EQ(f.hours().size(), 48u);
  for (std::size_t i = 1; i < f.hours().size(); ++i) {
    EXPECT_EQ(f.hours()[i].start().sec() - f.hours()[i - 1].start().sec(), 3600);
  }
}
