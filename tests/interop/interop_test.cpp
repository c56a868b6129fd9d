// A Cyclone DDS subscriber (iwm_cyclone_echo, typed by idlc from idl/) listens while the Fast DDS
// graph runs one visit on domain 215. What it decoded must be what the scheduler persisted:
// same containers, same assessment, numbers in range, and one DDS instance per container key.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sqlite3.h>

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "background_graph.hpp"

namespace iwm {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
constexpr int kDomain = 215;

struct Row {
  std::string container_id;
  std::string visit_id;
  double available_water_pct = NAN;
  std::string band;
};

std::vector<std::vector<std::string>> sql_rows(sqlite3* db, const std::string& sql) {
  std::vector<std::vector<std::string>> rows;
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << sqlite3_errmsg(db) << " in " << sql;
    return rows;
  }
  while (sqlite3_step(st) == SQLITE_ROW) {
    std::vector<std::string> r;
    for (int i = 0; i < sqlite3_column_count(st); ++i) {
      const unsigned char* t = sqlite3_column_text(st, i);
      r.emplace_back(t ? reinterpret_cast<const char*>(t) : "");
    }
    rows.push_back(std::move(r));
  }
  sqlite3_finalize(st);
  return rows;
}

bool finite3(const json& v) {
  return v.is_array() && v.size() == 3 && v[0].is_number() && v[1].is_number() &&
         v[2].is_number();
}

