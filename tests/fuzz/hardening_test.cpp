// Every service survives malformed samples over DDS: wrong sizes, NaN, huge counts, unknown
// containers, empty ids. The graph runs (deploy/launch.sh, domain 230); this test publishes
// the bad samples to each service, checks each was refused with a logged reason (and, where the
// service answers, an answer saying why), that no service died, and then that the graph still
// serves a whole valid visit.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>

#include "background_graph.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm {
namespace {

namespace t = dds::topics;
namespace fs = std::filesystem;
constexpr int kDomain = 230;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const std::string kSrc = IWM_SOURCE_DIR;
const std::string kBin = IWM_BINARY_DIR;

template <class K, class V>
struct Box {
  std::mutex mutex;
  std::map<K, V> items;
  void put(const K& k, const V& v) {
    std::lock_guard<std::mutex> l(mutex);
    items[k] = v;
  }
  std::optional<V> get(const K& k) {
    std::lock_guard<std::mutex> l(mutex);
    auto it = items.find(k);
    if (it == items.end()) return std::nullopt;
    return it->second;
  }
};

/// Waits until `pred` holds or `timeout` passes.
template <class F>
bool eventually(F pred, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return pred();
}

bool contains(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

/// A valid 2x2 xyz cloud for request `rid`, which each case then breaks in one way.
msg::PointCloud small_cloud(const std::string& rid, const std::string& container) {
  msg::PointCloud c;
  c.request_id(rid);
  c.container_id(container);
  c.camera_id("hx");
  c.width(2);
  c.height(2);
  const char* names[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    msg::PointField f;
    f.name(names[i]);
    f.offset(static_cast<std::uint32_t>(4 * i));
    f.datatype(msg::POINT_FIELD_FLOAT32);
    f.count(1);
    c.fields().push_back(f);
  }
  c.point_step(12);
  c.row_step(24);
  c.data().assign(48, 0);
  for (int i = 0; i < 16; ++i) c.T_base_camera().m()[static_cast<std::size_t>(i)] = i % 5 == 0;
  return c;
}

/// A type support that sends the bytes it is given as the serialized payload, under the name
/// of a real iwm type: what a buggy or hostile peer can put on the wire.
class RawType : public eprosima::fastdds::dds::TopicDataType {
 public:
  /// `keyed` must be the real type's: a keyed writer never matches an unkeyed reader.
  RawType(const std::string& name, bool keyed) {
    setName(name.c_str());
    m_typeSize = 1 << 16;
    m_isGetKeyDefined = keyed;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const auto* bytes = static_cast<std::vector<std::uint8_t>*>(data);
    if (bytes->size() > payload->max_size) return false;
    std::memcpy(payload->data, bytes->data(), bytes->size());
    payload->length = static_cast<std::uint32_t>(bytes->size());
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t*, void*) override { return false; }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    const auto n = static_cast<std::vector<std::uint8_t>*>(data)->size();
    return [n] { return static_cast<std::uint32_t>(n); };
  }
  void* createData() override { return new std::vector<std::uint8_t>(); }
  void deleteData(void* data) override { delete static_cast<std::vector<std::uint8_t>*>(data); }
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool) override {
    // One instance per payload: the first 16 bytes after the header, padded.
    const auto* bytes = static_cast<std::vector<std::uint8_t>*>(data);
    for (std::size_t i = 0; i < 16; ++i) {
      handle->value[i] = i + 4 < bytes->size() ? (*bytes)[i + 4] : static_cast<std::uint8_t>(i);
    }
    return true;
  }
};

