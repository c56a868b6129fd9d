// The command ledger: once per id, the stored answer for repeats, across reopen (a restart),
// interrupted commands never run again, bounds by count and age, errors with the path.
#include "iwm/common/ledger.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <atomic>
#include <thread>
#include <vector>

#include "iwm/common/config.hpp"
#include "../temp_db.hpp"

namespace iwm::common {
namespace {

using Action = CommandLedger::Action;

TEST(CommandLedger, ExecutesOnceAndGivesRepeatsTheStoredAnswer) {
  CommandLedger l(":memory:", "arm/domain-1");
  auto a = l.admit("v1/sample-1", "c01|0.05");
  EXPECT_EQ(a.action, Action::Execute);
  EXPECT_EQ(l.admit("v1/sample-1", "c01|0.05").action, Action::InProgress);
  const std::string answer("\0\1binary\xff", 9);
  l.finish("v1/sample-1", answer);
  a = l.admit("v1/sample-1", "c01|0.05");
  EXPECT_EQ(a.action, Action::Repeat);
  EXPECT_EQ(a.entry.answer, answer);  // bytes, NULs included
  EXPECT_EQ(a.entry.state, LedgerState::Done);
  const auto s = l.stats();
  EXPECT_EQ(s.executed, 1u);
  EXPECT_EQ(s.repeats, 1u);
  EXPECT_EQ(s.in_progress, 1u);
}

TEST(CommandLedger, AnIdReusedForAnotherCommandIsAConflict) {
  CommandLedger l(":memory:", "ugv/domain-1");
  ASSERT_EQ(l.admit("m1", "fetch|c01|s1").action, Action::Execute);
  l.finish("m1", "ok");
  const auto a = l.admit("m1", "fetch|c02|s2");
  EXPECT_EQ(a.action, Action::Conflict);
  EXPECT_EQ(a.entry.signature, "fetch|c01|s1");
  EXPECT_EQ(l.stats().conflicts, 1u);
}

TEST(CommandLedger, SurvivesARestartAndNeverRerunsAnInterruptedCommand) {
  const std::string path = iwm::testing::temp_db("ledger_restart.db");
  {
    CommandLedger l(path, "ugv/domain-7");
    ASSERT_EQ(l.admit("done-1", "a").action, Action::Execute);
    l.finish("done-1", "answer-1");
    ASSERT_EQ(l.admit("running-2", "b").action, Action::Execute);
    l.set_counter("seq", 41);
    l.set_value("where", "{\"place\": \"workstation\"}");
  }  // the process "dies" with running-2 unfinished
  CommandLedger l(path, "ugv/domain-7");
  EXPECT_EQ(l.interrupted_at_open(), 1u);
  auto a = l.admit("done-1", "a");
  EXPECT_EQ(a.action, Action::Repeat);
  EXPECT_EQ(a.entry.answer, "answer-1");
  a = l.admit("running-2", "b");
  EXPECT_EQ(a.action, Action::Interrupted);
  l.finish("running-2", "failed: interrupted");
  EXPECT_EQ(l.admit("running-2", "b").action, Action::Repeat);
  EXPECT_EQ(l.counter("seq"), 41u);
  EXPECT_EQ(l.counter("never"), 0u);
  EXPECT_EQ(l.value("where").value_or(""), "{\"place\": \"workstation\"}");
  EXPECT_FALSE(l.value("never").has_value());
}

TEST(CommandLedger, ScopesSharingAFileAreSeparate) {
  const std::string path = iwm::testing::temp_db("ledger_scopes.db");
  CommandLedger a(path, "probe/domain-1");
  CommandLedger b(path, "probe/domain-2");
  ASSERT_EQ(a.admit("r1", "x").action, Action::Execute);
  EXPECT_EQ(b.admit("r1", "x").action, Action::Execute);
  EXPECT_EQ(a.size(), 1u);
  EXPECT_EQ(b.size(), 1u);
}

TEST(CommandLedger, KeepsAtMostMaxEntriesDroppingTheOldestFinished) {
  LedgerOptions o;
  o.max_entries = 10;
  CommandLedger l(":memory:", "camera/domain-1", o);
  for (int i = 0; i < 200; ++i) {
    const std::string id = "c" + std::to_string(i);
    ASSERT_EQ(l.admit(id, "").action, Action::Execute);
    l.finish(id, "a");
  }
  l.prune();
  EXPECT_EQ(l.size(), 10u);
  EXPECT_FALSE(l.find("c0").has_value());
  EXPECT_TRUE(l.find("c199").has_value());
  EXPECT_GE(l.stats().pruned, 190u);
}

TEST(CommandLedger, UnfinishedEntriesAreNotDroppedForCount) {
  LedgerOptions o;
  o.max_entries = 10;
  CommandLedger l(":memory:", "arm/domain-1", o);
  ASSERT_EQ(l.admit("long-running", "").action, Action::Execute);
  for (int i = 0; i < 30; ++i) {
    const std::string id = "c" + std::to_string(i);
    l.admit(id, "");
    l.finish(id, "a");
  }
  l.prune();
  EXPECT_EQ(l.admit("long-running", "").action, Action::InProgress);
}

TEST(CommandLedger, DropsEntriesOlderThanTheRetention) {
  const std::string path = iwm::testing::temp_db("ledger_age.db");
  {
    CommandLedger l(path, "s");
    l.admit("old", "");
    l.finish("old", "a");
    l.admit("new", "");
    l.finish("new", "b");
  }
  {  // age "old" by two days, as if it had been written then
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db,
                           "UPDATE command_ledger SET admitted_wall_s=admitted_wall_s-172800, "
                           "finished_wall_s=finished_wall_s-172800 WHERE id='old'",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  LedgerOptions o;
  o.retention_days = 1.0;
  CommandLedger l(path, "s", o);  // prunes when it opens
  EXPECT_FALSE(l.find("old").has_value());
  EXPECT_TRUE(l.find("new").has_value());
}

TEST(CommandLedger, ForgetLetsARefusedIdBeSentAgain) {
  CommandLedger l(":memory:", "s");
  ASSERT_EQ(l.admit("x", "").action, Action::Execute);
  l.forget("x");
  EXPECT_EQ(l.admit("x", "").action, Action::Execute);
}

TEST(CommandLedger, ConcurrentAdmissionsOfOneIdExecuteItOnce) {
  CommandLedger l(":memory:", "s");
  std::atomic<int> executed{0};
  std::vector<std::thread> ts;
  for (int t = 0; t < 8; ++t) {
    ts.emplace_back([&] {
      for (int i = 0; i < 50; ++i) {
        if (l.admit("id-" + std::to_string(i), "").action == Action::Execute) ++executed;
      }
    });
  }
  for (auto& t : ts) t.join();
  EXPECT_EQ(executed.load(), 50);
}

TEST(CommandLedger, UnopenableFileIsAnErrorWithThePath) {
  const std::string dir = iwm::testing::temp_db("ledger_dir_as_file");
  std::filesystem::create_directories(dir);  // a directory where the file should be
  try {
    CommandLedger l(dir, "s");
    FAIL() << "opened a directory as a database";
  } catch (const LedgerError& e) {
    EXPECT_NE(std::string(e.what()).find(dir), std::string::npos) << e.what();
  }
  // open_ledger falls back to memory and still works
  LedgerOptions o;
  o.database = dir;
  auto l = open_ledger(o, "x.db", "s");
  EXPECT_EQ(l->path(), ":memory:");
  EXPECT_EQ(l->admit("a", "").action, Action::Execute);
}

TEST(CommandLedger, ConfigKeysAreDeclaredAndChecked) {
  Schema s("arm");
  add_ledger_keys(s, "arm.db");
  auto p = s.load_string("arm: {state: {database: ':memory:', max_entries: 50}}");
  const auto o = ledger_options(p);
  EXPECT_EQ(o.database, ":memory:");
  EXPECT_EQ(o.max_entries, 50);
  EXPECT_DOUBLE_EQ(o.retention_days, 14.0);
  try {
    s.load_string("arm: {state: {max_entries: 1}}");
    FAIL() << "max_entries 1 accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "arm.state.max_entries");
  }
  EXPECT_EQ(resolve_state_path("/x/y.db", "arm.db"), "/x/y.db");
  EXPECT_NE(resolve_state_path("auto", "arm.db").find("arm.db"), std::string::npos);
}

}  // namespace
}  // namespace iwm::common
