// The serial probe backend against a pseudo-terminal peer that plays a recorded stream
// (data/serial_session.txt) with garbage, partial and overlong lines, bad checksums, a stall
// and a disconnect; and its line protocol on its own.
#include "iwm/probe/serial.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <termios.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "iwm/common/config.hpp"
#include "pty_device.hpp"

namespace iwm::probe {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

// ---------------------------------------------------------------- the protocol

TEST(SerialProtocol, Crc8CheckValue) {
  EXPECT_EQ(crc8_smbus("123456789"), 0xF4);
  EXPECT_EQ(crc8_smbus(""), 0x00);
}

TEST(SerialProtocol, FormatsAndParsesASample) {
  SerialSample s;
  s.seq = 65535;
  s.raw = 4095;
  s.temperature_c = -3.25;
  const std::string line = format_serial_line(s);
  EXPECT_EQ(line.rfind("$P,65535,4095,-325*", 0), 0u) << line;
  SerialSample back;
  std::string why;
  ASSERT_EQ(parse_serial_line(line + "\r", 4095, back, why), SerialLine::kSample) << why;
  EXPECT_EQ(back.seq, 65535u);
  EXPECT_EQ(back.raw, 4095);
  ASSERT_TRUE(back.temperature_c.has_value());
  EXPECT_DOUBLE_EQ(*back.temperature_c, -3.25);
  // Without a thermistor the field is empty; lower-case hex is accepted.
  s.temperature_c.reset();
  std::string bare = format_serial_line(s);
  for (std::size_t i = bare.size() - 2; i < bare.size(); ++i) {
    bare[i] = static_cast<char>(std::tolower(static_cast<unsigned char>(bare[i])));
  }
  ASSERT_EQ(parse_serial_line(bare, 4095, back, why), SerialLine::kSample) << bare << " " << why;
  EXPECT_FALSE(back.temperature_c.has_value());
}

TEST(SerialProtocol, RejectsEveryBrokenLineWithItsReason) {
  SerialSample s;
  std::string why;
  const auto kind = [&](const std::string& l, int fs = 4095) {
    why.clear();
    return parse_serial_line(l, fs, s, why);
  };
  EXPECT_EQ(kind(""), SerialLine::kEmpty);
  EXPECT_EQ(kind("\r"), SerialLine::kEmpty);
  EXPECT_EQ(kind("# iwm-probe firmware 1.0"), SerialLine::kComment);
  EXPECT_EQ(kind("P,1,2,3*00"), SerialLine::kMalformed);
  EXPECT_EQ(kind("$P,1,2,3"), SerialLine::kMalformed);
  EXPECT_EQ(kind("$P,1,2,3*G0"), SerialLine::kMalformed);
  EXPECT_NE(why.find("hex"), std::string::npos) << why;
  const std::string good = format_serial_line({7, 2048, 21.5});
  std::string flipped = good;
  flipped[5] = flipped[5] == '0' ? '1' : '0';  // one digit of raw
  EXPECT_EQ(kind(flipped), SerialLine::kBadChecksum);
  EXPECT_NE(why.find("checksum"), std::string::npos) << why;
  // Valid checksums over invalid content.
  const auto signed_line = [](const std::string& body) {
    char crc[4];
    std::snprintf(crc, sizeof crc, "%02X", crc8_smbus(body));
    return "$" + body + "*" + crc;
  };
  EXPECT_EQ(kind(signed_line("P,1,4096,2000")), SerialLine::kMalformed);  // above full scale
  EXPECT_NE(why.find("raw"), std::string::npos) << why;
  EXPECT_EQ(kind(signed_line("P,1,1024,2000"), 1023), SerialLine::kMalformed);
  EXPECT_EQ(kind(signed_line("P,65536,1,2000")), SerialLine::kMalformed);
  EXPECT_EQ(kind(signed_line("P,-1,1,2000")), SerialLine::kMalformed);
  EXPECT_EQ(kind(signed_line("P,1,-1,2000")), SerialLine::kMalformed);
  EXPECT_EQ(kind(signed_line("P,1,1,20.5")), SerialLine::kMalformed);
  EXPECT_EQ(kind(signed_line("P,1,1,2000,9")), SerialLine::kMalformed);
  EXPECT_EQ(kind(signed_line("P,1,1")), SerialLine::kMalformed);
  EXPECT_EQ(kind(signed_line("Q,1,1,2000")), SerialLine::kMalformed);
  EXPECT_EQ(kind(signed_line("P, 1,1,2000")), SerialLine::kMalformed);
  EXPECT_EQ(kind(signed_line("P,1,1,2000")), SerialLine::kSample);
}

TEST(SerialProtocol, FramerSplitsResyncsAndDropsOverlongLines) {
  LineFramer f(16);
  f.feed("ab", 2);
  EXPECT_FALSE(f.next().has_value());
  f.feed("c\nde\nxyz", 8);
  EXPECT_EQ(f.next().value(), "abc");
  EXPECT_EQ(f.next().value(), "de");
  EXPECT_FALSE(f.next().has_value());
  f.drop_partial();  // "xyz" started before: its rest is dropped too
  f.feed("w\nok\n", 5);
  EXPECT_EQ(f.next().value(), "ok");
  const std::string longer(40, 'x');
  f.feed(longer.data(), longer.size());
  f.feed("\nafter\n", 7);
  EXPECT_EQ(f.next().value(), "after");
  EXPECT_EQ(f.overlong(), 1u);
  f.resync();
  f.feed("tail\nnext\n", 10);
  EXPECT_EQ(f.next().value(), "next");
}

TEST(SerialProtocol, ConfigKeysAndBadBaudNamed) {
  const ProbeConfig c = probe_config_from(probe_schema().load_string(
      "probe:\n  backend: serial\n  adc:\n    bits: 10\n  serial:\n    device: /dev/ttyUSB3\n"
      "    baud: 57600\n    sample_timeout_s: 0.25\n"));
  EXPECT_EQ(c.backend, "serial");
  EXPECT_EQ(c.serial.device, "/dev/ttyUSB3");
  EXPECT_EQ(c.serial.baud, 57600);
  EXPECT_DOUBLE_EQ(c.serial.sample_timeout_s, 0.25);
  EXPECT_EQ(c.serial.full_scale, 1023);
  EXPECT_STREQ(make_probe_backend(c)->name(), "serial");
  try {
    probe_config_from(probe_schema().load_string("probe:\n  serial:\n    baud: 12345\n"));
    FAIL() << "expected ConfigError";
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("serial.baud"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------- the pty peer

using iwm::testing::PtyDevice;

/// Plays data/serial_session.txt on a PtyDevice: lines are sent with "\r\n" at `@rate` lines per
/// second; `@garbage HEX`, `@partial TEXT` (no newline), `@stall S`, `@disconnect`,
/// `@reconnect`; `@await NAME` blocks until the test release()s it, `@mark NAME` tells the test.
/// Every valid sample line it sends is logged with whether it went out intact (a line glued to
/// garbage or to a partial line before it is not).
class Player {
 public:
  Player(const std::string& file, PtyDevice& dev) : dev_(dev) {
    std::ifstream in(file);
    if (!in) throw std::runtime_error("cannot read " + file);
    for (std::string l; std::getline(in, l);) lines_.push_back(l);
    thread_ = std::thread([this] { run(); });
  }
  ~Player() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  void release(const std::string& name) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      released_.insert(name);
    }
    cv_.notify_all();
  }
  bool wait_mark(const std::string& name, std::chrono::seconds timeout = 20s) {
    std::unique_lock<std::mutex> lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] { return marks_.count(name) > 0; });
  }
  /// (seq, intact) of every valid sample line sent so far, in order.
  std::vector<std::pair<std::uint32_t, bool>> sent() {
    std::lock_guard<std::mutex> lock(mutex_);
    return sent_;
  }

