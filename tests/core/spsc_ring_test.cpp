#include "tactus/core/spsc_ring.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>

namespace tactus {
namespace {

TEST(SpscRing, HoldsItsCapacityInOrderAndRefusesMoreWhenFull) {
  SpscRing<std::uint64_t> ring(3);
  ASSERT_EQ(ring.capacity(), 8u);
  std::uint64_t v = 0;
  EXPECT_FALSE(ring.pop(v)) << "empty";
  for (std::uint64_t round = 0; round < 5; ++round) {  // across the wrap-around
    for (std::uint64_t i = 0; i < 8; ++i) EXPECT_TRUE(ring.push(round * 100 + i));
    EXPECT_FALSE(ring.push(999)) << "full: the value is not stored";
    for (std::uint64_t i = 0; i < 8; ++i) {
      ASSERT_TRUE(ring.pop(v));
      EXPECT_EQ(v, round * 100 + i);
    }
    EXPECT_FALSE(ring.pop(v));
  }
}

// A producer that never waits and a consumer that drains at its own pace: every value pushed is
// popped once, in order, and what did not fit was refused, not lost silently (run under TSan).
TEST(SpscRing, ConcurrentProducerAndConsumerLoseNothingTheyDidNotRefuse) {
  SpscRing<std::uint64_t> ring(6);
  constexpr std::uint64_t kN = 200'000;
  std::atomic<bool> done{false};
  std::uint64_t refused = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= kN; ++i)
      if (!ring.push(i)) ++refused;
    done.store(true, std::memory_order_release);
  });
  std::uint64_t popped = 0, last = 0, v = 0;
  bool in_order = true;
  for (;;) {
    if (ring.pop(v)) {
      in_order = in_order && v > last;
      last = v;
      ++popped;
    } else if (done.load(std::memory_order_acquire)) {
      while (ring.pop(v)) {
        in_order = in_order && v > last;
        last = v;
        ++popped;
      }
      break;
    }
  }
  producer.join();
  EXPECT_TRUE(in_order);
  EXPECT_EQ(popped + refused, kN);
  EXPECT_GT(popped, 0u);
}

}  // namespace
}  // namespace tactus
