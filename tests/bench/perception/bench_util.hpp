#pragma once
// Helpers of the perception benchmarks that run real service processes: a child process that
// is stopped with SIGTERM and reaped when it goes out of scope, and percentiles.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

extern char** environ;

namespace iwm::bench {

/// Linear-interpolated quantile `q` (0..1) of `v`; NaN when empty.
inline double pct(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double k = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(k);
  const auto j = std::min(v.size() - 1, i + 1);
  return v[i] + (k - static_cast<double>(i)) * (v[j] - v[i]);
}

/// The service under test as a child process; SIGTERM and reaped on destruction.
class Child {
 public:
  explicit Child(const std::vector<std::string>& argv) {
    std::vector<char*> a;
    for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    if (posix_spawn(&pid_, a[0], nullptr, nullptr, a.data(), environ) != 0) pid_ = -1;
  }
  ~Child() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    int st = 0;
    waitpid(pid_, &st, 0);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  bool running() const { return pid_ > 0; }

 private:
  pid_t pid_ = -1;
};

}  // namespace iwm::bench