 private:
  void run() {
    double period_s = 0.005;
    bool glued = false;  // the next bytes continue a line already started
    for (const std::string& l : lines_) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (quit_) return;
      }
      if (l.rfind("@#", 0) == 0) continue;
      if (l.rfind("@rate ", 0) == 0) {
        period_s = 1.0 / std::stod(l.substr(6));
      } else if (l.rfind("@await ", 0) == 0) {
        std::unique_lock<std::mutex> lock(mutex_);
        cv_.wait(lock, [&] { return quit_ || released_.count(l.substr(7)) > 0; });
      } else if (l.rfind("@mark ", 0) == 0) {
        {
          std::lock_guard<std::mutex> lock(mutex_);
          marks_.insert(l.substr(6));
        }
        cv_.notify_all();
      } else if (l.rfind("@stall ", 0) == 0) {
        std::unique_lock<std::mutex> lock(mutex_);
        cv_.wait_for(lock, std::chrono::duration<double>(std::stod(l.substr(7))),
                     [&] { return quit_; });
      } else if (l == "@disconnect") {
        dev_.hang_up();
        glued = false;
      } else if (l == "@reconnect") {
        dev_.plug_in();
      } else if (l.rfind("@garbage ", 0) == 0) {
        std::string bytes;
        const std::string hex = l.substr(9);
        for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
          bytes += static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16));
        }
        dev_.send(bytes);
        glued = true;
      } else if (l.rfind("@partial ", 0) == 0) {
        dev_.send(l.substr(9));
        glued = true;
      } else {
        SerialSample s;
        std::string why;
        if (parse_serial_line(l, 4095, s, why) == SerialLine::kSample) {
          std::lock_guard<std::mutex> lock(mutex_);
          sent_.emplace_back(s.seq, !glued);
        }
        dev_.send(l + "\r\n");
        glued = false;
        std::this_thread::sleep_for(std::chrono::duration<double>(period_s));
      }
    }
  }

  PtyDevice& dev_;
  std::vector<std::string> lines_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::set<std::string> released_, marks_;
  std::vector<std::pair<std::uint32_t, bool>> sent_;
  bool quit_ = false;
  std::thread thread_;
};

