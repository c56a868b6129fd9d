// The arm adapter over real Fast DDS on loopback (domain 167, see docs/testing.md): a sampling
// request runs through approach/descend/hold/retract on the container's simulated soil, state
// and feedback come at their rates, a repeated id is answered from the stored result, bad
// requests are refused, a cancel retracts.
#include "arm_node.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "iwm/arm/params.hpp"
#include "iwm/arm/pose.hpp"
#include "iwm/dds/convert.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm::arm {
namespace {

using namespace std::chrono_literals;
namespace msg = iwm::msg;
namespace t = iwm::dds::topics;

constexpr int kDomain = 167;
constexpr int kScaledDomain = 169;  // the time-scale test (runs beside the other)

struct Peer {
  explicit Peer(int domain = kDomain)
      : participant([domain] {
          iwm::dds::ParticipantOptions o;
          o.domain = domain;
          o.name = "arm_test_peer";
          return o;
        }()),
        requests(participant, t::kSampleRequest),
        truth(participant, t::kSimTruth),
        results(participant, t::kSampleResult,
                [this](const msg::SampleResult& r) {
                  std::lock_guard<std::mutex> l(mutex);
                  got.push_back(r);
                }),
        feedback(participant, t::kSampleFeedback,
                 [this](const msg::SampleFeedback& f) {
                   feedback_count++;
                   if (f.phase() == msg::SamplePhase::SAMPLE_PHASE_HOLD) saw_hold = true;
                 }),
        state(participant, t::kArmState, [this](const msg::ArmState& s) {
          state_count++;
          std::lock_guard<std::mutex> l(mutex);
          last_state = s;
        }) {}

  std::optional<msg::SampleResult> wait_result(const std::string& id, std::size_t nth,
                                               std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      {
        std::lock_guard<std::mutex> l(mutex);
        std::size_t n = 0;
        for (const auto& r : got) {
          if (r.request_id() == id && ++n == nth) return r;
        }
      }
      std::this_thread::sleep_for(10ms);
    }
    return std::nullopt;
  }

  iwm::dds::Participant participant;
  iwm::dds::Writer<msg::SampleRequest> requests;
  iwm::dds::Writer<msg::SimTruth> truth;
  std::mutex mutex;
  std::vector<msg::SampleResult> got;
  msg::ArmState last_state;
  std::atomic<int> feedback_count{0}, state_count{0};
  std::atomic<bool> saw_hold{false};
  iwm::dds::Reader<msg::SampleResult> results;
  iwm::dds::Reader<msg::SampleFeedback> feedback;
  iwm::dds::Reader<msg::ArmState> state;
};

msg::SampleRequest request(const std::string& id, double z) {
  msg::SampleRequest r;
  r.request_id(id);
  r.container_id("c1");
  r.target(iwm::dds::to_msg(Eigen::Vector3d(0.0, 0.48, z)));
  r.surface_normal(iwm::dds::to_msg(Eigen::Vector3d::UnitZ()));
  r.force_n(10.0);
  r.max_depth_m(0.08);
  r.hold_s(0.5);
  r.cancel(false);
  return r;
}

// The container's true soil as the sim publishes it: 3,000 N/m, surface 0.12 m above the
// table, no stone; then time for the arm to take it in.
void write_truth(Peer& peer) {
  msg::SimTruth truth;
  truth.container_id("c1");
  truth.soil_stiffness_n_per_m(3000.0);
  truth.soil_surface_height_m(0.12);
  truth.stone_depth_m(0.0);
  peer.truth.write(truth);
  std::this_thread::sleep_for(300ms);
}

