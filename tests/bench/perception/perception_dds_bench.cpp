// End-to-end latency over DDS (issue 3, evaluation 5): this process plays the camera (it
// publishes CaptureRequest, Image and PointCloud at a fixed rate, every frame a fresh noise
// draw of the simulated D435 on the observation pose) and a real `iwm_soil_surface` process
// detects the soil surface. Latency: from just before the frame's Image is written to the
// SoilSurface of its request id arriving here (same host, same clock). Lost: frames without
// a SoilSurface within 2 s of the last frame.
//
//   perception_dds_bench --soil-surface EXE [--resolution 640x480|848x480] [--rate 30]
//                        [--seconds 20] [--warmup 1] [--domain 231] [--config FILE]
//                        [--profile FILE] [--csv FILE]
// Prints one markdown row (and the per-frame pipeline time the service reported). The first
// --warmup seconds of frames are sent and answered like the others but not counted: they fault
// in the data-sharing pools and the service's buffers, a start-up cost a long-running service
// pays once. --csv writes one line per counted frame (where the time of each went; "back" is
// the SoilSurface's stamp, set as the service writes it, to its arrival here).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "adapter/convert.hpp"
#include "bench_util.hpp"
#include "iwm/camera/sim_renderer.hpp"
#include "iwm/common/clock.hpp"
#include "iwm/common/workstation.hpp"
#include "iwm/dds/convert.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"

namespace {

using Clock = std::chrono::steady_clock;

using iwm::bench::Child;
using iwm::bench::pct;

}  // namespace

