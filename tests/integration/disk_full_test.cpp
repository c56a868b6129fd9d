// The scheduler's database refuses writes in the middle of a visit (its file system full for
// 10 s, tests/integration/disk_full_scenario.sh): the scheduler says so in its
// log, sends nothing it could not record and advances no visit while it lasts, and when the
// database takes writes again resumes from what is on record: both visits complete, every
// container is back in its slot, each irrigation decided is applied once by the world.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>

#include "graph_test_util.hpp"

namespace iwm {
namespace {

using testing::read_file;
using testing::sql_count;
constexpr int kDomain = 172;

TEST(Integration, AFullDiskHoldsTheVisitAndTheSchedulerResumesWhenItCanWriteAgain) {
  if (::geteuid() != 0) GTEST_SKIP() << "mounting a file system for the database needs root";
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("iwm-disk-full-test-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "dbfs");
  const std::string src = IWM_SOURCE_DIR;
  const std::string bin = IWM_BINARY_DIR;
  const std::string cmd = "IWM_BUILD_DIR=" + bin + " timeout 420 " + src +
                          "/deploy/launch.sh --domain " + std::to_string(kDomain) + " --log-dir " +
                          (dir / "logs").string() + " -- unshare -m " + src +
                          "/tests/integration/disk_full_scenario.sh " + bin +
                          "/services/scheduler/iwm_scheduler " + src + "/config/iwm.yaml " +
                          (dir / "dbfs").string() + " " + dir.string() + " > " +
                          (dir / "scenario.out").string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  const std::string out = read_file(dir / "scenario.out");
  const std::string run = read_file(dir / "run.out");
  ASSERT_EQ(rc, 0) << out << "\n--- scheduler\n" << run;
  EXPECT_NE(out.find("visit steps while full: 0"), std::string::npos) << out << run;
  EXPECT_NE(run.find("the database refuses writes"), std::string::npos) << run;
  EXPECT_NE(run.find("the database takes writes again"), std::string::npos) << run;
  EXPECT_NE(run.find("resumed after the database took writes again"), std::string::npos) << run;
  const std::string sched_log = read_file(dir / "logs" / "scheduler.log") + run;
  EXPECT_NE(sched_log.find("database_unwritable"), std::string::npos) << sched_log;

  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2((dir / "db" / "iwm.db").c_str(), &db, SQLITE_OPEN_READONLY, nullptr),
            SQLITE_OK);
  EXPECT_EQ(sql_count(db, "SELECT COUNT(*) FROM visits WHERE status='completed'"), 2);
  EXPECT_EQ(sql_count(db, "SELECT COUNT(*) FROM visits WHERE status<>'completed'"), 0);
  EXPECT_EQ(sql_count(db, "SELECT COUNT(*) FROM containers WHERE location<>'slot'"), 0);
  EXPECT_EQ(sql_count(db, "SELECT COUNT(*) FROM decisions"), 2);
  EXPECT_EQ(
      sql_count(db, "SELECT COUNT(*) FROM missions WHERE type='fetch' AND state='succeeded'"), 2);
  const int decided = sql_count(db, "SELECT COUNT(*) FROM decisions WHERE irrigate=1");
  EXPECT_EQ(sql_count(db, "SELECT COUNT(*) FROM irrigations WHERE status='applied'"), decided);
  sqlite3_close(db);

  // The world applied each irrigation once.
  testing::expect_each_irrigation_applied_once(read_file(dir / "logs" / "sim.log"), decided);
  if (!HasFailure()) std::filesystem::remove_all(dir);  // kept for a look when it failed
}

}  // namespace
}  // namespace iwm
