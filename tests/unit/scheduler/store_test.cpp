#include "iwm/scheduler/store.hpp"

#include <gtest/gtest.h>

#include "temp_db.hpp"

#include <cstdio>
#include <sqlite3.h>

namespace iwm::scheduler {
namespace {

using iwm::testing::temp_db;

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

TEST(Store, OffsetsAreUpsertedPerModalityAndSurviveReopen) {
  const std::string path = temp_db("iwm_store_offsets_test.db");
  const auto gh = common::make_greenhouse(2, 1);
  {
    Store s(path);
    s.register_containers(gh, WaterState{5.0, 4.0, 0.0});
    EXPECT_TRUE(s.offsets("c0001").empty());
    s.save_offset({"c0001", "feel", 3.0, 9.0, 1, 10.0});
    s.save_offset({"c0001", "feel", 4.5, 6.0, 2, 20.0, 1.75});  // the same row, updated
    s.save_offset({"c0001", "appearance", -2.0, 30.0, 2, 20.0});
    // An unknown container violates the foreign key.
    EXPECT_THROW(s.save_offset({"ghost", "feel", 0.0, 1.0, 1, 0.0}), StoreError);
  }
  Store s(path);
  const auto rows = s.offsets("c0001");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].modality, "appearance");
  EXPECT_DOUBLE_EQ(rows[0].offset_pct, -2.0);
  EXPECT_EQ(rows[1].modality, "feel");
  EXPECT_DOUBLE_EQ(rows[1].offset_pct, 4.5);
  EXPECT_DOUBLE_EQ(rows[1].variance_pct2, 6.0);
  EXPECT_EQ(rows[1].updates, 2);
  EXPECT_DOUBLE_EQ(rows[1].time_s, 20.0);
  EXPECT_DOUBLE_EQ(rows[1].scatter_ratio_sum, 1.75);
  EXPECT_TRUE(s.offsets("c0002").empty());
}

// A database written by a version-1 scheduler (before the history offsets) is migrated in
// place: its rows are kept, the version becomes 2 and the offsets table exists.
TEST(Store, MigratesAVersion1DatabaseKeepingItsRows) {
  const std::string path = temp_db("iwm_store_v1_test.db");
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    const char* v1 = R"SQL(
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE containers(
  id TEXT PRIMARY KEY, slot TEXT NOT NULL, texture TEXT NOT NULL, location TEXT NOT NULL,
  depletion_mm REAL NOT NULL, variance_mm2 REAL NOT NULL, belief_time_s REAL NOT NULL,
  last_visit_s REAL NOT NULL, last_irrigation_l REAL NOT NULL, visits INTEGER NOT NULL);
CREATE TABLE visits(
  id TEXT PRIMARY KEY, container_id TEXT NOT NULL REFERENCES containers(id),
  started_s REAL NOT NULL, ended_s REAL NOT NULL, status TEXT NOT NULL, reason TEXT NOT NULL);
INSERT INTO containers VALUES('c0001', 's1', 'medium', 'slot', 7.5, 4.0, 3.0, 2.0, 0.0, 4);
INSERT INTO visits VALUES('v1', 'c0001', 1.0, 2.0, 'completed', '');
INSERT INTO meta VALUES('schema_version', '1');
)SQL";
    ASSERT_EQ(sqlite3_exec(db, v1, nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  Store s(path);
  EXPECT_EQ(s.schema_version(), Store::kSchemaVersion);
  ASSERT_TRUE(s.container("c0001"));
  EXPECT_DOUBLE_EQ(s.container("c0001")->water.depletion_mm, 7.5);
  EXPECT_EQ(s.container("c0001")->visits, 4);
  EXPECT_EQ(s.visits("c0001").size(), 1u);
  EXPECT_TRUE(s.offsets("c0001").empty());
  s.save_offset({"c0001", "feel", 1.0, 2.0, 3, 4.0});
  EXPECT_EQ(s.offsets("c0001").size(), 1u);
  // v8: a visit recorded before it has no UGV; one recorded now keeps it.
  EXPECT_FALSE(s.visit_ugv("v1"));
  s.begin_visit({"v2", "c0001", 3.0, -1, "running", ""});
  s.set_visit_ugv("v2", "ugv2");
  EXPECT_EQ(s.visit_ugv("v2"), std::optional<std::string>("ugv2"));
  EXPECT_THROW(s.set_visit_ugv("no-such-visit", "ugv1"), StoreError);  // references visits
}

TEST(Store, RejectsUpdatesOfUnknownContainers) {
  Store s(":memory:");
  ContainerRow r;
  r.id = "ghost";
  EXPECT_THROW(s.save_container(r), StoreError);
  // A visit of an unknown container violates the foreign key.
  EXPECT_THROW(s.begin_visit({"v", "ghost", 0, -1, "running", ""}), StoreError);
}

// The store keeps its prepared statements: each use starts unbound and from the first row, and
// one that failed does not spoil the next.
TEST(Store, ReusedStatementsStartAfresh) {
  Store s(":memory:");
  const auto gh = common::make_greenhouse(3, 1);
  ASSERT_EQ(s.register_containers(gh, WaterState{0.0, 4.0, 0.0}), 3);
  for (int round = 0; round < 3; ++round) {
    for (const auto& c : gh.containers) {
      const auto r = s.container(c.id);
      ASSERT_TRUE(r.has_value());
      EXPECT_EQ(r->id, c.id);
    }
    EXPECT_FALSE(s.container("ghost").has_value());
    EXPECT_EQ(s.containers().size(), 3u);
    EXPECT_THROW(s.begin_visit({"v", "ghost", 0, -1, "running", ""}), StoreError);
    s.begin_visit({"v" + std::to_string(round), gh.containers[0].id, 1.0 * round, -1, "running", ""});
  }
  EXPECT_EQ(s.visits(gh.containers[0].id).size(), 3u);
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

namespace iwm::scheduler {
namespace {

// writable() answers whether a write goes through now, without throwing: no while another
// connection holds the write lock (after the busy timeout), yes again once it lets go.
TEST(Store, SaysWhetherItTakesAWriteNow) {
  const std::string path = iwm::testing::temp_db("writable.db");
  Store store(path);
  EXPECT_TRUE(store.writable());
  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN IMMEDIATE;", nullptr, nullptr, nullptr), SQLITE_OK);
  EXPECT_FALSE(store.writable());
  EXPECT_THROW(store.set_meta("k", "v"), StoreError);
  ASSERT_EQ(sqlite3_exec(other, "COMMIT;", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(other);
  EXPECT_TRUE(store.writable());
  store.set_meta("k", "v");
  EXPECT_EQ(store.meta("k").value_or(""), "v");
}

}  // namespace
}  // namespace iwm::scheduler
