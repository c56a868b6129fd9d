#include "iwm/probe/serial.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "iwm/common/log.hpp"

namespace iwm::probe {

namespace {
using Clock = std::chrono::steady_clock;

Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

/// A decimal integer that is the whole field (an optional '-' when `negative_ok`).
bool parse_int(std::string_view f, bool negative_ok, long& out) {
  if (f.empty() || f.size() > 9) return false;
  if (f.front() == '-' && !negative_ok) return false;
  if (f.front() == '+') return false;
  const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), out);
  return ec == std::errc() && ptr == f.data() + f.size();
}
}  // namespace

std::uint8_t crc8_smbus(std::string_view data) {
  std::uint8_t crc = 0;
  for (const char ch : data) {
    crc ^= static_cast<std::uint8_t>(ch);
    for (int i = 0; i < 8; ++i) {
      crc = static_cast<std::uint8_t>((crc & 0x80) ? (crc << 1) ^ 0x07 : crc << 1);
    }
  }
  return crc;
}

SerialLine parse_serial_line(std::string_view line, int full_scale, SerialSample& out,
                             std::string& why) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.empty()) return SerialLine::kEmpty;
  if (line.front() == '#') return SerialLine::kComment;
  if (line.front() != '$') {
    why = "does not start with '$' or '#'";
    return SerialLine::kMalformed;
  }
  const std::size_t star = line.rfind('*');
  if (star == std::string_view::npos || star + 3 != line.size()) {
    why = "no '*' and two checksum digits at the end";
    return SerialLine::kMalformed;
  }
  const int hi = hex_digit(line[star + 1]), lo = hex_digit(line[star + 2]);
  if (hi < 0 || lo < 0) {
    why = "checksum is not two hex digits";
    return SerialLine::kMalformed;
  }
  const std::string_view body = line.substr(1, star - 1);
  const std::uint8_t crc = crc8_smbus(body);
  if (crc != static_cast<std::uint8_t>(hi * 16 + lo)) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "checksum %02X, the line's content gives %02X", hi * 16 + lo,
                  crc);
    why = buf;
    return SerialLine::kBadChecksum;
  }
  // body: P,<seq>,<raw>,<temp>
  std::string_view fields[4];
  std::size_t n = 0, start = 0;
  for (std::size_t i = 0; i <= body.size(); ++i) {
    if (i == body.size() || body[i] == ',') {
      if (n == 4) {
        why = "more than 4 fields";
        return SerialLine::kMalformed;
      }
      fields[n++] = body.substr(start, i - start);
      start = i + 1;
    }
  }
  if (n != 4 || fields[0] != "P") {
    why = "expected 'P,<seq>,<raw>,<temp>'";
    return SerialLine::kMalformed;
  }
  long seq = 0, raw = 0, temp = 0;
  if (!parse_int(fields[1], false, seq) || seq > 65535) {
    why = "seq is not an integer 0..65535";
    return SerialLine::kMalformed;
  }
  if (!parse_int(fields[2], false, raw) || raw > full_scale) {
    why = "raw is not an integer 0.." + std::to_string(full_scale);
    return SerialLine::kMalformed;
  }
  out.seq = static_cast<std::uint32_t>(seq);
  out.raw = static_cast<int>(raw);
  out.temperature_c.reset();
  if (!fields[3].empty()) {
    if (!parse_int(fields[3], true, temp)) {
      why = "temperature is not an integer (centi-degC) or empty";
      return SerialLine::kMalformed;
    }
    out.temperature_c = static_cast<double>(temp) / 100.0;
  }
  return SerialLine::kSample;
}

std::string format_serial_line(const SerialSample& s) {
  std::string body = "P," + std::to_string(s.seq) + "," + std::to_string(s.raw) + ",";
  if (s.temperature_c) body += std::to_string(std::lround(*s.temperature_c * 100.0));
  char crc[4];
  std::snprintf(crc, sizeof crc, "%02X", crc8_smbus(body));
  return "$" + body + "*" + crc;
}

// ---------------------------------------------------------------- framer

void LineFramer::feed(const char* data, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const char c = data[i];
    if (c == '\n') {
      if (!discarding_) {
        ready_ += partial_;
        ready_ += '\n';
      }
      partial_.clear();
      discarding_ = false;
      continue;
    }
    if (discarding_) continue;
    if (partial_.size() >= max_) {
      ++overlong_;
      partial_.clear();
      discarding_ = true;
      continue;
    }
    partial_ += c;
  }
}

std::optional<std::string> LineFramer::next() {
  if (ready_pos_ >= ready_.size()) {
    ready_.clear();
    ready_pos_ = 0;
    return std::nullopt;
  }
  const std::size_t end = ready_.find('\n', ready_pos_);
  std::string line = ready_.substr(ready_pos_, end - ready_pos_);
  ready_pos_ = end + 1;
  return line;
}