TEST(ArmNode, SamplesDedupesRefusesAndCancelsOverDds) {
  const iwm::common::Workstation ws;
  ArmConfig config = default_arm_config();
  config.state.database = ":memory:";  // hermetic: no ledger of an earlier run
  config.sampler.approach_velocity_m_s = 0.5;  // keep the test short; the control is unchanged
  config.sampler.retract_velocity_m_s = 0.15;
  config.sampler.max_acceleration_m_s2 = 4.0;
  ArmNode node(config, ws, {kDomain, "iwm_arm_test", ""});
  node.start();
  Peer peer;
  ASSERT_TRUE(peer.requests.wait_for_matched(1, 5s));
  ASSERT_TRUE(peer.truth.wait_for_matched(1, 5s));

  // The container's true soil: 3,000 N/m, surface 0.12 m above the table; the estimate in the
  // request is 5 mm too high.
  write_truth(peer);

  const int states_before = peer.state_count.load();
  const auto t0 = std::chrono::steady_clock::now();
  peer.requests.write(request("s1", ws.table_z + 0.125));
  const auto r1 = peer.wait_result("s1", 1, 30s);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r1.has_value());
  EXPECT_EQ(r1->status(), "ok") << r1->reason();
  EXPECT_NEAR(r1->final_force_n(), 10.0, 0.2);
  EXPECT_LE(r1->peak_force_n(), 12.0);
  EXPECT_NEAR(r1->soil_compliance_m_per_n(), 1.0 / 3000.0 + 1e-5, 0.1 / 3000.0);
  EXPECT_NEAR(r1->surface_offset_m(), -0.005, 0.002);
  EXPECT_GT(r1->trace().size(), 100u);
  EXPECT_TRUE(peer.saw_hold.load());
  // Rates (generous floors: this is a shared 2-core machine).
  EXPECT_GE((peer.state_count.load() - states_before) / elapsed, 100.0 * 0.8);
  EXPECT_GE(peer.feedback_count.load() / elapsed, 50.0 * 0.8);
  // Back at the observation pose: the state turns idle within a few state periods.
  std::string mode;
  for (int i = 0; i < 100 && mode != "idle"; ++i) {
    std::this_thread::sleep_for(10ms);
    std::lock_guard<std::mutex> l(peer.mutex);
    mode = peer.last_state.mode();
    EXPECT_TRUE(iwm::dds::is_rigid(peer.last_state.T_base_flange(), 1e-6));
  }
  EXPECT_EQ(mode, "idle");

  // The same id again: answered from the stored result at once, not executed again.
  const auto t1 = std::chrono::steady_clock::now();
  peer.requests.write(request("s1", ws.table_z + 0.125));
  const auto r1b = peer.wait_result("s1", 2, 3s);
  ASSERT_TRUE(r1b.has_value());
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count(), 1.5);
  EXPECT_EQ(r1b->final_force_n(), r1->final_force_n());

  // Refused: NaN target, force above the limit.
  auto bad = request("s2", std::numeric_limits<double>::quiet_NaN());
  peer.requests.write(bad);
  const auto r2 = peer.wait_result("s2", 1, 3s);
  ASSERT_TRUE(r2.has_value());
  EXPECT_EQ(r2->status(), "rejected");
  EXPECT_NE(r2->reason().find("finite"), std::string::npos) << r2->reason();
  auto strong = request("s3", ws.table_z + 0.12);
  strong.force_n(40.0);
  peer.requests.write(strong);
  const auto r3 = peer.wait_result("s3", 1, 3s);
  ASSERT_TRUE(r3.has_value());
  EXPECT_EQ(r3->status(), "rejected");

  // Cancel during the approach.
  peer.requests.write(request("s4", ws.table_z + 0.12));
  std::this_thread::sleep_for(400ms);
  auto cancel = request("s4", ws.table_z + 0.12);
  cancel.cancel(true);
  peer.requests.write(cancel);
  const auto r4 = peer.wait_result("s4", 1, 15s);
  ASSERT_TRUE(r4.has_value());
  EXPECT_EQ(r4->status(), "cancelled");

  node.stop();
  const LoopStats s = node.loop_stats();
  EXPECT_GT(s.ticks, 1000);
}

// In a simulation faster than real time the simulated arm moves on the simulation's time
// (sim.time_scale): the same insertion at 20x takes a fraction of the wall time and measures
// the same soil.
struct TimedResult {
  std::optional<msg::SampleResult> result;
  double wall_s = 0.0;
};

TimedResult sample_once(const ArmConfig& config, const std::string& id) {
  const iwm::common::Workstation ws;
  ArmNode node(config, ws, {kScaledDomain, "iwm_arm_test_" + id, ""});
  node.start();
  Peer peer(kScaledDomain);
  TimedResult out;
  if (!peer.requests.wait_for_matched(1, 5s) || !peer.truth.wait_for_matched(1, 5s)) return out;
  write_truth(peer);
  const auto t0 = std::chrono::steady_clock::now();
  peer.requests.write(request(id, ws.table_z + 0.125));
  out.result = peer.wait_result(id, 1, 60s);
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  node.stop();
  return out;
}

TEST(ArmNode, SimulatedArmRunsOnTheSimulationsTime) {
  ArmConfig config = default_arm_config();
  config.state.database = ":memory:";
  const TimedResult real = sample_once(config, "real-1");
  config.service.time_scale = 20.0;
  const TimedResult fast = sample_once(config, "fast-1");
  ASSERT_TRUE(real.result.has_value());
  ASSERT_TRUE(fast.result.has_value());
  ASSERT_EQ(real.result->status(), "ok") << real.result->reason();
  ASSERT_EQ(fast.result->status(), "ok") << fast.result->reason();
  // The motion is the same in simulated time (the soil it measures, its settling time, its
  // trace); the wall time a fraction of it (the DDS round trip stays: a generous bound on a
  // shared machine).
  const auto& a = *real.result;
  const auto& b = *fast.result;
  EXPECT_NEAR(b.soil_compliance_m_per_n(), a.soil_compliance_m_per_n(), 0.05 * a.soil_compliance_m_per_n());
  EXPECT_NEAR(b.settling_time_s(), a.settling_time_s(), 0.1 * a.settling_time_s() + 0.05);
  EXPECT_NEAR(static_cast<double>(b.trace().size()), static_cast<double>(a.trace().size()),
              0.1 * static_cast<double>(a.trace().size()));
  EXPECT_GT(real.wall_s, 2.0);
  EXPECT_LT(fast.wall_s, real.wall_s / 4.0) << "real time " << real.wall_s << " s, x20 " << fast.wall_s << " s";
}

}  // namespace
}  // namespace iwm::arm

