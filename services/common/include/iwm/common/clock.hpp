#pragma once
// Time for services: either wall time or the simulated clock published by iwm_sim. The
// simulated clock is extrapolated between SimClock samples with the published speed-up.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>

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

/// Follows the SimClock topic. Until the first update, now() is 0 and has_time() is false.
class SimClockFollower final : public Clock {
 public:
  /// One SimClock sample: simulated time `sim_now` at the moment of the call.
  void update(TimeNs sim_now, double speedup, bool paused);
  bool has_time() const { return has_time_.load(); }
  TimeNs now() const override;
  double speedup() const override;

 private:
  mutable std::mutex mutex_;
  std::atomic<bool> has_time_{false};
  TimeNs sim_at_update_ = 0;
  std::chrono::steady_clock::time_point wall_at_update_{};
  double speedup_ = 1.0;
  bool paused_ = false;
};

}  // namespace iwm::common
