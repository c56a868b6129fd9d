#pragma once
// Time for services: either wall time or the simulated clock published by iwm_sim. The
// simulated clock is extrapolated between SimClock samples with the published speed-up.

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <string>

namespace iwm::common {

/// Nanoseconds since the epoch of the clock (Unix epoch for wall time, simulation epoch for
/// the simulated clock).
using TimeNs = std::int64_t;

inline double to_seconds(TimeNs t) { return static_cast<double>(t) * 1e-9; }
inline TimeNs from_seconds(double s) { return static_cast<TimeNs>(s * 1e9); }

class Clock {
 public:
  virtual ~Clock() = default;
  virtual TimeNs now() const = 0;
  /// Simulated seconds per wall second (1 for wall time).
  virtual double speedup() const = 0;
};

class WallClock final : public Clock {
 public:
  TimeNs now() const override;
  double speedup() const override { return 1.0; }
};

/// What a follower accepts of a SimClock sample (the rest is refused: logged and counted by
/// the caller).
struct SimClockLimits {
  double max_speedup = 100000.0;  ///< simulated seconds per wall second
  /// Simulated seconds a sample may run ahead of what the speed-up explains since the last
  /// accepted one (the sim publishes several per wall second).
  double max_jump_s = 3600.0;
};

enum class ClockOffer {
  Accepted,
  Pending,   ///< the first sample: kept until a second one of the same source agrees with it
  Invalid,   ///< time or speed-up not finite, negative time, speed-up <= 0 or > max_speedup
  Backward,  ///< earlier than the last accepted sample
  Jump,      ///< further ahead than the speed-up explains (+ max_jump_s)
};
const char* to_string(ClockOffer o);

/// Follows the SimClock topic. Until the first update, now() is 0 and has_time() is false.
/// now() never goes backward, also when a new sample is behind what was extrapolated.
class SimClockFollower final : public Clock {
 public:
  explicit SimClockFollower(SimClockLimits limits = {}) : limits_(limits) {}
  void set_limits(SimClockLimits limits) {
    std::lock_guard<std::mutex> lock(mutex_);
    limits_ = limits;
  }
  /// One SimClock sample, unchecked: simulated time `sim_now` at the moment of the call.
  void update(TimeNs sim_now, double speedup, bool paused);
  /// A sample from the network: checked against the limits and the last accepted sample;
  /// applied only when Accepted. The very first time is taken only when two samples of one
  /// `source` (the writer) agree, so a single forged sample cannot set it.
  ClockOffer offer(TimeNs sim_now, double speedup, bool paused, const std::string& source = "");
  bool has_time() const { return has_time_.load(); }
  TimeNs now() const override;
  double speedup() const override;

 private:
  void update_locked(TimeNs sim_now, double speedup, bool paused);
  /// `sim_now` is no earlier than `from` and no further ahead than the speed-up explains.
  ClockOffer check_locked(TimeNs from, std::chrono::steady_clock::time_point from_wall,
                          double from_speedup, TimeNs sim_now, double speedup) const;
  TimeNs extrapolate_locked() const;

  SimClockLimits limits_;
  struct Candidate {
    TimeNs sim = 0;
    double speedup = 1.0;
    std::chrono::steady_clock::time_point wall{};
    std::string source;
    bool valid = false;
  } candidate_;
  mutable std::mutex mutex_;
  mutable TimeNs last_returned_ = 0;
  std::atomic<bool> has_time_{false};
  TimeNs sim_at_update_ = 0;
  std::chrono::steady_clock::time_point wall_at_update_{};
  double speedup_ = 1.0;
  bool paused_ = false;
};

}  // namespace iwm::common