namespace iwm::arm {
namespace {

// Multi-view capture (issue 13): the camera asks for a view, the arm goes there (its own view
// plan), answers ok and reports the view's pose with mode "viewing"; a repeat is answered
// again, a bad index refused, and a view asked while sampling is "busy". Domain 220.
TEST(ArmNode, ViewRequestsMoveTheCameraAndAreRefusedWhileSampling) {
  constexpr int kViewDomain = 220;
  iwm::common::Workstation ws;
  ws.T_flange_camera.translation() = Eigen::Vector3d(0.05, 0.0, 0.04);
  ArmConfig config = default_arm_config();
  config.state.database = ":memory:";
  config.service.view_speed_m_s = 1.0;
  ArmNode node(config, ws, {kViewDomain, "iwm_arm_test_views", ""});
  node.start();
  Peer peer(kViewDomain);
  iwm::dds::Writer<msg::ViewRequest> views(peer.participant, t::kViewRequest);
  std::mutex m;
  std::vector<msg::ViewResult> answers;
  iwm::dds::Reader<msg::ViewResult> results(peer.participant, t::kViewResult,
                                            [&](const msg::ViewResult& r) {
                                              std::lock_guard<std::mutex> l(m);
                                              answers.push_back(r);
                                            });
  ASSERT_TRUE(views.wait_for_matched(1, 5s));
  ASSERT_TRUE(results.wait_for_matched(1, 5s));
  auto wait_answer = [&](const std::string& id, std::size_t nth) -> std::optional<msg::ViewResult> {
    const auto end = std::chrono::steady_clock::now() + 10s;
    while (std::chrono::steady_clock::now() < end) {
      {
        std::lock_guard<std::mutex> l(m);
        std::size_t n = 0;
        for (const auto& a : answers) {
          if (a.request_id() == id && ++n == nth) return a;
        }
      }
      std::this_thread::sleep_for(10ms);
    }
    return std::nullopt;
  };
  auto ask = [&](const std::string& id, std::uint32_t index, std::uint32_t k) {
    msg::ViewRequest r;
    r.request_id(id);
    r.container_id("c1");
    r.view_index(index);
    r.views(k);
    views.write(r);
  };
  const Eigen::Vector3d home =
      (observation_flange_pose(ws) * ws.T_flange_camera).translation();
  ask("cap/view-1", 1, 3);
  const auto a1 = wait_answer("cap/view-1", 1);
  ASSERT_TRUE(a1) << "no ViewResult";
  EXPECT_EQ(a1->status(), "ok") << a1->reason();
  EXPECT_EQ(a1->view_index(), 1u);
  // The state names the view and puts the camera where the plan has it: another side of the pot.
  const auto until = std::chrono::steady_clock::now() + 5s;
  msg::ArmState st;
  while (std::chrono::steady_clock::now() < until) {
    {
      std::lock_guard<std::mutex> l(peer.mutex);
      st = peer.last_state;
    }
    if (st.mode() == "viewing" && st.active_request_id() == "cap/view-1") break;
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_EQ(st.mode(), "viewing");
  ASSERT_EQ(st.active_request_id(), "cap/view-1");
  const Eigen::Vector3d cam = (iwm::dds::from_msg(st.T_base_flange()) * ws.T_flange_camera).translation();
  EXPECT_GT((cam - home).norm(), 0.3);
  EXPECT_LT((iwm::dds::from_msg(st.T_base_flange()).translation() -
             iwm::dds::from_msg(a1->T_base_flange()).translation()).norm(), 1e-6);
  // A repeat gets the same answer; a bad index is refused.
  ask("cap/view-1", 1, 3);
  const auto again = wait_answer("cap/view-1", 2);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status(), "ok");
  ask("cap/view-9", 9, 3);
  const auto bad = wait_answer("cap/view-9", 1);
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status(), "rejected");
  // While sampling: busy.
  write_truth(peer);
  peer.requests.write(request("s-busy", ws.table_z + 0.125));
  std::this_thread::sleep_for(300ms);
  ask("cap2/view-0", 0, 3);
  const auto busy = wait_answer("cap2/view-0", 1);
  ASSERT_TRUE(busy);
  EXPECT_EQ(busy->status(), "busy") << busy->reason();
  ASSERT_TRUE(peer.wait_result("s-busy", 1, 30s));
  node.stop();
}

// The backend comes from the config through make_arm_device; a name this build lacks stops
// the node with the reason before any control thread runs.
TEST(ArmNode, BackendNotBuiltIsRefusedWithTheReason) {
  ArmConfig config = default_arm_config();
  config.state.database = ":memory:";
  config.service.backend = "franka";
  const iwm::common::Workstation ws;
  try {
    ArmNode node(config, ws, {kDomain, "iwm_arm_test_backend", ""});
    FAIL() << "an arm without its backend started";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("arm.backend 'franka' is not built"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace iwm::arm
