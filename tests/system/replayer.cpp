// iwm_system_replayer: an outside participant for the soak test that replays what it saw. It
// records every command and event of the graph (missions, irrigation commands and events,
// capture, sample and probe requests) and the sim clock, and every --every seconds publishes
// all of them again from its own writers, plus a SimClock a day back in time and one 30 days
// ahead (with --name iwm_sim, under the simulation's own participant name). Nothing it sends may run twice, move the
// scheduler's time or count water twice. On SIGTERM it writes a JSON summary.
#include <nlohmann/json.hpp>

#include <chrono>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <thread>

#include "CLI/CLI.hpp"
#include "iwm/common/log.hpp"
#include "iwm/common/shutdown.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/topics.hpp"

namespace {

namespace t = iwm::dds::topics;

/// The samples of one topic seen so far, by key, and a writer to send them again.
template <class T>
struct Replay {
  Replay(iwm::dds::Participant& p, const iwm::dds::Topic<T>& topic,
         std::function<std::string(const T&)> key_of)
      : key(std::move(key_of)),
        reader(p, topic, [this](const T& s) {
          std::lock_guard<std::mutex> lock(mutex);
          seen.emplace(key(s), s);
        }),
        writer(p, topic) {}
  std::size_t replay() {
    std::map<std::string, T> copy;
    {
      std::lock_guard<std::mutex> lock(mutex);
      copy = seen;
    }
    for (const auto& [k, s] : copy) writer.write(s);
    sent += copy.size();
    return copy.size();
  }
  std::function<std::string(const T&)> key;
  std::mutex mutex;
  std::map<std::string, T> seen;
  iwm::dds::Reader<T> reader;
  iwm::dds::Writer<T> writer;
  std::size_t sent = 0;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"iwm_system_replayer: replays the graph's old commands and events (soak test)"};
  int domain = 0;
  std::string profile, output, name = "iwm_replayer";
  double every_s = 20.0;
  app.add_option("--domain", domain, "DDS domain")->required();
  app.add_option("--profile", profile, "Fast DDS XML profile");
  app.add_option("--every", every_s, "Seconds between replays")->check(CLI::PositiveNumber);
  app.add_option("--output", output, "JSON summary written on exit");
  app.add_option("--name", name,
                 "Participant name (iwm_sim: the forged clocks pass the source check and must "
                 "be refused as jumps)");
  CLI11_PARSE(app, argc, argv);
  iwm::common::init_logging("replayer", "warn");
  iwm::common::install_shutdown_handlers();
  try {
    iwm::dds::Participant p({domain, name, profile});
    Replay<iwm::msg::UgvMission> missions(p, t::kUgvMission,
                                          [](const auto& s) { return s.mission_id(); });
    Replay<iwm::msg::IrrigationCommand> commands(p, t::kIrrigationCommand,
                                                 [](const auto& s) { return s.command_id(); });
    Replay<iwm::msg::IrrigationEvent> events(
        p, t::kIrrigationEvent, [](const auto& s) { return s.command_id() + "|" + s.status(); });
    Replay<iwm::msg::CaptureRequest> captures(p, t::kCaptureRequest,
                                              [](const auto& s) { return s.request_id(); });
    Replay<iwm::msg::SampleRequest> samples(p, t::kSampleRequest,
                                            [](const auto& s) { return s.request_id(); });
    Replay<iwm::msg::ProbeRequest> probes(p, t::kProbeRequest,
                                          [](const auto& s) { return s.request_id(); });
    std::mutex clock_mutex;
    std::optional<iwm::msg::SimClock> last_clock;
    iwm::dds::Reader<iwm::msg::SimClock> clock_r(p, t::kSimClock, [&](const auto& c) {
      std::lock_guard<std::mutex> lock(clock_mutex);
      last_clock = c;
    });
    iwm::dds::Writer<iwm::msg::SimClock> clock_w(p, t::kSimClock);
    std::size_t rounds = 0, clocks_sent = 0;
    while (!iwm::common::wait_for_shutdown(
        std::chrono::milliseconds(static_cast<int>(every_s * 1000)))) {
      ++rounds;
      const std::size_t n = missions.replay() + commands.replay() + events.replay() +
                            captures.replay() + samples.replay() + probes.replay();
      std::optional<iwm::msg::SimClock> c;
      {
        std::lock_guard<std::mutex> lock(clock_mutex);
        c = last_clock;
      }
      if (c) {
        for (const long long shift_s : {-86400LL, 30 * 86400LL}) {
          iwm::msg::SimClock forged = *c;
          forged.sim_time().sec(forged.sim_time().sec() + shift_s);
          clock_w.write(forged);
          ++clocks_sent;
        }
      }
      std::cout << "replay " << rounds << ": " << n << " samples, " << clocks_sent
                << " forged clocks so far" << std::endl;
    }
    nlohmann::json j{{"rounds", rounds},
                     {"missions", missions.sent},
                     {"irrigation_commands", commands.sent},
                     {"irrigation_events", events.sent},
                     {"capture_requests", captures.sent},
                     {"sample_requests", samples.sent},
                     {"probe_requests", probes.sent},
                     {"forged_clocks", clocks_sent}};
    if (!output.empty()) std::ofstream(output) << j.dump(2) << "\n";
    std::cout << j.dump() << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "iwm_system_replayer: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