int main(int argc, char** argv) {
  namespace dds = iwm::dds;
  namespace camera = iwm::camera;
  namespace common = iwm::common;
  namespace msg = iwm::msg;
  CLI::App app{"perception_dds_bench: capture -> SoilSurface latency over DDS"};
  std::string exe, resolution = "640x480", config, profile;
  double rate = 30.0, seconds = 20.0, warmup = 1.0;
  std::string csv;
  int domain = 231;
  app.add_option("--soil-surface", exe, "iwm_soil_surface executable")->required();
  app.add_option("--resolution", resolution, "640x480 or 848x480");
  app.add_option("--rate", rate, "frames per second")->check(CLI::Range(0.5, 120.0));
  app.add_option("--seconds", seconds, "how long to stream")->check(CLI::Range(0.5, 600.0));
  app.add_option("--warmup", warmup, "seconds of frames sent first and not counted")
      ->check(CLI::Range(0.0, 60.0));
  app.add_option("--csv", csv, "per-frame breakdown (ms) of the counted frames");
  app.add_option("--domain", domain, "DDS domain (231-232 are this bench's)");
  app.add_option("--config", config, "iwm.yaml for the service and the workstation");
  app.add_option("--profile", profile, "Fast DDS profile XML (default: loopback)");
  CLI11_PARSE(app, argc, argv);

  const common::Workstation ws = common::load_workstation(config);
  const camera::Intrinsics K = camera::Intrinsics::d435(resolution == "848x480" ? 848 : 640, 480);
  camera::SceneParams scene;
  scene.table_z = ws.table_z;
  scene.pot_center = ws.pot_center;
  const Eigen::Isometry3d T = common::look_at(ws.observe_camera_position, ws.observe_look_at);
  const camera::SimRenderer renderer(K, camera::NoiseParams{});
  const camera::CleanFrame clean = renderer.render_clean(scene, T);
  // Distinct noise draws, prepared up front so the publishing loop only publishes.
  constexpr std::size_t kDistinct = 16;
  std::vector<std::pair<msg::Image, msg::PointCloud>> frames;
  for (std::size_t k = 0; k < kDistinct; ++k) {
    const camera::Frame f = renderer.add_noise(clean, scene.seed, k + 1);
    msg::PointCloud c = camera::to_cloud_msg(f);
    c.T_base_camera(dds::to_msg(T));
    c.container_id("bench");
    msg::Image im = camera::to_image_msg(f);
    im.container_id("bench");
    frames.emplace_back(std::move(im), std::move(c));
  }

  std::vector<std::string> cargs{exe, "--domain", std::to_string(domain), "--log-level", "warn"};
  if (!config.empty()) cargs.insert(cargs.end(), {"--config", config});
  if (!profile.empty()) cargs.insert(cargs.end(), {"--profile", profile});
  Child child(cargs);
  if (!child.running()) {
    std::fprintf(stderr, "cannot start %s\n", exe.c_str());
    return 1;
  }

  dds::Participant p({domain, "perception_dds_bench", profile});
  dds::Writer<msg::CaptureRequest> requests(p, dds::topics::kCaptureRequest);
  dds::Writer<msg::Image> images(p, dds::topics::kImage);
  dds::Writer<msg::PointCloud> clouds(p, dds::topics::kPointCloud);
  const common::WallClock wall;
  // One record per frame, indexed by its number in the request id "bench-<i>".
  struct FrameRecord {
    Clock::time_point sent{}, received{};
    bool answered = false;
    std::string status;
    double write = NAN, arrival = NAN, queue = NAN, pipeline = NAN, back = NAN;
  };
  std::mutex mutex;
  std::vector<FrameRecord> records;
  dds::Reader<msg::SoilSurface> surfaces(
      p, dds::topics::kSoilSurface, [&](const msg::SoilSurface& s) {
        const auto now = Clock::now();
        const common::TimeNs now_wall = wall.now();
        const std::string& id = s.request_id();
        if (id.rfind("bench-", 0) != 0) return;
        const std::size_t i = std::strtoul(id.c_str() + 6, nullptr, 10);
        std::lock_guard<std::mutex> lock(mutex);
        if (i >= records.size() || records[i].answered) return;
        FrameRecord& r = records[i];
        r.answered = true;
        r.received = now;
        r.status = s.status();
        // The service stamps the SoilSurface as it writes it: the way back to this process.
        r.back = static_cast<double>(now_wall - dds::from_msg_time(s.header().stamp())) * 1e-6;
        for (const auto& t : s.timings()) {
          if (t.stage() == "total") r.pipeline = t.ms();
          if (t.stage() == "arrival_age") r.arrival = t.ms();
          if (t.stage() == "queue") r.queue = t.ms();
        }
      });
  using namespace std::chrono_literals;
  if (!requests.wait_for_matched(1, 20s) || !images.wait_for_matched(1, 20s) ||
      !clouds.wait_for_matched(1, 20s) || !surfaces.wait_for_matched(1, 20s)) {
    std::fprintf(stderr, "the soil-surface service did not match within 20 s\n");
    return 1;
  }
  std::this_thread::sleep_for(500ms);  // its readers match our writers too

  const auto period =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate));
  const auto n_warm = static_cast<std::size_t>(warmup * rate);
  const auto n = n_warm + static_cast<std::size_t>(seconds * rate);
  {
    std::lock_guard<std::mutex> lock(mutex);
    records.resize(n);  // before the first write: the reader indexes it
  }
  auto next = Clock::now();
  std::size_t late = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::this_thread::sleep_until(next);
    if (Clock::now() - next > period / 2) ++late;
    next += period;
    const std::string id = "bench-" + std::to_string(i);
    msg::CaptureRequest q;
    q.request_id(id);
    q.container_id("bench");
    q.frames(1);
    q.pot_height_m(scene.pot.height_m);
    q.pot_top_diameter_m(scene.pot.top_diameter_m);
    auto& [im, c] = frames[i % kDistinct];
    im.request_id(id);
    c.request_id(id);
    requests.write(q);
    const auto t0 = Clock::now();
    msg::Header h;
    h.seq(i + 1);
    h.frame_id("camera_optical");
    h.stamp(dds::to_msg_time(wall.now()));  // the service reports the cloud's age on arrival
    c.header(h);
    im.header(h);
    images.write(im);
    clouds.write(c);
    const double write = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    std::lock_guard<std::mutex> lock(mutex);
    records[i].sent = t0;
    records[i].write = write;
  }
  std::this_thread::sleep_for(2s);

  std::lock_guard<std::mutex> lock(mutex);
  std::vector<double> lat, service_ms, arrival_ms, queue_ms, write_ms, back_ms;
  std::map<std::string, int> statuses;
  std::size_t answered = 0;
  FILE* out = csv.empty() ? nullptr : std::fopen(csv.c_str(), "w");
  if (!csv.empty() && out == nullptr) std::fprintf(stderr, "cannot write %s\n", csv.c_str());
  if (out)
    std::fprintf(out, "frame,latency_ms,write_ms,arrival_ms,queue_ms,pipeline_ms,back_ms,status\n");
  for (std::size_t i = n_warm; i < n; ++i) {
    const FrameRecord& r = records[i];
    write_ms.push_back(r.write);
    const double l =
        r.answered ? std::chrono::duration<double, std::milli>(r.received - r.sent).count() : NAN;
    if (r.answered) {
      ++answered;
      ++statuses[r.status];
      lat.push_back(l);
      service_ms.push_back(r.pipeline);
      arrival_ms.push_back(r.arrival);
      queue_ms.push_back(r.queue);
      back_ms.push_back(r.back);
    }
    if (out) {
      std::fprintf(out, "%zu,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%s\n", i, l, r.write, r.arrival, r.queue,
                   r.pipeline, r.back, r.answered ? r.status.c_str() : "lost");
    }
  }
  if (out) std::fclose(out);
  const std::size_t counted = n - n_warm;
  std::string st;
  for (const auto& [k, v] : statuses) st += (st.empty() ? "" : ", ") + k + " " + std::to_string(v);
  std::printf("| %s | %.0f Hz | %zu | %zu | %zu | %.2f | %.2f | %.2f | %.2f | %s |\n",
              resolution.c_str(), rate, counted, answered, counted - answered, pct(lat, 0.5),
              pct(lat, 0.99), lat.empty() ? NAN : *std::max_element(lat.begin(), lat.end()),
              pct(service_ms, 0.5), st.c_str());
  // Where the time goes (p50 / p99, ms): writing Image + PointCloud here, the cloud's age when
  // the service received it (stamped just before the writes), its wait for the worker, the
  // request and the image, the pipeline, and the SoilSurface's way back (its stamp, set as the
  // service writes it, to its arrival here).
  std::printf(
      "breakdown: write %.2f / %.2f | arrival %.2f / %.2f | queue %.2f / %.2f | "
      "pipeline %.2f / %.2f | back %.2f / %.2f\n",
      pct(write_ms, 0.5), pct(write_ms, 0.99), pct(arrival_ms, 0.5), pct(arrival_ms, 0.99),
      pct(queue_ms, 0.5), pct(queue_ms, 0.99), pct(service_ms, 0.5), pct(service_ms, 0.99),
      pct(back_ms, 0.5), pct(back_ms, 0.99));
  std::fprintf(stderr, "publishing slots late by > half a period: %zu of %zu (%zu warm-up)\n", late,
               n, n_warm);
  return answered == counted ? 0 : 3;
}
