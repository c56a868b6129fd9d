#include "iwm/common/clock.hpp"

namespace iwm::common {

TimeNs WallClock::now() const {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void SimClockFollower::update(TimeNs sim_now, double speedup, bool paused) {
  std::lock_guard<std::mutex> lock(mutex_);
  sim_at_update_ = sim_now;
  wall_at_update_ = std::chrono::steady_clock::now();
  speedup_ = speedup;
  paused_ = paused;
  has_time_.store(true);
}

TimeNs SimClockFollower::now() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!has_time_.load()) return 0;
  if (paused_) return sim_at_update_;
  const auto wall = std::chrono::steady_clock::now() - wall_at_update_;
  const double wall_ns = static_cast<double>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(wall).count());
  return sim_at_update_ + static_cast<TimeNs>(wall_ns * speedup_);
}

double SimClockFollower::speedup() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return paused_ ? 0.0 : speedup_;
}

}  // namespace iwm::common
