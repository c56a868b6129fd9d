#pragma once
// Helpers shared by the multi-process graph tests: SQLite counts, files, stray processes.
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <string>

namespace iwm::testing {

/// The single integer a query returns (-1 and a test failure on a bad query).
inline int sql_count(sqlite3* db, const std::string& sql) {
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) {
    ADD_FAILURE() << sqlite3_errmsg(db) << " in " << sql;
    return -1;
  }
  int n = -1;
  if (sqlite3_step(st) == SQLITE_ROW) n = sqlite3_column_int(st, 0);
  sqlite3_finalize(st);
  return n;
}

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// Lines of `text` containing `needle`.
inline int count_lines_with(const std::string& text, const std::string& needle) {
  int n = 0;
  std::size_t pos = 0;
  while ((pos = text.find(needle, pos)) != std::string::npos) {
    ++n;
    pos += needle.size();
  }
  return n;
}

/// The simulated world logs every irrigation command it applies (`irrigation_applied ...
/// command=ID`): `decided` of them, each once.
inline void expect_each_irrigation_applied_once(const std::string& sim_log, int decided) {
  const std::regex applied(R"(irrigation_applied.*command=(\S+))");
  std::multiset<std::string> commands;
  for (auto it = std::sregex_iterator(sim_log.begin(), sim_log.end(), applied);
       it != std::sregex_iterator(); ++it) {
    commands.insert((*it)[1].str());
  }
  EXPECT_EQ(static_cast<int>(commands.size()), decided) << sim_log;
  for (const auto& c : commands) EXPECT_EQ(commands.count(c), 1u) << c << " applied twice";
}

/// True when a process of the graph on `domain` is still running.
inline bool graph_processes_left(int domain) {
  // The bracket keeps the pattern from matching the shell that runs pgrep.
  const std::string d = std::to_string(domain);
  const std::string cmd =
      "pgrep -f -- 'iwm_.*--domain [" + d.substr(0, 1) + "]" + d.substr(1) + " ' > /dev/null";
  return std::system(cmd.c_str()) == 0;
}

}  // namespace iwm::testing