int raw_of(std::uint32_t seq) { return 1800 + static_cast<int>((seq * 37) % 200); }

struct TempDir {
  fs::path path;
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "iwm-serial-XXXXXX").string();
    path = ::mkdtemp(tmpl.data());
  }
  ~TempDir() { fs::remove_all(path); }
};

SerialProbeParams test_params(const fs::path& link) {
  SerialProbeParams p;
  p.device = link.string();
  p.sample_timeout_s = 0.2;
  p.connect_timeout_s = 2.0;
  p.reconnect_backoff_s = 0.05;
  p.reconnect_backoff_max_s = 0.1;
  return p;
}

/// Takes `n` conversions straight from the backend; the seq of each in `seqs`.
bool take(SerialProbeBackend& b, int n, std::vector<std::uint32_t>& seqs, std::vector<int>& raws,
          std::string& why) {
  if (!b.begin(ProbeContext{}, why)) return false;
  for (int i = 0; i < n; ++i) {
    const int raw = b.sample_raw();
    if (raw < 0) {
      why = b.last_error();
      return false;
    }
    seqs.push_back(b.last_seq());
    raws.push_back(raw);
  }
  return true;
}

/// The samples a reading took are exactly the intact lines the device sent from the first one
/// on: in order, none skipped, none invented; each skipped seq is a line the link damaged.
void expect_exactly_the_intact_lines(const std::vector<std::uint32_t>& seqs,
                                     const std::vector<int>& raws,
                                     const std::vector<std::pair<std::uint32_t, bool>>& sent,
                                     std::uint64_t& damaged_inside) {
  ASSERT_FALSE(seqs.empty());
  for (std::size_t i = 0; i < seqs.size(); ++i) {
    EXPECT_EQ(raws[i], raw_of(seqs[i])) << "sample " << i << " (seq " << seqs[i] << ")";
    EXPECT_LT(raws[i], 4000) << "a corrupted line became a sample";
  }
  std::size_t k = 0;
  while (k < sent.size() && sent[k].first != seqs.front()) ++k;
  ASSERT_LT(k, sent.size()) << "first sample seq " << seqs.front() << " was never sent";
  damaged_inside = 0;
  for (std::size_t i = 0; i < seqs.size(); ++i, ++k) {
    while (k < sent.size() && !sent[k].second) {
      ++damaged_inside;
      ++k;
    }
    ASSERT_LT(k, sent.size());
    EXPECT_EQ(seqs[i], sent[k].first) << "sample " << i << ": an intact line was lost";
  }
}

class SerialBackendTest : public ::testing::Test {
 protected:
  TempDir dir;
  fs::path link = dir.path / "ttyIWMPROBE";
};

