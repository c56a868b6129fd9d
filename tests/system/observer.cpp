// iwm_system_observer: an outside DDS subscriber for the system and fault tests, as any other
// DDS tool on either host would be. It records the latest soil surface, soil assessment and
// container status of every container (transient local: a late joiner gets them at once), the
// irrigation events by command id, every service's iwm/health, and the arrival times of the
// arm state stream, and writes one
// JSON summary when it stops (SIGTERM/SIGINT, --timeout, or when every --expect container has
// all three soil data topics).
#include <nlohmann/json.hpp>

#include <chrono>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>

#include "CLI/CLI.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/topics.hpp"

namespace {

namespace t = iwm::dds::topics;
using iwm::msg::ArmState;
using iwm::msg::ContainerStatus;
using iwm::msg::Health;
using iwm::msg::IrrigationEvent;
using iwm::msg::SoilAssessment;
using iwm::msg::SoilSurface;

/// Wall time in seconds since the epoch (compared with `date +%s.%N` by the test scripts).
double wall_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

struct Record {
  std::mutex mutex;
  nlohmann::json surfaces = nlohmann::json::object();
  nlohmann::json assessments = nlohmann::json::object();
  nlohmann::json statuses = nlohmann::json::object();
  std::map<std::string, int> irrigation_events;
  std::vector<double> arm_times;
  /// Per service: samples seen, of them "ok", the last state, its detail, the largest RSS.
  nlohmann::json health = nlohmann::json::object();

  bool has_all(const std::set<std::string>& ids) {
    std::lock_guard<std::mutex> lock(mutex);
    for (const auto& id : ids) {
      if (!surfaces.contains(id) || !assessments.contains(id) || !statuses.contains(id)) {
        return false;
      }
    }
    return true;
  }

  nlohmann::json summary() {
    std::lock_guard<std::mutex> lock(mutex);
    nlohmann::json events = nlohmann::json::object();
    for (const auto& [id, n] : irrigation_events) events[id] = n;
    return {{"soil_surface", surfaces},
            {"soil_assessment", assessments},
            {"container_status", statuses},
            {"irrigation_event", events},
            {"health", health},
            {"arm_state", {{"count", arm_times.size()}, {"times", arm_times}}}};
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"iwm_system_observer: records what an outside DDS subscriber receives"};
  int domain = 0;
  std::string profile;
  std::string output;
  std::string expect;
  double timeout_s = 0.0;
  bool no_arm_state = false;
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--profile", profile, "Fast DDS XML profiles")->check(CLI::ExistingFile);
  app.add_option("--output", output, "JSON summary file (default stdout)");
  app.add_option("--expect", expect,
                 "comma-separated container ids: stop once each has surface, assessment, status");
  app.add_option("--timeout", timeout_s, "stop after this many seconds (0: never)")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--no-arm-state", no_arm_state,
               "do not subscribe to the 100 Hz arm state (so it does not add to the traffic)");
  CLI11_PARSE(app, argc, argv);
  iwm::common::init_logging("observer", "info");

  std::set<std::string> expected;
  std::stringstream ss(expect);
  for (std::string id; std::getline(ss, id, ',');) {
    if (!id.empty()) expected.insert(id);
  }

  iwm::common::install_shutdown_handlers();
  Record rec;
  bool complete = false;
  {
    iwm::dds::ParticipantOptions po;
    po.domain = domain;
    po.name = "iwm_system_observer";
    po.profile_file = profile;
    iwm::dds::Participant p(po);
    iwm::dds::Reader<SoilSurface> surfaces(p, t::kSoilSurface, [&](const SoilSurface& s) {
      std::lock_guard<std::mutex> lock(rec.mutex);
      rec.surfaces[s.container_id()] = {{"request_id", s.request_id()}, {"status", s.status()}};
    });
    iwm::dds::Reader<SoilAssessment> assessments(
        p, t::kSoilAssessment, [&](const SoilAssessment& a) {
          std::lock_guard<std::mutex> lock(rec.mutex);
          rec.assessments[a.container_id()] = {{"visit_id", a.visit_id()}, {"band", a.band()}};
        });
    iwm::dds::Reader<ContainerStatus> statuses(
        p, t::kContainerStatus, [&](const ContainerStatus& s) {
          std::lock_guard<std::mutex> lock(rec.mutex);
          rec.statuses[s.container_id()] = {{"visits", s.visits()}, {"location", s.location()}};
        });
    iwm::dds::Reader<IrrigationEvent> events(p, t::kIrrigationEvent, [&](const IrrigationEvent& e) {
      std::lock_guard<std::mutex> lock(rec.mutex);
      if (e.status() == "applied") ++rec.irrigation_events[e.command_id()];
    });
    iwm::dds::Reader<Health> health(p, t::kHealth, [&](const Health& h) {
      std::lock_guard<std::mutex> lock(rec.mutex);
      auto& e = rec.health[h.service()];
      if (!e.is_object()) e = nlohmann::json::object();  // value() throws on null
      e["samples"] = e.value("samples", 0) + 1;
      e["ok"] = e.value("ok", 0) + (h.state() == "ok" ? 1 : 0);
      e["last_state"] = h.state();
      e["last_detail"] = h.detail();
      e["max_rss_mb"] = std::max(e.value("max_rss_mb", 0.0),
                                 static_cast<double>(h.resident_memory_bytes()) / 1048576.0);
      e["expected"] = h.expected_peers().size();
    });
    std::unique_ptr<iwm::dds::Reader<ArmState>> arm;
    if (!no_arm_state) {
      arm = std::make_unique<iwm::dds::Reader<ArmState>>(p, t::kArmState, [&](const ArmState&) {
        const double now = wall_s();
        std::lock_guard<std::mutex> lock(rec.mutex);
        rec.arm_times.push_back(now);
      });
    }
    IWM_LOG_INFO("ready", "service=observer domain={}", domain);
    const auto start = std::chrono::steady_clock::now();
    while (!iwm::common::wait_for_shutdown(std::chrono::milliseconds(100))) {
      if (!expected.empty() && rec.has_all(expected)) {
        complete = true;
        break;
      }
      if (timeout_s > 0.0 &&
          std::chrono::steady_clock::now() - start > std::chrono::duration<double>(timeout_s)) {
        break;
      }
    }
  }
  const std::string text = rec.summary().dump() + "\n";
  if (output.empty()) {
    std::cout << text;
  } else {
    std::ofstream out(output);
    out << text;
  }
  return expected.empty() || complete ? 0 : 1;
}
