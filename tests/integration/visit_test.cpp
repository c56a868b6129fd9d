// The whole graph as separate processes (deploy/launch.sh) on its own DDS domain: the
// scheduler runs one full visit; this test subscribes to the soil data like any other DDS
// tool would, then checks what was published and what the scheduler persisted.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>

#include "graph_test_util.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm {
namespace {

namespace t = dds::topics;
constexpr int kDomain = 170;

using testing::read_file;
using testing::sql_count;

TEST(Integration, OneFullVisitOverDds) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("iwm-visit-test-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);

  // An outside subscriber, as another DDS tool would be.
  dds::ParticipantOptions po;
  po.domain = kDomain;
  po.name = "visit_test_observer";
  dds::Participant observer(po);
  std::mutex mutex;
  std::map<std::string, msg::SoilSurface> surfaces;
  std::map<std::string, msg::SoilAssessment> assessments;
  std::map<std::string, msg::ContainerStatus> statuses;
  std::vector<msg::SampleResult> results;
  std::vector<msg::ProbeReading> readings;
  std::vector<msg::IrrigationEvent> irrigations;
  // The world's truth over time per container: (sim time s, available water %).
  std::map<std::string, std::vector<std::pair<double, double>>> truth;
  auto seconds = [](const msg::Time& t) { return t.sec() + 1e-9 * t.nanosec(); };
  dds::Reader<msg::SimTruth> r0(observer, t::kSimTruth, [&](const msg::SimTruth& s) {
    std::lock_guard<std::mutex> l(mutex);
    truth[s.container_id()].emplace_back(seconds(s.header().stamp()), s.available_water_pct());
  });
  dds::Reader<msg::SoilSurface> r1(observer, t::kSoilSurface, [&](const msg::SoilSurface& s) {
    std::lock_guard<std::mutex> l(mutex);
    surfaces[s.request_id()] = s;
  });
  dds::Reader<msg::SoilAssessment> r2(observer, t::kSoilAssessment, [&](const msg::SoilAssessment& s) {
    std::lock_guard<std::mutex> l(mutex);
    assessments[s.container_id()] = s;
  });
  dds::Reader<msg::ContainerStatus> r3(observer, t::kContainerStatus, [&](const msg::ContainerStatus& s) {
    std::lock_guard<std::mutex> l(mutex);
    statuses[s.container_id()] = s;
  });
  dds::Reader<msg::SampleResult> r4(observer, t::kSampleResult, [&](const msg::SampleResult& s) {
    std::lock_guard<std::mutex> l(mutex);
    results.push_back(s);
  });
  dds::Reader<msg::ProbeReading> r5(observer, t::kProbeReading, [&](const msg::ProbeReading& s) {
    std::lock_guard<std::mutex> l(mutex);
    readings.push_back(s);
  });
  dds::Reader<msg::IrrigationEvent> r6(observer, t::kIrrigationEvent, [&](const msg::IrrigationEvent& s) {
    std::lock_guard<std::mutex> l(mutex);
    irrigations.push_back(s);
  });

  const std::string src = IWM_SOURCE_DIR;
  const std::string bin = IWM_BINARY_DIR;
  const std::string db = (dir / "iwm.db").string();
  const std::string cmd = "IWM_BUILD_DIR=" + bin + " timeout 300 " + src + "/deploy/launch.sh --domain " +
                          std::to_string(kDomain) + " --log-dir " + (dir / "logs").string() + " -- " +
                          bin + "/services/scheduler/iwm_scheduler --domain " + std::to_string(kDomain) +
                          " --config " + src + "/config/iwm.yaml --database " + db +
                          " --visits 1 --report " + (dir / "report.md").string() + " > " +
                          (dir / "run.out").string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  const std::string out = read_file(dir / "run.out");
  ASSERT_EQ(rc, 0) << out;
  EXPECT_NE(out.find("visit completed"), std::string::npos) << out;

  // What a subscriber saw.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  {
    std::lock_guard<std::mutex> l(mutex);
    ASSERT_FALSE(surfaces.empty());
    bool ok_surface = false;
    for (const auto& [id, s] : surfaces) {
      if (s.status() != "ok") continue;
      ok_surface = true;
      EXPECT_GT(s.inliers(), 100u);
      // The soil is inside the pot, above the table, below the rim (config/iwm.yaml).
      EXPECT_GT(s.center().z(), 0.0);
      EXPECT_LT(s.center().z(), 0.25);
      EXPECT_NEAR(s.center().y(), 0.55, 0.05);
      EXPECT_GT(s.soil_pixels(), 0u);
    }
    EXPECT_TRUE(ok_surface);
    ASSERT_EQ(results.size(), 1u);
    EXPECT_EQ(results[0].status(), "ok") << results[0].reason();
    EXPECT_NEAR(results[0].final_force_n(), 10.0, 0.5);  // scheduler.visit.force_n
    EXPECT_GT(results[0].compliance_m_per_n(), 0.0);
    EXPECT_FALSE(results[0].trace().empty());
    ASSERT_EQ(readings.size(), 1u);
    EXPECT_EQ(readings[0].quality(), "ok") << readings[0].reason();
    EXPECT_GT(readings[0].vwc(), 0.0);
    ASSERT_EQ(assessments.size(), 1u);
    const auto& a = assessments.begin()->second;
    EXPECT_GE(a.available_water_pct(), 0.0);
    EXPECT_LE(a.available_water_pct(), 100.0);
    EXPECT_TRUE(std::set<std::string>({"0-25", "25-50", "50-75", "75-100"}).count(a.band()));
    EXPECT_FALSE(a.modalities().empty());
    // Against the world's truth at the assessment's time (the latest truth at or before it).
    const double t_a = seconds(a.header().stamp());
    const auto& series = truth[a.container_id()];
    const std::pair<double, double>* at = nullptr;
    for (const auto& x : series) {
      if (x.first <= t_a + 1e-6) at = &x;
    }
    ASSERT_NE(at, nullptr) << "no SimTruth of " << a.container_id() << " before the assessment";
    EXPECT_LT(t_a - at->first, 1800.0);
    EXPECT_NEAR(a.available_water_pct(), at->second, 12.0)
        << "published " << a.available_water_pct() << " % at sim " << t_a << " s, truth "
        << at->second << " % (band " << a.band() << ", confidence " << a.confidence() << ")";
    EXPECT_GT(a.sigma_pct(), 0.0);
    EXPECT_EQ(statuses.size(), 4u);
    EXPECT_EQ(statuses[a.container_id()].visits(), 1u);
    EXPECT_EQ(statuses[a.container_id()].location(), "slot");
    for (const auto& e : irrigations) EXPECT_EQ(e.status(), "applied") << e.reason();
  }

  // What the scheduler persisted.
  sqlite3* sdb = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &sdb, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM visits WHERE status='completed'"), 1);
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM measurements WHERE kind='soil_surface' AND status='ok'"), 1);
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM measurements WHERE kind='sample'"), 1);
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM measurements WHERE kind='probe'"), 1);
  // The visit's three views, their canopy and probe path in its history (issue 13).
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM measurements WHERE kind='canopy' AND status='clear' "
                           "AND json_extract(payload, '$.views')=3 "
                           "AND json_extract(payload, '$.soil_seen_frac')>0.9 "
                           "AND json_extract(payload, '$.height_m')>0.1"),
            1);
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM assessments"), 1);
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM decisions"), 1);
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM missions WHERE state='succeeded'"), 2);
  const int irrigated = sql_count(sdb, "SELECT COUNT(*) FROM decisions WHERE irrigate=1");
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM irrigations WHERE status='applied'"), irrigated);
  sqlite3_close(sdb);
  EXPECT_NE(read_file(dir / "report.md").find("completed"), std::string::npos);

  // Nothing of the graph is left running.
  EXPECT_FALSE(testing::graph_processes_left(kDomain)) << "processes of the graph are still running";
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace iwm