TEST_F(SerialBackendTest, RecordedSessionGarbageStallDisconnectReconnect) {
  PtyDevice dev(link);
  Player player(IWM_SERIAL_SESSION, dev);
  SerialProbeBackend b(test_params(link));
  std::string why;

  // 1. A stream with garbage, a bad checksum, a partial line, an overlong line, a flipped
  // digit, a stranger's text and a valid-checksum line with a bad field: only intact lines.
  std::vector<std::uint32_t> seqs;
  std::vector<int> raws;
  auto clean = std::async(std::launch::async, [&] { return take(b, 45, seqs, raws, why); });
  std::this_thread::sleep_for(100ms);  // begin() waits for the stream
  player.release("clean");
  ASSERT_TRUE(clean.get()) << why;
  ASSERT_TRUE(player.wait_mark("clean_done"));
  std::uint64_t damaged = 0;
  expect_exactly_the_intact_lines(seqs, raws, player.sent(), damaged);
  SerialStats st = b.stats();
  EXPECT_EQ(st.seq_gaps, damaged);
  EXPECT_EQ(st.lost_samples, damaged);
  EXPECT_EQ(st.samples, 45u);
  EXPECT_EQ(st.connects, 1u);
  if (seqs.front() == 0) {  // the reading began before the stream (the usual case)
    EXPECT_EQ(damaged, 2u);  // the lines glued to the line noise and to the partial line
    EXPECT_EQ(st.overlong, 1u);
    EXPECT_GE(st.bad_checksum, 3u);  // bad CRC, flipped digit, partial + next line
    EXPECT_GE(st.malformed, 3u);     // noise + line, bootloader text, bad field
  }

  // 2. A stall mid-reading: the reading fails with the reason, nothing fills the gap.
  const ProbeConfig cfg = probe_config_from(probe_schema().defaults());
  ProbeReader reader(b, fit_calibrations(cfg), cfg.reader);
  const std::uint64_t before = b.stats().samples;
  auto stalled = std::async(std::launch::async,
                            [&] { return reader.read("c1", Texture::Medium, 0.005, 0.6); });
  std::this_thread::sleep_for(100ms);
  player.release("stall");
  const ProbeReading r1 = stalled.get();
  EXPECT_EQ(r1.quality, ProbeQuality::Rejected);
  EXPECT_TRUE(r1.reason.find("stalled") != std::string::npos ||
              r1.reason.find("no valid line") != std::string::npos)
      << r1.reason;
  EXPECT_LE(b.stats().samples - before, 3u);  // only the 3 lines the device sent
  EXPECT_EQ(r1.samples, 0u);
  ASSERT_TRUE(player.wait_mark("stall_done"));

  // 3. Unplugged mid-reading: fails, says so.
  auto unplugged = std::async(std::launch::async,
                              [&] { return reader.read("c1", Texture::Medium, 0.005, 0.6); });
  std::this_thread::sleep_for(100ms);
  player.release("disconnect");
  const ProbeReading r2 = unplugged.get();
  EXPECT_EQ(r2.quality, ProbeQuality::Rejected);
  EXPECT_NE(r2.reason.find("disconnected"), std::string::npos) << r2.reason;
  EXPECT_GE(b.stats().disconnects, 1u);

  // 4. Plugged in again (a new pty behind the same link): the next reading reopens the port.
  player.release("after");
  seqs.clear();
  raws.clear();
  ASSERT_TRUE(take(b, 20, seqs, raws, why)) << why;
  expect_exactly_the_intact_lines(seqs, raws, player.sent(), damaged);
  EXPECT_EQ(damaged, 0u);
  st = b.stats();
  EXPECT_EQ(st.connects, 2u);
  EXPECT_TRUE(st.connected);
  EXPECT_GE(st.dropped_stale, 1u);  // the rest of phase 1 was not used by phase 2
  const ProbeReading r3 = reader.read("c1", Texture::Medium, 0.005, 0.2);
  EXPECT_EQ(r3.quality, ProbeQuality::Ok) << r3.reason;
  EXPECT_EQ(r3.samples, 10u);
  EXPECT_TRUE(r3.temperature_measured);
  EXPECT_DOUBLE_EQ(r3.temperature_c, 21.5);
  EXPECT_GE(r3.raw, 1800.0);
  EXPECT_LT(r3.raw, 2000.0);
}

TEST_F(SerialBackendTest, AbsentDeviceAndNonSerialFileRefusedWithTheReason) {
  SerialProbeParams p = test_params(link);
  p.connect_timeout_s = 0.3;
  SerialProbeBackend absent(p);
  std::string why;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(absent.ready(why));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 2s);
  EXPECT_NE(why.find("cannot open " + link.string()), std::string::npos) << why;
  EXPECT_NE(why.find("No such file"), std::string::npos) << why;
  EXPECT_EQ(absent.sample_raw(), -1);
  EXPECT_FALSE(absent.last_error().empty());

  const fs::path plain = dir.path / "not-a-tty";
  std::ofstream(plain) << "$P,1,2,3*00\n";
  p.device = plain.string();
  SerialProbeBackend file(p);
  why.clear();
  EXPECT_FALSE(file.ready(why));
  EXPECT_NE(why.find("not a serial port"), std::string::npos) << why;
}

TEST_F(SerialBackendTest, SilentDeviceIsNotReady) {
  PtyDevice dev(link);
  dev.send("# iwm-probe firmware 1.0\r\n");
  SerialProbeParams p = test_params(link);
  p.connect_timeout_s = 0.3;
  SerialProbeBackend b(p);
  std::string why;
  EXPECT_FALSE(b.ready(why));
  EXPECT_NE(why.find("no valid line"), std::string::npos) << why;
  EXPECT_THROW(SerialProbeBackend(SerialProbeParams{"/dev/null", 12345}), std::invalid_argument);
}

}  // namespace
}  // namespace iwm::probe
