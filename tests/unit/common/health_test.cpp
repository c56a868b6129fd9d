// iwm/health over real Fast DDS (domains 156-158): what a service says of itself, and the
// watchdog that restarts a service whose expected pair never matches while the peer is there.
// Its own executable: the watchdog requests the process-wide shutdown.
#include "iwm/dds/health.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <thread>

#include "iwm/common/shutdown.hpp"
#include "iwm/dds/cdr.hpp"

namespace iwm::dds {
namespace {

using namespace std::chrono_literals;

ParticipantOptions opts(int domain, const std::string& name) {
  ParticipantOptions o;
  o.domain = domain;
  o.name = name;
  return o;
}

std::optional<msg::Health> wait_health(Reader<msg::Health>& r, const std::string& service,
                                       const std::function<bool(const msg::Health&)>& ok,
                                       std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  std::optional<msg::Health> last;
  while (std::chrono::steady_clock::now() < until) {
    if (auto h = r.take_one(200ms); h && h->service() == service) {
      last = *h;
      if (ok(*h)) return h;
    }
  }
  return last;
}

TEST(Health, ASampleSaysWhatIsMissingAndWhatTheProcessCosts) {
  Participant svc(opts(156, "iwm_probe_under_test"));
  Participant peer(opts(156, "iwm_scheduler"));
  Reader<msg::Health> health_r(peer, topics::kHealth);
  Reader<msg::ProbeRequest> requests(svc, topics::kProbeRequest);
  std::uint64_t refused = 3;
  HealthOptions ho;
  ho.period_s = 0.2;
  HealthReporter h(svc, ho);
  expect_matched(h, requests, "reader iwm/probe/request", "iwm_scheduler");
  h.rejects([&] { return refused; });
  h.counter("readings", [] { return 7.0; });
  h.start();
  h.loop_tick(4.0);

  auto s = wait_health(health_r, "iwm_probe_under_test",
                       [](const msg::Health& m) { return !m.unmatched_peers().empty(); }, 5s);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->state(), "degraded");
  ASSERT_EQ(s->unmatched_peers().size(), 1u);
  EXPECT_EQ(s->unmatched_peers()[0], "reader iwm/probe/request");
  EXPECT_NE(s->detail().find("iwm_scheduler is discovered"), std::string::npos) << s->detail();
  EXPECT_EQ(s->rejects(), 3u);
  EXPECT_GT(s->resident_memory_bytes(), 1000000u);
  EXPECT_GT(s->pid(), 0u);
  EXPECT_DOUBLE_EQ(s->loop_time_ms(), 4.0);
  ASSERT_EQ(s->counters().size(), 1u);
  EXPECT_EQ(s->counters()[0].name(), "readings");

  // The scheduler's writer appears: matched, ok.
  Writer<msg::ProbeRequest> w(peer, topics::kProbeRequest);
  s = wait_health(health_r, "iwm_probe_under_test",
                  [](const msg::Health& m) { return m.state() == "ok"; }, 5s);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->state(), "ok") << s->detail();
  EXPECT_TRUE(s->unmatched_peers().empty());
  EXPECT_FALSE(h.restart_requested());
  EXPECT_EQ(resident_memory_bytes() > 0, true);
  EXPECT_FALSE(systemd_notify("STATUS=test"));  // not under systemd here
}

TEST(Health, APeerThatIsNotRunningIsNotAFaultToRestartFor) {
  Participant svc(opts(157, "iwm_camera_under_test"));
  Reader<msg::CaptureRequest> requests(svc, topics::kCaptureRequest);
  HealthOptions ho;
  ho.period_s = 0.1;
  ho.unmatched_timeout_s = 0.5;
  HealthReporter h(svc, ho);
  expect_matched(h, requests, "reader iwm/camera/capture_request", "iwm_scheduler");
  h.start();
  std::this_thread::sleep_for(1500ms);
  EXPECT_FALSE(h.restart_requested());
  EXPECT_FALSE(common::shutdown_requested());
  const auto s = h.snapshot();
  EXPECT_NE(s.detail().find("not discovered"), std::string::npos) << s.detail();
}

// A problem the service reports (the scheduler's database refusing writes) makes it degraded
// with the reason first in the detail, and clearing it makes it ok again.
TEST(Health, AReportedProblemDegradesTheStateUntilItIsCleared) {
  Participant svc(opts(159, "iwm_scheduler_under_test"));
  HealthReporter h(svc);
  h.start();
  EXPECT_EQ(h.snapshot().state(), "ok");
  h.set_problem("database refuses writes (disk full)");
  const auto s = h.snapshot();
  EXPECT_EQ(s.state(), "degraded");
  EXPECT_EQ(s.detail().rfind("database refuses writes (disk full)", 0), 0u) << s.detail();
  h.set_problem("");
  EXPECT_EQ(h.snapshot().state(), "ok");
  EXPECT_TRUE(h.snapshot().detail().empty());
}

// Last: it requests the process's shutdown. The peer is there, its writer never comes (what the
// Fast DDS 2.9.1 secure-pair fault looks like from this side): the watchdog asks for a restart.
TEST(Health, ZWatchdogAsksForARestartWhenAPresentPeerNeverMatches) {
  Participant svc(opts(158, "iwm_arm_under_test"));
  Participant peer(opts(158, "iwm_scheduler"));
  Reader<msg::SampleRequest> requests(svc, topics::kSampleRequest);
  HealthOptions ho;
  ho.period_s = 0.1;
  ho.unmatched_timeout_s = 1.0;
  HealthReporter h(svc, ho);
  expect_matched(h, requests, "reader iwm/arm/sample_request", "iwm_scheduler");
  h.start();
  const auto until = std::chrono::steady_clock::now() + 10s;
  while (!h.restart_requested() && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_TRUE(h.restart_requested());
  EXPECT_TRUE(common::shutdown_requested());
  EXPECT_EQ(h.snapshot().state(), "degraded");
  EXPECT_EQ(kWatchdogExitCode, 75);
}

TEST(Cdr, RoundTripsASampleAndRefusesGarbage) {
  msg::IrrigationEvent e;
  e.command_id("v1/irrigate-1");
  e.container_id("c1");
  e.status("applied");
  e.volume_l(0.25);
  const std::string bytes = to_cdr(e);
  ASSERT_FALSE(bytes.empty());
  const auto back = from_cdr<msg::IrrigationEvent>(bytes);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->command_id(), "v1/irrigate-1");
  EXPECT_DOUBLE_EQ(back->volume_l(), 0.25);
  EXPECT_FALSE(from_cdr<msg::IrrigationEvent>("").has_value());
  EXPECT_FALSE(from_cdr<msg::IrrigationEvent>(bytes.substr(0, 9)).has_value());
  // A resend (new header) has the same signature; another ask does not.
  msg::IrrigationEvent again = e;
  again.header().seq(99);
  EXPECT_EQ(signature_of(e), signature_of(again));
  again.volume_l(0.3);
  EXPECT_NE(signature_of(e), signature_of(again));
}

}  // namespace
}  // namespace iwm::dds