void LineFramer::drop_partial() {
  if (partial_.empty()) return;
  partial_.clear();
  discarding_ = true;
}

void LineFramer::resync() {
  clear();
  discarding_ = true;
}

void LineFramer::clear() {
  partial_.clear();
  ready_.clear();
  ready_pos_ = 0;
  discarding_ = false;
}

// ---------------------------------------------------------------- backend

unsigned serial_speed_constant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    default:
      throw std::invalid_argument("baud " + std::to_string(baud) +
                                  " is not one of 9600, 19200, 38400, 57600, 115200, 230400, "
                                  "460800, 921600");
  }
}

SerialProbeBackend::SerialProbeBackend(SerialProbeParams params)
    : params_(std::move(params)), framer_(params_.max_line_bytes) {
  serial_speed_constant(params_.baud);  // throws on an unsupported rate
  if (!(params_.sample_timeout_s > 0.0) || !(params_.connect_timeout_s > 0.0)) {
    throw std::invalid_argument("serial timeouts must be positive");
  }
  backoff_s_ = params_.reconnect_backoff_s;
}

SerialProbeBackend::~SerialProbeBackend() {
  if (fd_ >= 0) ::close(fd_);
}

SerialStats SerialProbeBackend::stats() const {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  return published_;
}

void SerialProbeBackend::publish_stats() {
  std::lock_guard<std::mutex> lock(stats_mutex_);
  published_ = stats_;
  published_.overlong = framer_.overlong();
  published_.connected = fd_ >= 0;
}

bool SerialProbeBackend::open_port(std::string& why) {
  const int fd = ::open(params_.device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    why = "cannot open " + params_.device + ": " + std::strerror(errno);
    return false;
  }
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    why = params_.device + " is not a serial port: " + std::strerror(errno);
    ::close(fd);
    return false;
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS);
  // VMIN 1 with O_NONBLOCK: an empty port reads EAGAIN, so a read of 0 bytes is the hang-up
  // of an unplugged device (VMIN 0 would read 0 bytes for "nothing yet" as well).
  tio.c_cc[VMIN] = 1;
  tio.c_cc[VTIME] = 0;
  const auto speed = static_cast<speed_t>(serial_speed_constant(params_.baud));
  if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0 ||
      ::tcsetattr(fd, TCSANOW, &tio) != 0) {
    why = "cannot configure " + params_.device + ": " + std::strerror(errno);
    ::close(fd);
    return false;
  }
  fd_ = fd;
  ++stats_.connects;
  backoff_s_ = params_.reconnect_backoff_s;
  framer_.resync();  // the first bytes may be the tail of a line
  IWM_LOG_INFO("probe_serial_connected", "device={} baud={} connects={}", params_.device,
               params_.baud, stats_.connects);
  return true;
}

void SerialProbeBackend::close_port(const std::string& why) {
  if (fd_ < 0) return;
  ::close(fd_);
  fd_ = -1;
  ++stats_.disconnects;
  framer_.clear();
  have_seq_ = false;
  next_attempt_ = Clock::now() + seconds(backoff_s_);  // a flapping port is not reopened at once
  backoff_s_ = std::min(backoff_s_ * 2.0, params_.reconnect_backoff_max_s);
  IWM_LOG_WARN("probe_serial_disconnected", "device={} reason=\"{}\"", params_.device, why);
}

