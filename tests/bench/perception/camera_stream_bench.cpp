// The camera's own sustained rate (issue 3: "30 Hz sustained on this machine at 640x480"): a
// real `iwm_camera` process streams at `--rate` (camera.stream_rate_hz) with its simulated
// D435 from the observation pose, which this process publishes as ArmState at 100 Hz like the
// arm; this process subscribes to the clouds and images. Reported: frames received and lost
// (gaps in the camera's sequence numbers), the achieved rate, the interval between clouds and
// each cloud's age on arrival (capture stamp to here, same host clock).
//
//   camera_stream_bench --camera EXE [--resolution 640x480|848x480] [--rate 30] [--seconds 10]
//                       [--domain 166] [--config FILE] [--profile FILE]
// Prints one markdown row; exit 3 when the achieved rate is below 95 % of the asked one.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "bench_util.hpp"
#include "iwm/common/clock.hpp"
#include "iwm/common/workstation.hpp"
#include "iwm/dds/convert.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"

int main(int argc, char** argv) {
  namespace dds = iwm::dds;
  namespace common = iwm::common;
  namespace msg = iwm::msg;
  using iwm::bench::pct;
  using Clock = std::chrono::steady_clock;
  CLI::App app{"camera_stream_bench: the camera service's sustained streaming rate over DDS"};
  std::string exe, resolution = "640x480", config, profile;
  double rate = 30.0, seconds = 10.0;
  int domain = 166;
  app.add_option("--camera", exe, "iwm_camera executable")->required();
  app.add_option("--resolution", resolution, "640x480 or 848x480")
      ->check(CLI::IsMember({"640x480", "848x480"}));
  app.add_option("--rate", rate, "camera.stream_rate_hz")->check(CLI::Range(1.0, 90.0));
  app.add_option("--seconds", seconds, "how long to measure")->check(CLI::Range(1.0, 600.0));
  app.add_option("--domain", domain, "DDS domain (166 is this bench's)");
  app.add_option("--config", config, "iwm.yaml whose workstation section gives the pose");
  app.add_option("--profile", profile, "Fast DDS profile XML (default: loopback)");
  CLI11_PARSE(app, argc, argv);

  const common::Workstation ws = common::load_workstation(config);
  // The camera's config: the workstation of --config and a free-running stream.
  char dir_template[] = "/tmp/iwm_camera_stream_bench_XXXXXX";
  const char* dir = mkdtemp(dir_template);
  if (dir == nullptr) {
    std::perror("mkdtemp");
    return 1;
  }
  const std::string cam_config = std::string(dir) + "/camera.yaml";
  {
    std::ofstream f(cam_config);
    if (!config.empty()) {
      std::ifstream in(config);
      std::string line;
      bool in_camera = false;
      // Everything of --config but its camera section, which this bench writes.
      while (std::getline(in, line)) {
        if (!line.empty() && line[0] != ' ' && line[0] != '#') in_camera = line.rfind("camera:", 0) == 0;
        if (!in_camera) f << line << "\n";
      }
    }
    f << "camera:\n  stream_rate_hz: " << rate << "\n  resolution: " << resolution << "\n";
  }

  std::vector<std::string> cargs{exe, "--domain", std::to_string(domain), "--config", cam_config,
                                 "--log-level", "warn"};
  if (!profile.empty()) cargs.insert(cargs.end(), {"--profile", profile});
  iwm::bench::Child child(cargs);
  if (!child.running()) {
    std::fprintf(stderr, "cannot start %s\n", exe.c_str());
    return 1;
  }

  dds::Participant p({domain, "camera_stream_bench", profile});
  dds::Writer<msg::ArmState> arm(p, dds::topics::kArmState);
  const common::WallClock wall;
  std::mutex mutex;
  bool measuring = false;
  std::vector<double> arrival_s, age_ms;
  std::uint64_t first_seq = 0, last_seq = 0, clouds = 0;
  std::atomic<std::uint64_t> images{0};
  dds::Reader<msg::PointCloud> cloud_reader(p, dds::topics::kPointCloud, [&](msg::PointCloud& c) {
    const auto now = Clock::now();
    const double age = static_cast<double>(wall.now() - dds::from_msg_time(c.header().stamp())) * 1e-6;
    std::lock_guard<std::mutex> lock(mutex);
    if (!measuring) return;
    if (clouds == 0) first_seq = c.header().seq();
    last_seq = c.header().seq();
    ++clouds;
    arrival_s.push_back(std::chrono::duration<double>(now.time_since_epoch()).count());
    age_ms.push_back(age);
  });
  dds::Reader<msg::Image> image_reader(p, dds::topics::kImage, [&](msg::Image&) { ++images; });

  // The arm at the observation pose, 100 Hz, on its own thread.
  const Eigen::Isometry3d T_base_camera =
      common::look_at(ws.observe_camera_position, ws.observe_look_at);
  const Eigen::Isometry3d T_base_flange = T_base_camera * ws.T_flange_camera.inverse();
  std::atomic<bool> stop{false};
  std::thread arm_thread([&] {
    std::uint64_t seq = 0;
    msg::ArmState a;
    a.arm_id("bench");
    a.T_base_flange(dds::to_msg(T_base_flange));
    a.mode("idle");
    while (!stop) {
      a.header(dds::make_header(wall.now(), "base", seq));
      arm.write(a);
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  });

  using namespace std::chrono_literals;
  const bool matched = cloud_reader.wait_for_matched(1, 20s) && arm.wait_for_matched(1, 20s);
  // Warm-up: the first frame of a pose is ray-cast (~0.1 s), then only noise is drawn.
  if (matched) std::this_thread::sleep_for(2s);
  {
    std::lock_guard<std::mutex> lock(mutex);
    measuring = true;
  }
  if (matched) std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  {
    std::lock_guard<std::mutex> lock(mutex);
    measuring = false;
  }
  stop = true;
  arm_thread.join();
  std::remove(cam_config.c_str());
  ::rmdir(dir);
  if (!matched) {
    std::fprintf(stderr, "the camera did not match within 20 s\n");
    return 1;
  }

  std::lock_guard<std::mutex> lock(mutex);
  std::vector<double> interval_ms;
  for (std::size_t i = 1; i < arrival_s.size(); ++i) {
    interval_ms.push_back((arrival_s[i] - arrival_s[i - 1]) * 1e3);
  }
  const double achieved =
      arrival_s.size() > 1
          ? static_cast<double>(arrival_s.size() - 1) / (arrival_s.back() - arrival_s.front())
          : 0.0;
  const std::uint64_t expected = clouds > 0 ? last_seq - first_seq + 1 : 0;
  std::printf("| %s | %.0f Hz | %.1f Hz | %llu | %llu | %.2f | %.2f | %.2f | %.2f |\n",
              resolution.c_str(), rate, achieved, static_cast<unsigned long long>(clouds),
              static_cast<unsigned long long>(expected - clouds), pct(interval_ms, 0.5),
              pct(interval_ms, 0.99), pct(age_ms, 0.5), pct(age_ms, 0.99));
  std::fprintf(stderr, "images received: %llu (all measuring windows)\n",
               static_cast<unsigned long long>(images.load()));
  return achieved >= 0.95 * rate ? 0 : 3;
}
