#pragma once
// The iwm graph (deploy/launch.sh) as a background process group for tests that need it
// running while they act on it: started with a profile and domain, ready when launch.sh says
// so, stopped (SIGTERM, then SIGKILL to the whole group) when the object goes away, even when
// the test failed.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace iwm::testing {

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class BackgroundGraph {
 public:
  /// Starts `launch.sh --domain D --profile P --log-dir DIR/logs` with stdout/stderr in
  /// DIR/launch.out. `bin` is the build directory (IWM_BUILD_DIR).
  BackgroundGraph(const std::string& src, const std::string& bin, int domain,
                  const std::string& profile, const std::filesystem::path& dir)
      : out_(dir / "launch.out"), log_dir_(dir / "logs") {
    std::filesystem::create_directories(log_dir_);
    const std::string launch = src + "/deploy/launch.sh";
    const std::string dom = std::to_string(domain);
    const std::string logs = log_dir_.string();
    const std::string out = out_.string();
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);
      ::setenv("IWM_BUILD_DIR", bin.c_str(), 1);
      std::FILE* f = std::freopen(out.c_str(), "w", stdout);
      (void)f;
      ::dup2(::fileno(stdout), ::fileno(stderr));
      ::execl("/bin/bash", "bash", launch.c_str(), "--domain", dom.c_str(), "--profile",
              profile.c_str(), "--log-dir", logs.c_str(), "--ready-timeout", "90",
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
    if (pid_ > 0) ::setpgid(pid_, pid_);
  }
  ~BackgroundGraph() { stop(); }
  BackgroundGraph(const BackgroundGraph&) = delete;
  BackgroundGraph& operator=(const BackgroundGraph&) = delete;

  /// Waits for launch.sh's "graph running" line; false if it exited or timed out.
  bool wait_ready(std::chrono::seconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (read_text(out_).find("graph running") != std::string::npos) return true;
      int status = 0;
      if (pid_ <= 0 || ::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    return false;
  }

  /// Stops the graph; launch.sh forwards SIGTERM to every service and cleans up.
  void stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(25);
    int status = 0;
    while (::waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        ::kill(-pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    // Services are in launch.sh's process group; none may outlive the test.
    ::kill(-pid_, SIGKILL);
    pid_ = -1;
  }

  std::string output() const { return read_text(out_); }
  std::string log(const std::string& service) const {
    return read_text(log_dir_ / (service + ".log"));
  }
  /// What a failed run needs to be diagnosed where its logs are gone (a CI checkout): whether
  /// the graph is still up, launch.sh's output, and each service's last warnings and errors.
  std::string diagnostics(std::size_t lines_per_service = 12) {
    std::ostringstream o;
    o << "graph " << (running() ? "still running" : "no longer running") << "; launch.sh said:\n"
      << output();
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(log_dir_, ec)) {
      if (e.path().extension() != ".log") continue;
      std::istringstream in(read_text(e.path()));
      std::vector<std::string> kept;
      std::size_t total = 0;
      std::string last;
      for (std::string line; std::getline(in, line);) {
        ++total;
        last = line.substr(0, 300);
        if (line.find(" warning ") != std::string::npos || line.find(" error ") != std::string::npos ||
            line.find("launch: ") != std::string::npos) {
          kept.push_back(line.substr(0, 300));
        }
      }
      o << "--- " << e.path().filename().string() << " (" << total << " lines, " << kept.size()
        << " warnings/errors; the last " << std::min(kept.size(), lines_per_service) << "):\n";
      for (std::size_t i = kept.size() > lines_per_service ? kept.size() - lines_per_service : 0;
           i < kept.size(); ++i) {
        o << kept[i] << "\n";
      }
      o << "  its last line: " << last << "\n";
    }
    return o.str();
  }

  /// True while launch.sh runs; it stops the graph (and exits) when any service dies.
  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      ::kill(-pid_, SIGKILL);
      pid_ = -1;
      return false;
    }
    return true;
  }

 private:
  std::filesystem::path out_;
  std::filesystem::path log_dir_;
  pid_t pid_ = -1;
};

/// Runs a shell command, returns its exit status and stdout+stderr.
inline int run_command(const std::string& cmd, std::string* output) {
  std::string full = cmd + " 2>&1";
  std::FILE* p = ::popen(full.c_str(), "r");
  if (p == nullptr) return -1;
  char buf[4096];
  std::string out;
  while (std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
  const int rc = ::pclose(p);
  if (output != nullptr) *output = out;
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace iwm::testing
