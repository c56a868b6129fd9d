#pragma once
// The probe on a microcontroller behind a serial port (USB CDC-ACM or a UART): the firmware
// converts the divider continuously and prints one checksummed line per conversion. The line
// protocol is in docs/probe-serial.md; this header holds its parser (pure) and the backend that
// reads a port (POSIX termios). No DDS.
//
// What the backend promises: a reading is made only of lines that passed their checksum and
// arrived after the reading began (what was buffered before is of another insertion and is
// dropped); a garbled, partial, overlong or out-of-range line is counted and never becomes a
// sample; a stall or a disconnect during a reading fails the reading with the reason (no
// sample is invented to fill it); a lost port is reopened by the next reading, with backoff.

#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>

#include "iwm/probe/probe.hpp"

namespace iwm::probe {

/// CRC-8/SMBUS (polynomial 0x07, initial value 0, no reflection, no final XOR) of `data`:
/// the check value of "123456789" is 0xF4.
std::uint8_t crc8_smbus(std::string_view data);

/// One conversion as the firmware reports it.
struct SerialSample {
  std::uint32_t seq = 0;              ///< 0..65535, +1 per conversion (wraps)
  int raw = 0;                        ///< ADC counts, 0..full scale
  std::optional<double> temperature_c;  ///< the thermistor, when the probe has one
};

enum class SerialLine { kSample, kComment, kEmpty, kBadChecksum, kMalformed };

/// Parses one line without its terminator ("\r" is tolerated at the end):
///   `$P,<seq>,<raw>,<temp centi-degC or empty>*<CRC-8 as two hex digits>` -> kSample
///   `# anything` (banner, firmware log)                                     -> kComment
/// `why` says what is wrong with a kBadChecksum / kMalformed line.
SerialLine parse_serial_line(std::string_view line, int full_scale, SerialSample& out,
                             std::string& why);
/// The line the firmware prints for `s` (without "\r\n"): the reference encoder, used by the
/// tests' device player and quoted in docs/probe-serial.md.
std::string format_serial_line(const SerialSample& s);

/// Splits a byte stream into lines; a line longer than `max_bytes` is dropped up to its end
/// (counted); after resync() the bytes up to the next newline are dropped (a line whose start
/// was discarded is partial).
class LineFramer {
 public:
  explicit LineFramer(std::size_t max_bytes = 96) : max_(max_bytes) {}
  /// Feeds bytes; complete lines are appended to an internal queue.
  void feed(const char* data, std::size_t n);
  /// Next complete line (without '\n'), if any.
  std::optional<std::string> next();
  /// Drops everything up to the next newline (the position in the stream is unknown).
  void resync();
  /// Drops the incomplete line fed so far, and its rest when it comes.
  void drop_partial();
  void clear();
  std::uint64_t overlong() const { return overlong_; }

 private:
  std::size_t max_;
  std::string partial_;
  std::string ready_;  // complete lines separated by '\n'
  std::size_t ready_pos_ = 0;
  bool discarding_ = false;
  std::uint64_t overlong_ = 0;
};


/// Throws std::invalid_argument naming the baud rate when termios has no constant for it.
unsigned serial_speed_constant(int baud);

struct SerialStats {
  std::uint64_t samples = 0;        ///< valid sample lines handed to readings
  std::uint64_t dropped_stale = 0;  ///< valid lines that were buffered before a reading began
  std::uint64_t bad_checksum = 0;
  std::uint64_t malformed = 0;  ///< includes partial lines after a resync
  std::uint64_t overlong = 0;
  std::uint64_t comments = 0;
  std::uint64_t seq_gaps = 0;      ///< discontinuities of seq inside a reading
  std::uint64_t lost_samples = 0;  ///< conversions the gaps skipped
  std::uint64_t stalls = 0;        ///< readings failed for lack of a valid line
  std::uint64_t disconnects = 0;
  std::uint64_t connects = 0;  ///< successful opens (the first one included)
  bool connected = false;
};

class SerialProbeBackend final : public ProbeBackend {
 public:
  explicit SerialProbeBackend(SerialProbeParams params);
  ~SerialProbeBackend() override;
  SerialProbeBackend(const SerialProbeBackend&) = delete;
  SerialProbeBackend& operator=(const SerialProbeBackend&) = delete;

  /// Opens the port (retrying within connect_timeout_s when it is closed), drops what was
  /// buffered, and waits for the first valid line of this reading (its thermistor value is
  /// soil_temperature_c()). False with the reason when the port cannot be opened, stays
  /// silent or disconnects.
  bool begin(const ProbeContext& ctx, std::string& reason) override;
  /// The next valid conversion of this reading; -1 on a stall or a disconnect (last_error()).
  int sample_raw() override;
  std::optional<double> soil_temperature_c() override { return temperature_c_; }
  std::string last_error() const override { return last_error_; }
  const char* name() const override { return "serial"; }

  /// Checks that the port opens and streams (service start). False with the reason.
  bool ready(std::string& reason) override;
  /// Counters as of the end of the last begin() / conversion; any thread may call it.
  SerialStats stats() const;
  /// seq of the last sample handed out (tests).
  std::uint32_t last_seq() const { return last_seq_; }

 private:
  enum class Next { kSample, kTimeout, kDisconnected };
  bool open_port(std::string& why);
  void close_port(const std::string& why);
  /// Reads until a valid sample line, the deadline or a disconnect.
  Next next_sample(std::chrono::steady_clock::time_point deadline, SerialSample& s);
  /// connect (with retries) and see one valid sample before `deadline`.
  bool connect_and_sync(std::chrono::steady_clock::time_point deadline, std::string& why);
  void publish_stats();
  int next_raw();

  SerialProbeParams params_;
  int fd_ = -1;
  LineFramer framer_;
  SerialStats stats_;
  std::optional<SerialSample> pending_;  // the first sample of the reading, seen by begin()
  std::optional<double> temperature_c_;
  std::uint32_t last_seq_ = 0;
  bool have_seq_ = false;
  std::string last_error_;
  std::chrono::steady_clock::time_point next_attempt_{};
  double backoff_s_ = 0.0;
  mutable std::mutex stats_mutex_;
  SerialStats published_;
};

}  // namespace iwm::probe
