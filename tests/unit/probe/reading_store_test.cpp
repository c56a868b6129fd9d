// ReadingStore: executed probe requests survive a restart (reopen of the same SQLite file).
#include "iwm/probe/reading_store.hpp"

#include <gtest/gtest.h>

#include "temp_db.hpp"
#include <sqlite3.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace iwm::probe {
namespace {

using iwm::testing::temp_db;

StoredReading reading(const std::string& id) {
  StoredReading r;
  r.request_id = id;
  r.container_id = "c3";
  r.insertion_depth_m = 0.0031;
  r.window_s = 1.0;
  r.quality = "ok";
  r.raw = 1234.5;
  r.resistance_ohm = 4321.0;
  r.vwc = 0.2468;
  r.vwc_std = 0.0021;
  r.samples = 50;
  r.texture = "medium";
  r.stamp_ns = 1234567890123LL;
  r.seq = 7;
  return r;
}

TEST(ReadingStore, ReadingSurvivesReopenAndKeepsEveryField) {
  const std::string path = temp_db("reopen.db");
  {
    ReadingStore s(path, "domain-164");
    EXPECT_EQ(s.size(), 0u);
    s.put(reading("v1/probe-4"));
  }
  ReadingStore s(path, "domain-164");
  EXPECT_EQ(s.size(), 1u);
  EXPECT_EQ(s.max_seq(), 7u);
  const auto r = s.find("v1/probe-4");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->container_id, "c3");
  EXPECT_DOUBLE_EQ(r->insertion_depth_m, 0.0031);
  EXPECT_DOUBLE_EQ(r->raw, 1234.5);
  EXPECT_DOUBLE_EQ(r->vwc, 0.2468);
  EXPECT_EQ(r->samples, 50u);
  EXPECT_EQ(r->texture, "medium");
  EXPECT_EQ(r->stamp_ns, 1234567890123LL);
  EXPECT_EQ(r->seq, 7u);
  EXPECT_FALSE(s.find("v1/probe-5"));
}

TEST(ReadingStore, UsesWalJournal) {
  const std::string path = temp_db("wal.db");
  { ReadingStore s(path, "x"); }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "PRAGMA journal_mode", -1, &st, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(st), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(st, 0)), "wal");
  sqlite3_finalize(st);
  sqlite3_close(db);
}

TEST(ReadingStore, ScopesAreSeparateAndReplaceKeepsOneRow) {
  const std::string path = temp_db("scope.db");
  ReadingStore a(path, "domain-1");
  ReadingStore b(path, "domain-2");
  a.put(reading("r1"));
  EXPECT_TRUE(a.find("r1"));
  EXPECT_FALSE(b.find("r1"));
  StoredReading again = reading("r1");
  again.vwc = 0.1;
  a.put(again);
  EXPECT_EQ(a.size(), 1u);
  EXPECT_DOUBLE_EQ(a.find("r1")->vwc, 0.1);
}

TEST(ReadingStore, SameRequestNeedsContainerDepthAndWindow) {
  const StoredReading r = reading("r1");
  EXPECT_TRUE(same_request(r, "c3", 0.0031, 1.0));
  EXPECT_FALSE(same_request(r, "c4", 0.0031, 1.0));
  EXPECT_FALSE(same_request(r, "c3", 0.0032, 1.0));
  EXPECT_FALSE(same_request(r, "c3", 0.0031, 2.0));
}

TEST(ReadingStore, PruneDeletesOnlyOldEntries) {
  ReadingStore s(":memory:", "x");
  s.put(reading("r1"));
  EXPECT_EQ(s.prune_older_than(3600.0), 0u);
  EXPECT_EQ(s.size(), 1u);
  EXPECT_EQ(s.prune_older_than(-1.0), 1u);  // "older than a second in the future": all
  EXPECT_EQ(s.size(), 0u);
}

TEST(ReadingStore, UnusablePathIsAClearError) {
  try {
    ReadingStore s("/proc/iwm-no-such-dir/probe.db", "x");
    FAIL() << "expected ReadingStoreError";
  } catch (const ReadingStoreError& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/iwm-no-such-dir"), std::string::npos) << e.what();
  }
}

TEST(ReadingStore, AutoPathFollowsXdgStateHome) {
  const char* old = std::getenv("XDG_STATE_HOME");
  const std::string saved = old ? old : "";
  setenv("XDG_STATE_HOME", "/var/tmp/xdg-test", 1);
  EXPECT_EQ(resolve_state_path("auto"), "/var/tmp/xdg-test/iwm/probe.db");
  unsetenv("XDG_STATE_HOME");
  EXPECT_EQ(resolve_state_path("auto"),
            "/tmp/iwm-state-" + std::to_string(static_cast<long>(::getuid())) + "/probe.db");
  EXPECT_EQ(resolve_state_path(":memory:"), ":memory:");
  EXPECT_EQ(resolve_state_path("/x/y.db"), "/x/y.db");
  if (old) setenv("XDG_STATE_HOME", saved.c_str(), 1);
}

}  // namespace
}  // namespace iwm::probe