/// Publishes raw payloads on `topic` under the type name of `T`, from its own participant.
template <class T>
void send_raw(int domain, const dds::Topic<T>& topic, const std::vector<std::vector<std::uint8_t>>& payloads,
              std::size_t readers) {
  dds::Participant p(dds::ParticipantOptions{domain, "hardening_raw", ""});
  using PS = typename dds::PubSubOf<T>::type;
  const PS real;
  auto* t = p.topic(topic.name,
                    eprosima::fastdds::dds::TypeSupport(new RawType(real.getName(), real.m_isGetKeyDefined)));
  auto* w = p.publisher()->create_datawriter(t, dds::writer_qos(p, topic.qos));
  ASSERT_NE(w, nullptr) << topic.name;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  eprosima::fastdds::dds::PublicationMatchedStatus st;
  while (w->get_publication_matched_status(st) == eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK &&
         static_cast<std::size_t>(st.current_count) < readers &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_GE(static_cast<std::size_t>(st.current_count), readers) << topic.name;
  for (auto bytes : payloads) {
    ASSERT_TRUE(w->write(&bytes)) << topic.name;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  w->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(5, 0));
  p.publisher()->delete_datawriter(w);
}

/// Payloads no correct writer produces: an unknown encapsulation, a string length past the
/// end, a sequence claiming four billion elements, a truncated header.
std::vector<std::vector<std::uint8_t>> garbage_payloads() {
  return {
      {0x01, 0x00, 0x00, 0x00, 0x05, 0x00, 0x00, 0x00, 'h', 'x', '-', 'a', 0x00},
      {0x00, 0x01, 0x00, 0x00, 0xff, 0xff, 0xff, 0x7f, 'h', 'x'},
      {0x00, 0x01, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 'h', 'x', 0x00, 0x00, 0xff, 0xff, 0xff,
       0xff, 0xff, 0xff, 0xff, 0xff},
      {0x00, 0x01},
  };
}

TEST(Hardening, EveryServiceRefusesMalformedSamplesAndKeepsServing) {
  const fs::path dir = fs::path(kBin) / "tests" / "fuzz" / ("hardening-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  testing::BackgroundGraph graph(kSrc, kBin, kDomain, kSrc + "/config/dds/loopback.xml", dir);
  ASSERT_TRUE(graph.wait_ready(std::chrono::seconds(120))) << graph.output();

  dds::Participant p(dds::ParticipantOptions{kDomain, "hardening_test", ""});
  Box<std::string, msg::SampleResult> results;
  Box<std::string, msg::ProbeReading> readings;
  Box<std::string, msg::IrrigationEvent> irrigations;
  Box<std::string, msg::SoilSurface> surfaces;
  dds::Reader<msg::SampleResult> rr(p, t::kSampleResult,
                                    [&](const msg::SampleResult& m) { results.put(m.request_id(), m); });
  dds::Reader<msg::ProbeReading> pr(p, t::kProbeReading,
                                    [&](const msg::ProbeReading& m) { readings.put(m.request_id(), m); });
  dds::Reader<msg::IrrigationEvent> ir(
      p, t::kIrrigationEvent, [&](const msg::IrrigationEvent& m) { irrigations.put(m.command_id(), m); });
  dds::Reader<msg::SoilSurface> sr(p, t::kSoilSurface,
                                   [&](const msg::SoilSurface& m) { surfaces.put(m.request_id(), m); });
  dds::Writer<msg::SampleRequest> sample_w(p, t::kSampleRequest);
  dds::Writer<msg::ProbeRequest> probe_w(p, t::kProbeRequest);
  dds::Writer<msg::IrrigationCommand> irrigation_w(p, t::kIrrigationCommand);
  dds::Writer<msg::UgvMission> mission_w(p, t::kUgvMission);
  dds::Writer<msg::CaptureRequest> capture_w(p, t::kCaptureRequest);
  dds::Writer<msg::PointCloud> cloud_w(p, t::kPointCloud);
  dds::Writer<msg::Image> image_w(p, t::kImage);
  dds::Writer<msg::IrrigationEvent> event_w(p, t::kIrrigationEvent);
  // What the scheduler will find when it starts (transient local): garbage soil data.
  dds::Writer<msg::SoilSurface> surface_w(p, t::kSoilSurface);
  dds::Writer<msg::ProbeReading> reading_w(p, t::kProbeReading);
  ASSERT_TRUE(sample_w.wait_for_matched(1, std::chrono::seconds(20)));
  ASSERT_TRUE(probe_w.wait_for_matched(1, std::chrono::seconds(20)));
  ASSERT_TRUE(irrigation_w.wait_for_matched(1, std::chrono::seconds(20)));
  ASSERT_TRUE(capture_w.wait_for_matched(2, std::chrono::seconds(20)));  // camera, soil_surface
  ASSERT_TRUE(cloud_w.wait_for_matched(1, std::chrono::seconds(20)));
  ASSERT_TRUE(event_w.wait_for_matched(1, std::chrono::seconds(20)));  // sim

  // Every service's command reader: payloads that do not deserialize. The services must drop
  // them (Fast DDS logs the failed deserialization) and stay up.
  send_raw(kDomain, t::kSampleRequest, garbage_payloads(), 1);
  send_raw(kDomain, t::kProbeRequest, garbage_payloads(), 1);
  send_raw(kDomain, t::kIrrigationCommand, garbage_payloads(), 1);
  send_raw(kDomain, t::kUgvMission, garbage_payloads(), 1);
  send_raw(kDomain, t::kCaptureRequest, garbage_payloads(), 2);
  send_raw(kDomain, t::kPointCloud, garbage_payloads(), 1);
  send_raw(kDomain, t::kIrrigationEvent, garbage_payloads(), 2);  // sim and this test
  std::this_thread::sleep_for(std::chrono::seconds(2));  // launch.sh notices a death within 1 s
  ASSERT_TRUE(graph.running()) << "a service died on a payload that does not deserialize\n"
                               << graph.output();

  // arm: NaN / infinite / huge values and an empty id.
  struct SampleCase {
    std::string id;
    void (*breaks)(msg::SampleRequest&);
  };
  const std::vector<SampleCase> sample_cases = {
      {"hx-sample-nan-target", [](msg::SampleRequest& r) { r.target().z(kNaN); }},
      {"hx-sample-inf-force",
       [](msg::SampleRequest& r) { r.force_n(std::numeric_limits<double>::infinity()); }},
      {"hx-sample-huge-force", [](msg::SampleRequest& r) { r.force_n(1e300); }},
      {"hx-sample-nan-normal", [](msg::SampleRequest& r) { r.surface_normal().x(kNaN); }},
      {"hx-sample-neg-hold", [](msg::SampleRequest& r) { r.hold_s(-5.0); }},
      {"hx-sample-huge-depth", [](msg::SampleRequest& r) { r.max_depth_m(1e9); }},
      {"hx-sample-outside", [](msg::SampleRequest& r) { r.target().x(50.0); }},
  };
  for (const auto& c : sample_cases) {
    msg::SampleRequest r;
    r.request_id(c.id);
    r.container_id("pepper-01");
    r.target().y(0.55);
    r.target().z(0.12);
    r.surface_normal().z(1.0);
    r.force_n(10.0);
    r.max_depth_m(0.03);
    r.hold_s(1.0);
    c.breaks(r);
    ASSERT_TRUE(sample_w.write(r));
  }
  {
    msg::SampleRequest r;  // empty id: nothing to answer to, only a log line
    r.target().x(kNaN);
    ASSERT_TRUE(sample_w.write(r));
  }

  // probe: NaN depth, negative and huge windows, unknown and empty containers.
  const std::vector<std::pair<std::string, std::function<void(msg::ProbeRequest&)>>> probe_cases = {
      {"hx-probe-nan-depth", [](msg::ProbeRequest& r) { r.insertion_depth_m(kNaN); }},
      {"hx-probe-neg-window", [](msg::ProbeRequest& r) { r.window_s(-1.0); }},
      {"hx-probe-huge-window", [](msg::ProbeRequest& r) { r.window_s(1e12); }},
      {"hx-probe-unknown", [](msg::ProbeRequest& r) { r.container_id("no-such-container"); }},
      {"hx-probe-empty-container", [](msg::ProbeRequest& r) { r.container_id(""); }},
  };
  for (const auto& [id, breaks] : probe_cases) {
    msg::ProbeRequest r;
    r.request_id(id);
    r.container_id("pepper-01");
    r.insertion_depth_m(0.03);
    r.window_s(0.5);
    breaks(r);
    ASSERT_TRUE(probe_w.write(r));
    // Readings are keyed by container: give each answer time to reach us before the next.
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  }

  // ugv: irrigation with NaN, negative, huge volumes and unknown containers; bad missions.
  const std::vector<std::pair<std::string, std::function<void(msg::IrrigationCommand&)>>>
      irrigation_cases = {
          {"hx-irr-nan", [](msg::IrrigationCommand& c) { c.volume_l(kNaN); }},
          {"hx-irr-negative", [](msg::IrrigationCommand& c) { c.volume_l(-1.0); }},
          {"hx-irr-huge", [](msg::IrrigationCommand& c) { c.volume_l(1e9); }},
          {"hx-irr-unknown", [](msg::IrrigationCommand& c) { c.container_id("no-such-container"); }},
          {"hx-irr-empty-container", [](msg::IrrigationCommand& c) { c.container_id(""); }},
      };
  for (const auto& [id, breaks] : irrigation_cases) {
    msg::IrrigationCommand c;
    c.command_id(id);
    c.container_id("pepper-01");
    c.volume_l(0.2);
    c.ugv_id("ugv1");
    breaks(c);
    ASSERT_TRUE(irrigation_w.write(c));
  }
  for (const auto& [id, container, volume] :
       std::vector<std::tuple<std::string, std::string, double>>{
           {"hx-mission-unknown", "no-such-container", 0.0},
           {"hx-mission-empty", "", 0.0},
           {"hx-mission-irrigate-nan", "pepper-01", kNaN}}) {
    msg::UgvMission m;
    m.mission_id(id);
    m.type(volume != volume ? msg::MissionType::MISSION_IRRIGATE : msg::MissionType::MISSION_FETCH);
    m.container_id(container);
    m.slot(container.empty() ? "" : "Z9");
    m.volume_l(volume);
    m.ugv_id("ugv1");
    ASSERT_TRUE(mission_w.write(m));
  }

  // sim: irrigation events it must not apply to its world.
  for (const auto& [id, container, volume] :
       std::vector<std::tuple<std::string, std::string, double>>{
           {"hx-event-unknown", "no-such-container", 0.5},
           {"hx-event-nan", "pepper-01", kNaN},
           {"hx-event-negative", "pepper-01", -3.0}}) {
    msg::IrrigationEvent e;
    e.command_id(id);
    e.container_id(container);
    e.status("applied");
    e.volume_l(volume);
    ASSERT_TRUE(event_w.write(e));
  }

  // camera: zero and huge frame counts, empty ids, NaN pot geometry, unknown containers.
  struct CaptureCase {
    std::string id;
    std::string container;
    std::uint32_t frames;
    double pot_height_m;
  };
  const std::vector<CaptureCase> capture_cases = {
      {"hx-cap-zero-frames", "pepper-01", 0, 0.18},
      {"hx-cap-huge-frames", "pepper-01", 4000000000u, 0.18},
      {"hx-cap-unknown", "no-such-container", 1, 0.18},
      {"hx-cap-empty-container", "", 1, 0.18},
      {"hx-cap-nan-pot", "no-such-container", 1, kNaN},
  };
  for (const auto& c : capture_cases) {
    msg::CaptureRequest r;
    r.request_id(c.id);
    r.container_id(c.container);
    r.frames(c.frames);
    r.pot_height_m(c.pot_height_m);
    r.pot_top_diameter_m(0.2);
    ASSERT_TRUE(capture_w.write(r));
  }
  {
    msg::CaptureRequest r;  // empty request id
    r.container_id("pepper-01");
    r.frames(1);
    ASSERT_TRUE(capture_w.write(r));
  }

  // soil_surface: clouds for a capture it knows (the camera refuses it: unknown container),
  // each broken in one way. Each has its own request (and so its own answer).
  struct CloudCase {
    std::string id;
    std::function<void(msg::PointCloud&)> breaks;
  };
  const std::vector<CloudCase> cloud_cases = {
      {"hx-cloud-short-data", [](msg::PointCloud& c) { c.data().resize(47); }},
      {"hx-cloud-huge-dims",
       [](msg::PointCloud& c) {
         c.width(0xFFFFFFFFu);
         c.height(0xFFFFFFFFu);
         c.row_step(0);
       }},
      {"hx-cloud-zero-step", [](msg::PointCloud& c) { c.point_step(0); }},
      {"hx-cloud-no-z", [](msg::PointCloud& c) { c.fields().pop_back(); }},
      {"hx-cloud-float64-x",
       [](msg::PointCloud& c) { c.fields()[0].datatype(msg::POINT_FIELD_FLOAT64); }},
      {"hx-cloud-offset-beyond-step", [](msg::PointCloud& c) { c.fields()[2].offset(9); }},
      {"hx-cloud-big-endian", [](msg::PointCloud& c) { c.is_bigendian(true); }},
      {"hx-cloud-nan-pose", [](msg::PointCloud& c) { c.T_base_camera().m()[3] = kNaN; }},
      {"hx-cloud-empty", [](msg::PointCloud& c) {
         c.width(0);
         c.height(0);
         c.data().clear();
       }},
  };
  for (const auto& c : cloud_cases) {
    msg::CaptureRequest r;
    r.request_id(c.id);
    r.container_id(c.id);  // one key per case: each answer is kept
    r.frames(0);           // the camera refuses at once; soil_surface remembers the request
    r.pot_height_m(0.18);
    ASSERT_TRUE(capture_w.write(r));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  for (const auto& c : cloud_cases) {
    msg::PointCloud cloud = small_cloud(c.id, c.id);
    c.breaks(cloud);
    ASSERT_TRUE(cloud_w.write(cloud));
    msg::Image image;  // an image that does not fit its own size
    image.request_id(c.id);
    image.container_id(c.id);
    image.width(640);
    image.height(480);
    image.encoding("rgb8");
    image.data().assign(10, 0);
    ASSERT_TRUE(image_w.write(image));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // best effort, one worker
  }

  // scheduler (started below): garbage transient-local soil data is waiting for it.
  {
    msg::SoilSurface s;
    s.container_id("no-such-container");
    s.request_id("hx-surface");
    s.status("ok");
    s.center().x(kNaN);
    s.inliers(0xFFFFFFFFu);
    ASSERT_TRUE(surface_w.write(s));
    msg::ProbeReading r;
    r.container_id("pepper-01");
    r.request_id("hx-reading-unrequested");
    r.quality("ok");
    r.vwc(kNaN);
    ASSERT_TRUE(reading_w.write(r));
  }

  // Answers that say why.
  for (const auto& c : sample_cases) {
    ASSERT_TRUE(eventually([&] { return results.get(c.id).has_value(); }, std::chrono::seconds(20)))
        << "arm did not answer " << c.id;
    const auto r = *results.get(c.id);
    EXPECT_EQ(r.status(), "rejected") << c.id << ": " << r.reason();
    EXPECT_FALSE(r.reason().empty()) << c.id;
  }
  for (const auto& [id, breaks] : probe_cases) {
    ASSERT_TRUE(eventually([&] { return readings.get(id).has_value(); }, std::chrono::seconds(20)))
        << "probe did not answer " << id;
    const auto r = *readings.get(id);
    EXPECT_NE(r.quality(), "ok") << id;
    EXPECT_FALSE(r.reason().empty()) << id;
  }
  for (const auto& [id, breaks] : irrigation_cases) {
    ASSERT_TRUE(eventually([&] { return irrigations.get(id).has_value(); }, std::chrono::seconds(20)))
        << "ugv did not answer " << id;
    const auto e = *irrigations.get(id);
    EXPECT_EQ(e.status(), "rejected") << id << ": " << e.reason();
    EXPECT_FALSE(e.reason().empty()) << id;
  }
  for (const auto& c : cloud_cases) {
    ASSERT_TRUE(eventually([&] { return surfaces.get(c.id).has_value(); }, std::chrono::seconds(20)))
        << "soil_surface did not answer " << c.id << "\n" << graph.log("soil_surface");
    const auto s = *surfaces.get(c.id);
    EXPECT_EQ(s.status(), "bad_input") << c.id << ": " << s.reason();
    EXPECT_FALSE(s.reason().empty()) << c.id;
  }

  // Logged refusals.
  ASSERT_TRUE(eventually(
      [&] {
        const std::string log = graph.log("camera");
        for (const auto& c : capture_cases) {
          if (!contains(log, "capture_refused request=" + c.id)) return false;
        }
        return contains(log, "empty request_id");
      },
      std::chrono::seconds(20)))
      << graph.log("camera");
  ASSERT_TRUE(eventually(
      [&] {
        const std::string log = graph.log("sim");
        return contains(log, "irrigation_ignored command=hx-event-unknown") &&
               contains(log, "irrigation_ignored command=hx-event-nan") &&
               contains(log, "irrigation_ignored command=hx-event-negative");
      },
      std::chrono::seconds(20)))
      << graph.log("sim");
  const std::string ugv_log = graph.log("ugv");
  for (const char* id : {"hx-mission-unknown", "hx-mission-empty", "hx-mission-irrigate-nan"}) {
    EXPECT_TRUE(contains(ugv_log, id)) << id << "\n" << ugv_log;
  }
  const std::string sim_log = graph.log("sim");
  EXPECT_EQ(sim_log.find("irrigation_applied command=hx-"), std::string::npos) << sim_log;
  EXPECT_TRUE(contains(graph.log("arm"), "sample_refused")) << graph.log("arm");
  EXPECT_TRUE(contains(graph.log("soil_surface"), "bad_input")) << graph.log("soil_surface");

  // Nobody died, and the graph still serves a whole valid visit.
  ASSERT_TRUE(graph.running()) << graph.output();
  std::string out;
  const std::string db = (dir / "iwm.db").string();
  const int rc = testing::run_command(
      "timeout 240 " + kBin + "/services/scheduler/iwm_scheduler --domain " + std::to_string(kDomain) +
          " --config " + kSrc + "/config/iwm.yaml --profile " + kSrc +
          "/config/dds/loopback.xml --database " + db + " --visits 1",
      &out);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_TRUE(contains(out, "visit completed")) << out;
  EXPECT_TRUE(graph.running()) << graph.output();
  sqlite3* sdb = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &sdb, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(sdb, "SELECT COUNT(*) FROM visits WHERE status='completed'", -1, &st,
                               nullptr),
            SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_EQ(sqlite3_column_int(st, 0), 1);
  sqlite3_finalize(st);
  sqlite3_close(sdb);
  graph.stop();
  if (!::testing::Test::HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace iwm
