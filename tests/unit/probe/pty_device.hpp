#pragma once
// A microcontroller on a pseudo-terminal, for the serial probe's tests (tests/unit/probe).

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace iwm::testing {

/// A microcontroller on a pseudo-terminal: `link` points at its /dev/pts/N like a udev
/// /dev/serial/by-id/ link; hang_up() is the cable pulled, plug_in() a new pty behind the link.
class PtyDevice {
 public:
  explicit PtyDevice(std::filesystem::path link) : link_(std::move(link)) { plug_in(); }
  ~PtyDevice() { hang_up(); }

  void plug_in() {
    master_ = ::posix_openpt(O_RDWR | O_NOCTTY);
    if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0) {
      throw std::runtime_error("posix_openpt failed");
    }
    const std::string slave = ::ptsname(master_);
    // Raw from the start (the line discipline would echo what the master writes back to it
    // before the backend opens the port); the fd is kept so the settings stay.
    slave_ = ::open(slave.c_str(), O_RDWR | O_NOCTTY);
    termios tio{};
    ::tcgetattr(slave_, &tio);
    ::cfmakeraw(&tio);
    ::tcsetattr(slave_, TCSANOW, &tio);
    std::filesystem::remove(link_);
    std::filesystem::create_symlink(slave, link_);
  }
  void hang_up() {
    if (master_ >= 0) ::close(master_);
    if (slave_ >= 0) ::close(slave_);
    master_ = slave_ = -1;
  }
  void send(const std::string& bytes) {
    std::size_t off = 0;
    while (master_ >= 0 && off < bytes.size()) {
      const ssize_t n = ::write(master_, bytes.data() + off, bytes.size() - off);
      if (n <= 0) break;
      off += static_cast<std::size_t>(n);
    }
  }

 private:
  std::filesystem::path link_;
  int master_ = -1, slave_ = -1;
};

}  // namespace iwm::testing