TEST(Interop, CycloneSubscriberDecodesTheSoilDataOfAVisit) {
  const std::string src = IWM_SOURCE_DIR;
  const std::string bin = IWM_BINARY_DIR;
  const fs::path dir = fs::path(bin) / "tests" / "interop" / ("run-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string db = (dir / "iwm.db").string();
  const std::string jsonl = (dir / "cyclone.jsonl").string();
  // The shipped config with the ROS 2 mirror on (ros2.enabled), beside the calibration file
  // it names relative to itself.
  const std::string config = (dir / "iwm.yaml").string();
  {
    std::string text = testing::read_text(src + "/config/iwm.yaml");
    const std::string off = "ros2:\n  enabled: false";
    const auto at = text.find(off);
    ASSERT_NE(at, std::string::npos) << "config/iwm.yaml has no ros2.enabled: false";
    text.replace(at, off.size(), "ros2:\n  enabled: true");
    std::ofstream(config) << text;
    fs::copy_file(src + "/config/calibration.yaml", dir / "calibration.yaml");
  }
  const std::string cmd =
      "IWM_BUILD_DIR=" + bin + " timeout 300 " + src + "/deploy/launch.sh --domain " +
      std::to_string(kDomain) + " --config " + config + " --log-dir " + (dir / "logs").string() +
      " -- " + std::string(IWM_INTEROP_DIR) + "/echo_during_visit.sh " + IWM_CYCLONE_ECHO + " " +
      jsonl + " --ros2 -- " + bin + "/services/scheduler/iwm_scheduler --domain " +
      std::to_string(kDomain) + " --config " + config + " --database " + db + " --visits 1";
  std::string out;
  const int rc = testing::run_command(cmd, &out);
  ASSERT_EQ(rc, 0) << out;
  ASSERT_NE(out.find("visit completed"), std::string::npos) << out;

  // What Cyclone decoded, by topic.
  std::map<std::string, std::vector<json>> by_topic;
  std::istringstream lines(testing::read_text(jsonl));
  for (std::string line; std::getline(lines, line);) {
    const json j = json::parse(line, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << "not JSON: " << line;
    by_topic[j.value("topic", "")].push_back(j);
  }
  const auto& surfaces = by_topic["iwm/soil/surface"];
  const auto& assessments = by_topic["iwm/soil/assessment"];
  const auto& statuses = by_topic["iwm/greenhouse/container_status"];
  ASSERT_FALSE(surfaces.empty()) << out;
  ASSERT_FALSE(assessments.empty()) << out;
  ASSERT_FALSE(statuses.empty()) << out;

  // Keys: the instance each sample arrived on is the one Cyclone computes from its key, and
  // there is exactly one instance per container id on each topic.
  for (const auto& [topic, samples] : by_topic) {
    if (topic.rfind("rt/", 0) == 0) continue;  // the ROS 2 mirror has no key
    std::map<std::string, std::string> instance_of;
    std::set<std::string> instances;
    for (const auto& j : samples) {
      EXPECT_TRUE(j.value("key_matches", false)) << j.dump();
      const std::string id = j.value("container_id", "");
      const std::string inst = j.value("instance", "");
      EXPECT_FALSE(id.empty()) << j.dump();
      auto [it, fresh] = instance_of.emplace(id, inst);
      EXPECT_EQ(it->second, inst) << topic << ": " << id << " on two instances";
      if (fresh) instances.insert(inst);
    }
    EXPECT_EQ(instances.size(), instance_of.size()) << topic << ": two containers share an instance";
  }

  sqlite3* sdb = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &sdb, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  const auto visits = sql_rows(sdb, "SELECT id, container_id FROM visits WHERE status='completed'");
  const auto rows = sql_rows(sdb, "SELECT container_id, available_water_pct, band, visit_id FROM assessments");
  const auto containers = sql_rows(sdb, "SELECT id, slot, texture FROM containers ORDER BY id");
  sqlite3_close(sdb);
  ASSERT_EQ(visits.size(), 1u);
  ASSERT_EQ(rows.size(), 1u);
  const std::string visited = visits[0][1];

  // The soil surface of the visited container, as the perception service published it.
  const json* surface = nullptr;
  for (const auto& j : surfaces) {
    if (j["container_id"] == visited && j["status"] == "ok") surface = &j;
  }
  ASSERT_NE(surface, nullptr) << "no ok soil surface for " << visited;
  const json& s = *surface;
  ASSERT_TRUE(finite3(s["center"])) << s.dump();
  ASSERT_TRUE(finite3(s["target"])) << s.dump();
  EXPECT_NEAR(s["center"][1].get<double>(), 0.55, 0.05);  // the pot at the workstation
  EXPECT_GT(s["center"][2].get<double>(), 0.0);
  EXPECT_LT(s["center"][2].get<double>(), 0.25);
  EXPECT_GT(s["target"][1].get<double>(), s["g_min"][1].get<double>());  // 3 cm beyond g_min
  EXPECT_GT(s["inliers"].get<int>(), 100);
  EXPECT_GT(s["plane"][2].get<double>(), 0.9);  // normal close to +z
  EXPECT_LT(s["tilt_deg"].get<double>(), 20.0);
  EXPECT_GT(s["timings"].get<int>(), 0);
  EXPECT_FALSE(s["request_id"].get<std::string>().empty());

  // The assessment is the one in the scheduler's database.
  const json& a = assessments.back();
  EXPECT_EQ(a["container_id"], rows[0][0]);
  EXPECT_EQ(a["visit_id"], rows[0][3]);
  EXPECT_EQ(a["visit_id"], visits[0][0]);
  ASSERT_TRUE(a["available_water_pct"].is_number()) << a.dump();
  EXPECT_NEAR(a["available_water_pct"].get<double>(), std::stod(rows[0][1]), 1e-6);
  EXPECT_EQ(a["band"], rows[0][2]);
  EXPECT_TRUE(std::set<std::string>({"0-25", "25-50", "50-75", "75-100"}).count(a["band"]));
  EXPECT_GE(a["confidence"].get<double>(), 0.0);
  EXPECT_LE(a["confidence"].get<double>(), 1.0);
  EXPECT_FALSE(a["modalities"].empty());
  EXPECT_GT(a["vwc"].get<double>(), 0.0);
  EXPECT_GT(a["compliance_m_per_n"].get<double>(), 0.0);

  // Every registered container's status, the visited one back in its slot after one visit.
  std::map<std::string, json> last_status;
  for (const auto& j : statuses) last_status[j["container_id"]] = j;
  ASSERT_EQ(last_status.size(), containers.size());
  for (const auto& c : containers) {
    ASSERT_EQ(last_status.count(c[0]), 1u) << c[0];
    const json& st = last_status[c[0]];
    EXPECT_EQ(st["slot"], c[1]);
    EXPECT_EQ(st["texture"], c[2]);
    EXPECT_GT(st["taw_mm"].get<double>(), 0.0);
    EXPECT_GE(st["available_water_pct"].get<double>(), 0.0);
    EXPECT_LE(st["available_water_pct"].get<double>(), 100.0);
    EXPECT_EQ(st["visits"].get<int>(), c[0] == visited ? 1 : 0) << c[0];
  }
  EXPECT_EQ(last_status[visited]["location"], "slot");

  // The ROS 2 mirror, read by Cyclone with ROS 2's topic and type names: the same data.
  const auto& ros_surfaces = by_topic["rt/iwm/soil/surface"];
  const auto& ros_targets = by_topic["rt/iwm/soil/surface/target"];
  const auto& ros_assessments = by_topic["rt/iwm/soil/assessment"];
  const auto& ros_statuses = by_topic["rt/iwm/greenhouse/container_status"];
  ASSERT_EQ(ros_surfaces.size(), surfaces.size()) << out;
  ASSERT_FALSE(ros_targets.empty()) << out;
  ASSERT_EQ(ros_assessments.size(), assessments.size()) << out;
  ASSERT_FALSE(ros_statuses.empty()) << out;
  const json* ros_surface = nullptr;
  for (const auto& j : ros_surfaces) {
    if (j["request_id"] == s["request_id"]) ros_surface = &j;
  }
  ASSERT_NE(ros_surface, nullptr) << "no ROS 2 soil surface for " << s["request_id"];
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ((*ros_surface)["target"][i].get<double>(), s["target"][i].get<double>());
    EXPECT_DOUBLE_EQ(ros_targets.back()["point"][i].get<double>(), s["target"][i].get<double>());
  }
  EXPECT_EQ((*ros_surface)["frame_id"], "base");
  EXPECT_EQ(ros_targets.back()["frame_id"], "base");
  const json& ra = ros_assessments.back();
  EXPECT_EQ(ra["container_id"], a["container_id"]);
  EXPECT_EQ(ra["visit_id"], a["visit_id"]);
  EXPECT_DOUBLE_EQ(ra["available_water_pct"].get<double>(), a["available_water_pct"].get<double>());
  EXPECT_EQ(ra["band"], a["band"]);
  EXPECT_EQ(ra["modalities"].get<std::size_t>(), a["modalities"].size());
  EXPECT_GT(ra["stamp_sec"].get<long long>(), 0);
  std::map<std::string, json> ros_last_status;
  for (const auto& j : ros_statuses) ros_last_status[j["container_id"]] = j;
  EXPECT_EQ(ros_last_status.size(), containers.size());
  EXPECT_EQ(ros_last_status[visited]["visits"].get<int>(), 1);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace iwm