SerialProbeBackend::Next SerialProbeBackend::next_sample(Clock::time_point deadline,
                                                         SerialSample& s) {
  std::string why;
  for (;;) {
    while (auto line = framer_.next()) {
      switch (parse_serial_line(*line, params_.full_scale, s, why)) {
        case SerialLine::kSample:
          return Next::kSample;
        case SerialLine::kComment:
          ++stats_.comments;
          IWM_LOG_DEBUG("probe_serial_comment", "line=\"{}\"", *line);
          break;
        case SerialLine::kEmpty:
          break;
        case SerialLine::kBadChecksum:
          ++stats_.bad_checksum;
          IWM_LOG_DEBUG("probe_serial_bad_line", "kind=checksum why=\"{}\"", why);
          break;
        case SerialLine::kMalformed:
          ++stats_.malformed;
          IWM_LOG_DEBUG("probe_serial_bad_line", "kind=malformed why=\"{}\"", why);
          break;
      }
    }
    const auto now = Clock::now();
    if (now >= deadline) return Next::kTimeout;
    const auto wait_ms = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now);
    pollfd p{fd_, POLLIN, 0};
    const int rc = ::poll(&p, 1, static_cast<int>(std::max<long long>(1, wait_ms.count())));
    if (rc < 0) {
      if (errno == EINTR) continue;
      close_port(std::string("poll: ") + std::strerror(errno));
      return Next::kDisconnected;
    }
    if (rc == 0) continue;
    char buf[512];
    const ssize_t n = ::read(fd_, buf, sizeof buf);
    if (n > 0) {
      framer_.feed(buf, static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
      if ((p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0) {
        close_port("hang-up");
        return Next::kDisconnected;
      }
      continue;
    }
    // 0 bytes after POLLIN (end of file) or EIO: the device is gone (unplugged, the pty's other
    // side closed).
    close_port(n == 0 ? std::string("end of file") : std::string(std::strerror(errno)));
    return Next::kDisconnected;
  }
}

bool SerialProbeBackend::connect_and_sync(Clock::time_point deadline, std::string& why) {
  for (;;) {
    if (fd_ < 0) {
      const auto now = Clock::now();
      if (now < next_attempt_) {
        std::this_thread::sleep_for(std::min(next_attempt_, deadline) - now);
        if (Clock::now() >= deadline) {
          if (why.empty()) why = params_.device + " not reopened yet (waiting after a failure)";
          return false;
        }
      }
      if (!open_port(why)) {
        next_attempt_ = Clock::now() + seconds(backoff_s_);
        backoff_s_ = std::min(backoff_s_ * 2.0, params_.reconnect_backoff_max_s);
        if (next_attempt_ >= deadline) return false;
        continue;
      }
    }
    // What the port buffered belongs to no reading (the pads were elsewhere): drop it, and the
    // rest of a line that started before now.
    char buf[512];
    ssize_t n;
    while ((n = ::read(fd_, buf, sizeof buf)) > 0) framer_.feed(buf, static_cast<std::size_t>(n));
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) {
      close_port(n == 0 ? std::string("end of file") : std::string(std::strerror(errno)));
      why = params_.device + " disconnected";
      continue;
    }
    SerialSample stale;
    std::string unused;
    while (auto line = framer_.next()) {
      if (parse_serial_line(*line, params_.full_scale, stale, unused) == SerialLine::kSample) {
        ++stats_.dropped_stale;
      }
    }
    framer_.drop_partial();
    SerialSample s;
    switch (next_sample(deadline, s)) {
      case Next::kSample:
        pending_ = s;
        return true;
      case Next::kTimeout:
        why = "no valid line from " + params_.device +
              " within the connect timeout (device silent, wrong baud rate or garbled: " +
              std::to_string(stats_.bad_checksum) + " bad checksums, " +
              std::to_string(stats_.malformed) + " malformed lines so far)";
        return false;
      case Next::kDisconnected:
        why = params_.device + " disconnected";
        if (Clock::now() >= deadline) return false;
        continue;
    }
  }
}

bool SerialProbeBackend::begin(const ProbeContext&, std::string& reason) {
  pending_.reset();
  temperature_c_.reset();
  have_seq_ = false;
  last_error_.clear();
  std::string why;
  const bool ok = connect_and_sync(Clock::now() + seconds(params_.connect_timeout_s), why);
  publish_stats();
  if (!ok) {
    last_error_ = why;
    reason = "serial probe: " + why;
    return false;
  }
  temperature_c_ = pending_->temperature_c;
  return true;
}

bool SerialProbeBackend::ready(std::string& reason) {
  if (!begin(ProbeContext{}, reason)) return false;
  pending_.reset();
  return true;
}

int SerialProbeBackend::sample_raw() {
  const int raw = next_raw();
  publish_stats();
  return raw;
}

int SerialProbeBackend::next_raw() {
  SerialSample s;
  if (pending_) {
    s = *pending_;
    pending_.reset();
  } else {
    if (fd_ < 0) {
      last_error_ = params_.device + " is not connected";
      return -1;
    }
    switch (next_sample(Clock::now() + seconds(params_.sample_timeout_s), s)) {
      case Next::kSample:
        break;
      case Next::kTimeout: {
        ++stats_.stalls;
        char buf[96];
        std::snprintf(buf, sizeof buf, "no valid line for %.2f s (stalled)",
                      params_.sample_timeout_s);
        last_error_ = buf;
        return -1;
      }
      case Next::kDisconnected:
        last_error_ = params_.device + " disconnected during the reading";
        return -1;
    }
  }
  if (have_seq_) {
    const std::uint32_t expected = (last_seq_ + 1) & 0xFFFFu;
    if (s.seq != expected) {
      ++stats_.seq_gaps;
      stats_.lost_samples += (s.seq - expected) & 0xFFFFu;
    }
  }
  have_seq_ = true;
  last_seq_ = s.seq;
  ++stats_.samples;
  return s.raw;
}

}  // namespace iwm::probe
