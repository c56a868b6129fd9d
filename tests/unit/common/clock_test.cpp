// The simulated clock from the network: only plausible samples move it, and it never runs
// backward.
#include "iwm/common/clock.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <thread>

namespace iwm::common {
namespace {

constexpr TimeNs kDay = 86400LL * 1000000000LL;

/// A follower that has accepted `t` (two agreeing samples).
void start_at(SimClockFollower& c, TimeNs t, double speedup) {
  ASSERT_EQ(c.offer(t, speedup, false, "sim"), ClockOffer::Pending);
  ASSERT_EQ(c.offer(t, speedup, false, "sim"), ClockOffer::Accepted);
}

TEST(SimClockFollower, AcceptsAPlausibleSequence) {
  SimClockFollower c;
  EXPECT_FALSE(c.has_time());
  EXPECT_EQ(c.offer(kDay, 600.0, false), ClockOffer::Pending);
  EXPECT_FALSE(c.has_time());
  EXPECT_EQ(c.offer(kDay + from_seconds(1.0), 600.0, false), ClockOffer::Accepted);
  EXPECT_TRUE(c.has_time());
  EXPECT_GE(c.now(), kDay);
  EXPECT_EQ(c.offer(kDay + from_seconds(60.0), 600.0, false), ClockOffer::Accepted);
  EXPECT_GE(c.now(), kDay + from_seconds(60.0));
  EXPECT_EQ(c.offer(kDay + from_seconds(61.0), 600.0, true), ClockOffer::Accepted);
  EXPECT_DOUBLE_EQ(c.speedup(), 0.0);  // paused
}

TEST(SimClockFollower, RefusesBackwardJumpsAndKeepsTime) {
  SimClockFollower c;
  start_at(c, 10 * kDay, 600.0);
  const TimeNs before = c.now();
  EXPECT_EQ(c.offer(kDay, 600.0, false), ClockOffer::Backward);
  EXPECT_GE(c.now(), before);
  EXPECT_GE(c.now(), 10 * kDay);
}

TEST(SimClockFollower, RefusesForwardJumpsTheSpeedupDoesNotExplain) {
  SimClockLimits l;
  l.max_jump_s = 60.0;
  SimClockFollower c(l);
  start_at(c, kDay, 1.0);
  EXPECT_EQ(c.offer(kDay + from_seconds(30.0), 1.0, false), ClockOffer::Accepted);
  EXPECT_EQ(c.offer(kDay + 30 * kDay, 1.0, false), ClockOffer::Jump);
  EXPECT_LT(c.now(), 2 * kDay);
}

TEST(SimClockFollower, RefusesNonsenseSpeedupsAndTimes) {
  SimClockLimits l;
  l.max_speedup = 1000.0;
  SimClockFollower c(l);
  EXPECT_EQ(c.offer(kDay, std::nan(""), false), ClockOffer::Invalid);
  EXPECT_EQ(c.offer(kDay, std::numeric_limits<double>::infinity(), false), ClockOffer::Invalid);
  EXPECT_EQ(c.offer(kDay, 0.0, false), ClockOffer::Invalid);
  EXPECT_EQ(c.offer(kDay, -5.0, false), ClockOffer::Invalid);
  EXPECT_EQ(c.offer(kDay, 1e6, false), ClockOffer::Invalid);
  EXPECT_EQ(c.offer(-1, 10.0, false), ClockOffer::Invalid);
  EXPECT_FALSE(c.has_time());
}

TEST(SimClockFollower, NowIsMonotonicWhenASampleLagsTheExtrapolation) {
  SimClockFollower c;
  start_at(c, kDay, 100000.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const TimeNs ahead = c.now();  // extrapolated ~2000 s ahead
  ASSERT_GT(ahead, kDay + from_seconds(1000.0));
  // The sim was slower than extrapolated: its sample is behind our now(), but not behind its
  // own last sample, so it is accepted; time holds still instead of running back.
  EXPECT_EQ(c.offer(kDay + from_seconds(1.0), 1.0, false), ClockOffer::Accepted);
  EXPECT_GE(c.now(), ahead);
}

TEST(SimClockFollower, ALoneForgedFirstSampleNeverSetsTheTime) {
  SimClockFollower c;
  // A forged sample 30 days ahead arrives first, then the real clock: disagreeing sources.
  EXPECT_EQ(c.offer(31 * kDay, 600.0, false, "forger"), ClockOffer::Pending);
  EXPECT_EQ(c.offer(kDay, 600.0, false, "sim"), ClockOffer::Pending);
  EXPECT_FALSE(c.has_time());
  EXPECT_EQ(c.offer(kDay + from_seconds(0.5), 600.0, false, "sim"), ClockOffer::Accepted);
  EXPECT_LT(c.now(), 2 * kDay);
  // Two samples of one source that disagree (a day back, a month ahead) do not either.
  SimClockFollower d;
  EXPECT_EQ(d.offer(kDay, 600.0, false, "forger"), ClockOffer::Pending);
  EXPECT_EQ(d.offer(31 * kDay, 600.0, false, "forger"), ClockOffer::Pending);
  EXPECT_FALSE(d.has_time());
}

}  // namespace
}  // namespace iwm::common
