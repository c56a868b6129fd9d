#pragma once
// A fresh SQLite database path for a unit test: in a directory of this test process under the
// system's temp dir, with the database and its WAL files removed.
#include <unistd.h>

#include <filesystem>
#include <string>

namespace iwm::testing {

inline std::string temp_db(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("iwm-unit-test-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string p = (dir / name).string();
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(p + suffix);
  return p;
}

}  // namespace iwm::testing
