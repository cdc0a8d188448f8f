#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tactus/haptics/limiter.hpp"

namespace tactus::haptics {
namespace {

constexpr std::int64_t kMs = 1'000'000;

DeviceInfo device(double max_force_n, double rate_n_per_s = 0.0) {
  DeviceInfo d;
  d.name = "test";
  d.max_force_n = max_force_n;
  d.max_force_rate_n_per_s = rate_n_per_s;
  d.stale_after_ns = 5 * kMs;
  return d;
}

DeviceSample fresh(std::int64_t t_ns) {
  DeviceSample s;
  s.t_ns = t_ns;
  s.valid = true;
  return s;
}

// Runs the limiter past its ramp-in with zero force.
void warm_up(SafetyLimiter& l, std::int64_t& t) {
  for (; t <= 600 * kMs; t += kMs) (void)l.apply({}, t, fresh(t));
}

TEST(SafetyLimiter, ClampsMagnitudeKeepingDirection) {
  SafetyLimiter l(device(3.0), LimiterOptions{0.0});
  const Vec3 out = l.apply({6.0, 8.0, 0.0}, 0, fresh(0));
  EXPECT_NEAR(norm(out), 3.0, 1e-12);
  EXPECT_NEAR(out.x / out.y, 0.75, 1e-12);
  EXPECT_TRUE(l.last_flags() & kLimiterClamped);
  EXPECT_EQ(l.clamp_count(), 1u);
  const Vec3 small = l.apply({1.0, 0.0, 0.0}, kMs, fresh(kMs));
  EXPECT_EQ(small, (Vec3{1.0, 0.0, 0.0}));
  EXPECT_EQ(l.last_flags(), 0);
}

TEST(SafetyLimiter, ZeroMaxForceMeansNoForce) {
  SafetyLimiter l(DeviceInfo{}, LimiterOptions{0.0});
  EXPECT_EQ(l.apply({1.0, 0.0, 0.0}, 0, fresh(0)), Vec3{});
}

TEST(SafetyLimiter, LimitsTheRateOfChange) {
  SafetyLimiter l(device(10.0, 1000.0));  // 1 N per millisecond
  std::int64_t t = 0;
  warm_up(l, t);
  Vec3 out = l.apply({5.0, 0.0, 0.0}, t, fresh(t));
  EXPECT_NEAR(out.x, 1.0, 1e-9);
  EXPECT_TRUE(l.last_flags() & kLimiterRateLimited);
  for (int i = 0; i < 3; ++i) {
    t += kMs;
    out = l.apply({5.0, 0.0, 0.0}, t, fresh(t));
  }
  EXPECT_NEAR(out.x, 4.0, 1e-9);
  t += kMs;
  out = l.apply({5.0, 0.0, 0.0}, t, fresh(t));
  EXPECT_NEAR(out.x, 5.0, 1e-9);
  EXPECT_EQ(l.last_flags(), 0);
}

TEST(SafetyLimiter, NonFiniteForceBecomesZeroAndIsCounted) {
  SafetyLimiter l(device(10.0), LimiterOptions{0.0});
  EXPECT_EQ(l.apply({std::nan(""), 1.0, 0.0}, 0, fresh(0)), Vec3{});
  EXPECT_EQ(l.apply({std::numeric_limits<double>::infinity(), 0.0, 0.0}, kMs, fresh(kMs)), Vec3{});
  EXPECT_EQ(l.nonfinite_count(), 2u);
  EXPECT_TRUE(l.last_flags() & kLimiterNonFinite);
}

TEST(SafetyLimiter, RampsInAtStartAndAfterReset) {
  SafetyLimiter l(device(10.0), LimiterOptions{0.5});
  EXPECT_NEAR(l.apply({4.0, 0, 0}, 1000 * kMs, fresh(1000 * kMs)).x, 0.0, 1e-12);  // first call starts the ramp
  EXPECT_TRUE(l.last_flags() & kLimiterRamping);
  EXPECT_NEAR(l.apply({4.0, 0, 0}, 1250 * kMs, fresh(1250 * kMs)).x, 2.0, 1e-9);
  EXPECT_NEAR(l.apply({4.0, 0, 0}, 1500 * kMs, fresh(1500 * kMs)).x, 4.0, 1e-9);
  EXPECT_FALSE(l.last_flags() & kLimiterRamping);
  l.reset(2000 * kMs);
  EXPECT_NEAR(l.apply({4.0, 0, 0}, 2100 * kMs, fresh(2100 * kMs)).x, 0.8, 1e-9);
}

TEST(SafetyLimiter, StaleOrInvalidSampleMeansZeroThenRampsAgain) {
  SafetyLimiter l(device(10.0), LimiterOptions{0.1});
  std::int64_t t = 0;
  warm_up(l, t);
  EXPECT_NEAR(l.apply({2.0, 0, 0}, t, fresh(t)).x, 2.0, 1e-12);
  // The sample is 6 ms old: stale.
  t += kMs;
  EXPECT_EQ(l.apply({2.0, 0, 0}, t, fresh(t - 6 * kMs)), Vec3{});
  EXPECT_TRUE(l.last_flags() & kLimiterStale);
  DeviceSample invalid = fresh(t);
  invalid.valid = false;
  t += kMs;
  EXPECT_EQ(l.apply({2.0, 0, 0}, t, invalid), Vec3{});
  EXPECT_EQ(l.stale_count(), 2u);
  // Fresh again: the force comes back gradually, not as a step.
  t += kMs;
  EXPECT_NEAR(l.apply({2.0, 0, 0}, t, fresh(t)).x, 0.0, 1e-12);
  t += 50 * kMs;
  EXPECT_NEAR(l.apply({2.0, 0, 0}, t, fresh(t)).x, 1.0, 1e-9);
}

TEST(SafetyLimiter, SampleFromTheFutureIsRejected) {
  SafetyLimiter l(device(10.0), LimiterOptions{0.0});
  EXPECT_EQ(l.apply({1.0, 0, 0}, 0, fresh(100 * kMs)), Vec3{});
  EXPECT_TRUE(l.last_flags() & kLimiterStale);
}

}  // namespace
}  // namespace tactus::haptics
