// A scheduler killed with SIGKILL mid-visit and restarted on its database resumes: the
// interrupted visits complete, nothing confirmed is done twice (no second fetch of a fetched
// container, no second decision, no irrigation applied twice), every container ends in its
// slot and the measurements of each visit are on record. The graph runs as processes
// (deploy/launch.sh) on its own domain; tests/integration/restart_scenario.sh kills and restarts.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <map>

#include "graph_test_util.hpp"

namespace iwm {
namespace {

using testing::read_file;
using testing::sql_count;
constexpr int kDomain = 171;

TEST(Integration, SchedulerKilledMidVisitResumesFromItsDatabase) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("iwm-restart-test-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string src = IWM_SOURCE_DIR;
  const std::string bin = IWM_BINARY_DIR;
  const std::string db = (dir / "iwm.db").string();
  const std::string cmd = "IWM_BUILD_DIR=" + bin + " timeout 420 " + src +
                          "/deploy/launch.sh --domain " + std::to_string(kDomain) + " --log-dir " +
                          (dir / "logs").string() + " -- " + src +
                          "/tests/integration/restart_scenario.sh " + bin +
                          "/services/scheduler/iwm_scheduler " + src + "/config/iwm.yaml " + db +
                          " " + dir.string() + " > " + (dir / "scenario.out").string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  const std::string out = read_file(dir / "scenario.out");
  const std::string run2 = read_file(dir / "run2.out");
  const std::string run3 = read_file(dir / "run3.out");
  ASSERT_EQ(rc, 0) << out << "\n--- run1\n" << read_file(dir / "run1.out") << "\n--- run2\n"
                   << run2 << "\n--- run3\n" << run3;
  EXPECT_EQ(testing::count_lines_with(out, "killed (SIGKILL)"), 2) << out;
  EXPECT_NE(run2.find("resumed after a restart"), std::string::npos) << run2;
  EXPECT_NE(run3.find("resumed after a restart"), std::string::npos) << run3;

  sqlite3* sdb = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &sdb, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM visits"), 2);
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM visits WHERE status='completed'"), 2);
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM containers WHERE location<>'slot'"), 0);
  // One fetch per visit: the first visit's container was fetched before the kill and not again.
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM missions WHERE type='fetch'"), 2);
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM missions WHERE type='fetch' AND state='succeeded'"), 2);
  // One assessment and one decision per visit, each visit's measurements on record.
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(DISTINCT visit_id) FROM decisions"), 2);
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM decisions"), 2);
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM assessments"), 2);
  for (const char* kind : {"soil_surface", "sample", "probe"}) {
    EXPECT_EQ(sql_count(sdb, std::string("SELECT COUNT(DISTINCT visit_id) FROM measurements WHERE kind='") +
                                 kind + "'"),
              2)
        << kind;
  }
  const int decided = sql_count(sdb, "SELECT COUNT(*) FROM decisions WHERE irrigate=1");
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM irrigations WHERE status='applied'"), decided);
  EXPECT_EQ(sql_count(sdb, "SELECT COUNT(*) FROM irrigations WHERE status<>'applied'"), 0);
  sqlite3_close(sdb);

  // The world got each irrigation once: the simulated world logs every command it applies.
  testing::expect_each_irrigation_applied_once(read_file(dir / "logs" / "sim.log"), decided);

  EXPECT_FALSE(testing::graph_processes_left(kDomain)) << "processes of the graph are still running";
  if (!HasFailure()) std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace iwm
