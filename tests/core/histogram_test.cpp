#include "tactus/core/stats.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace tactus {
namespace {

TEST(Histogram, EmptyHasNoCountAndZeroSummary) {
  Histogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.summary().count, 0u);
  EXPECT_EQ(h.quantile(0.5), 0.0);
}

TEST(Histogram, SmallValuesAreExact) {
  Histogram h;
  for (int v = 1; v <= 10; ++v) h.record(v);
  EXPECT_EQ(h.quantile(0.5), 5.0);
  EXPECT_EQ(h.quantile(0.9), 9.0);
  EXPECT_EQ(h.quantile(1.0), 10.0);
  EXPECT_EQ(h.max(), 10);
  EXPECT_EQ(h.min(), 1);
}

TEST(Histogram, QuantilesWithinResolutionOfSortedReference) {
  std::mt19937_64 rng(42);
  std::lognormal_distribution<double> dist(10.0, 1.5);
  Histogram h;
  std::vector<std::int64_t> values;
  for (int i = 0; i < 100000; ++i) {
    const auto v = static_cast<std::int64_t>(dist(rng));
    values.push_back(v);
    h.record(v);
  }
  std::sort(values.begin(), values.end());
  for (double q : {0.5, 0.9, 0.99, 0.999}) {
    const auto idx = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size()))) - 1;
    const double ref = static_cast<double>(values[idx]);
    EXPECT_NEAR(h.quantile(q), ref, ref / 64.0 + 1.0) << "q=" << q;
    EXPECT_GE(h.quantile(q), ref) << "bucket upper edge is reported, never below the true value";
  }
  EXPECT_EQ(h.max(), values.back());
}

// A distribution shifted by a constant after the fact (a transport delay measured at the end of a
// run, added to every latency of the run): its quantiles against the sorted, shifted values.
TEST(Histogram, ShiftedMatchesTheShiftedValuesWithinABucket) {
  std::mt19937_64 rng(7);
  std::lognormal_distribution<double> dist(13.8, 0.2);  // ~1 ms, like an input-to-force latency
  Histogram h;
  std::vector<std::int64_t> values;
  for (int i = 0; i < 50000; ++i) {
    const auto v = static_cast<std::int64_t>(dist(rng));
    values.push_back(v);
    h.record(v);
  }
  std::sort(values.begin(), values.end());
  for (const std::int64_t delta : {std::int64_t{3'000'000}, std::int64_t{17}, std::int64_t{0}}) {
    const Histogram s = h.shifted(delta);
    ASSERT_EQ(s.count(), h.count());
    EXPECT_EQ(s.max(), values.back() + delta);
    EXPECT_EQ(s.min(), values.front() + delta);
    EXPECT_NEAR(s.summary().mean, h.summary().mean + static_cast<double>(delta), 1e-6 * s.summary().mean);
    for (double q : {0.5, 0.9, 0.99, 0.999}) {
      const auto idx = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size()))) - 1;
      const double ref = static_cast<double>(values[idx] + delta);
      EXPECT_GE(s.quantile(q), ref) << "never below the true shifted value, q=" << q << " delta=" << delta;
      // One bucket of the original (at the value) and one of the shifted (at value + delta).
      EXPECT_LE(s.quantile(q), ref + static_cast<double>(values[idx]) / 64.0 + ref / 64.0 + 2.0) << "q=" << q;
    }
  }
}

TEST(Histogram, ShiftedBelowZeroCountsAsZeroAndEmptyStaysEmpty) {
  Histogram h;
  for (int v = 10; v <= 20; ++v) h.record(v);
  const Histogram s = h.shifted(-15);
  EXPECT_EQ(s.count(), 11u);
  EXPECT_EQ(s.min(), 0);
  EXPECT_EQ(s.max(), 5);
  EXPECT_EQ(s.quantile(0.5), 0.0);
  EXPECT_EQ(Histogram{}.shifted(1000).count(), 0u);
}

TEST(Histogram, BucketsCoverEveryValueMonotonically) {
  std::uint64_t prev_upper = 0;
  for (int b = 1; b < Histogram::kBuckets; ++b) {
    const std::uint64_t up = Histogram::bucket_upper(b);
    ASSERT_GT(up, prev_upper) << b;
    ASSERT_EQ(Histogram::bucket_of(up), b) << b;
    ASSERT_EQ(Histogram::bucket_of(prev_upper + 1), b) << b;
    prev_upper = up;
  }
}

TEST(Histogram, NegativeValuesCountAsZeroAndHugeValuesDoNotOverflow) {
  Histogram h;
  h.record(-5);
  h.record(std::numeric_limits<std::int64_t>::max());
  EXPECT_EQ(h.count(), 2u);
  EXPECT_EQ(h.min(), 0);
  EXPECT_EQ(h.max(), std::numeric_limits<std::int64_t>::max());
}

TEST(Histogram, MergeAddsCounts) {
  Histogram a, b;
  for (int i = 0; i < 100; ++i) a.record(10);
  for (int i = 0; i < 100; ++i) b.record(1000);
  a.merge(b);
  EXPECT_EQ(a.count(), 200u);
  EXPECT_EQ(a.max(), 1000);
  EXPECT_EQ(a.quantile(0.25), 10.0);
  EXPECT_NEAR(a.quantile(0.75), 1000.0, 1000.0 / 64.0);
}

TEST(Histogram, SummaryScalesToMicroseconds) {
  Histogram h;
  for (int i = 0; i < 1000; ++i) h.record(2'000);  // 2 µs in ns
  const Percentiles p = h.summary(1000.0);
  EXPECT_NEAR(p.p50, 2.0, 2.0 / 64.0);
  EXPECT_NEAR(p.mean, 2.0, 1e-9);
  EXPECT_EQ(p.count, 1000u);
}

}  // namespace
}  // namespace tactus
