#include "iwm/scheduler/store.hpp"

#include <gtest/gtest.h>

#include <cstdio>

namespace iwm::scheduler {
namespace {

std::string temp_db(const char* name) {
  const std::string p = ::testing::TempDir() + "/" + name;
  std::remove(p.c_str());
  std::remove((p + "-wal").c_str());
  std::remove((p + "-shm").c_str());
  return p;
}

TEST(Store, SurvivesReopenAndKeepsExistingRows) {
  const std::string path = temp_db("iwm_store_test.db");
  const auto gh = common::make_greenhouse(3, 1);
  {
    Store s(path);
    EXPECT_EQ(s.schema_version(), Store::kSchemaVersion);
    EXPECT_EQ(s.register_containers(gh, WaterState{5.0, 4.0, 0.0}), 3);
    auto row = *s.container("c0001");
    row.water.depletion_mm = 7.5;
    row.visits = 2;
    s.save_container(row);
    s.begin_visit({"v1", "c0001", 10.0, -1, "running", ""});
    s.add_measurement("v1", "probe", "v1/probe-1", "ok", 11.0, R"({"vwc":0.2})");
    s.add_measurement("v1", "probe", "v1/probe-1", "ok", 11.0, R"({"vwc":0.2})");  // republished
    s.upsert_irrigation({"v1/irrigate-1", "v1", "c0001", 0.25, "commanded", "", 12.0});
    s.upsert_irrigation({"v1/irrigate-1", "v1", "c0001", 0.25, "applied", "", 12.0});
  }
  Store s(path);
  EXPECT_EQ(s.register_containers(gh, WaterState{0.0, 0.0, 0.0}), 0);
  EXPECT_DOUBLE_EQ(s.container("c0001")->water.depletion_mm, 7.5);
  EXPECT_EQ(s.container("c0001")->visits, 2);
  EXPECT_FALSE(s.container("nope"));
  EXPECT_EQ(s.count_measurements("v1", "probe"), 1);
  ASSERT_EQ(s.unfinished_visits().size(), 1u);
  s.end_visit("v1", 20.0, "completed", "");
  EXPECT_TRUE(s.unfinished_visits().empty());
  EXPECT_DOUBLE_EQ(s.applied_litres(), 0.25);
  ASSERT_EQ(s.irrigations("c0001").size(), 1u);
}

TEST(Store, RejectsUpdatesOfUnknownContainers) {
  Store s(":memory:");
  ContainerRow r;
  r.id = "ghost";
  EXPECT_THROW(s.save_container(r), StoreError);
  // A visit of an unknown container violates the foreign key.
  EXPECT_THROW(s.begin_visit({"v", "ghost", 0, -1, "running", ""}), StoreError);
}

TEST(Store, UnopenablePathIsAClearError) {
  try {
    Store s("/nonexistent-dir/x.db");
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.db"), std::string::npos);
  }
}

}  // namespace
}  // namespace iwm::scheduler
