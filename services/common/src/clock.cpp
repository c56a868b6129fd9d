#include "iwm/common/clock.hpp"

#include <algorithm>

namespace iwm::common {

TimeNs WallClock::now() const {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

const char* to_string(ClockOffer o) {
  switch (o) {
    case ClockOffer::Accepted:
      return "accepted";
    case ClockOffer::Pending:
      return "pending";
    case ClockOffer::Invalid:
      return "invalid";
    case ClockOffer::Backward:
      return "backward";
    default:
      return "jump";
  }
}

void SimClockFollower::update(TimeNs sim_now, double speedup, bool paused) {
  std::lock_guard<std::mutex> lock(mutex_);
  update_locked(sim_now, speedup, paused);
  last_returned_ = sim_now;  // authoritative: may set time back
}

ClockOffer SimClockFollower::check_locked(TimeNs from,
                                          std::chrono::steady_clock::time_point from_wall,
                                          double from_speedup, TimeNs sim_now,
                                          double speedup) const {
  if (sim_now < from) return ClockOffer::Backward;
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - from_wall).count();
  const double explained_s = wall_s * std::max(from_speedup, speedup) + limits_.max_jump_s;
  if (to_seconds(sim_now - from) > explained_s) return ClockOffer::Jump;
  return ClockOffer::Accepted;
}

ClockOffer SimClockFollower::offer(TimeNs sim_now, double speedup, bool paused,
                                   const std::string& source) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (sim_now < 0 || !std::isfinite(speedup) || !(speedup > 0.0) ||
      speedup > limits_.max_speedup) {
    return ClockOffer::Invalid;
  }
  if (has_time_.load()) {
    const ClockOffer c = check_locked(sim_at_update_, wall_at_update_, speedup_, sim_now, speedup);
    if (c != ClockOffer::Accepted) return c;
  } else {
    // No time yet: a first sample is only a candidate; the next one of the same source must
    // agree with it (a lone forged sample, or two sources disagreeing, never set the time).
    const bool agrees = candidate_.valid && candidate_.source == source &&
                        check_locked(candidate_.sim, candidate_.wall, candidate_.speedup, sim_now,
                                     speedup) == ClockOffer::Accepted;
    if (!agrees) {
      candidate_ = {sim_now, speedup, std::chrono::steady_clock::now(), source, true};
      return ClockOffer::Pending;
    }
  }
  update_locked(sim_now, speedup, paused);
  return ClockOffer::Accepted;
}

void SimClockFollower::update_locked(TimeNs sim_now, double speedup, bool paused) {
  sim_at_update_ = sim_now;
  wall_at_update_ = std::chrono::steady_clock::now();
  speedup_ = speedup;
  paused_ = paused;
  has_time_.store(true);
}

TimeNs SimClockFollower::extrapolate_locked() const {
  if (paused_) return sim_at_update_;
  const auto wall = std::chrono::steady_clock::now() - wall_at_update_;
  const double wall_ns = static_cast<double>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(wall).count());
  return sim_at_update_ + static_cast<TimeNs>(wall_ns * speedup_);
}

TimeNs SimClockFollower::now() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!has_time_.load()) return 0;
  // Monotonic: a sample a little behind the extrapolation holds time still, never back.
  last_returned_ = std::max(last_returned_, extrapolate_locked());
  return last_returned_;
}

double SimClockFollower::speedup() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return paused_ ? 0.0 : speedup_;
}

}  // namespace iwm::common
