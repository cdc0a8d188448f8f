// Proves that HapticWorld::tick() and SafetyLimiter::apply() make no heap allocation: global
// operator new is replaced in this executable and counted around many ticks.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include "helpers.hpp"
#include "tactus/haptics/limiter.hpp"
#include "tactus/haptics/torus_path.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

// The replacements pair malloc with free, which is what operator new/delete are defined to be
// here; GCC's sanitizer builds cannot see that pairing.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n == 0 ? 1 : n);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace tactus::haptics {
namespace {

void run_ticks_without_allocation(const WorldOptions& opts) {
  auto world = test::world_or_die(torus_bench_scene(60, 20), opts);
  const TorusPath path;
  world.reset(path.position(0.0));
  DeviceInfo info;
  info.max_force_n = 3.0;
  info.max_force_rate_n_per_s = 1000.0;
  SafetyLimiter limiter(info);
  std::uint32_t contact_ticks = 0;
  const long before = g_allocations.load();
  for (int i = 0; i < 5000; ++i) {
    const double t = i * 1e-3;
    const auto out = world.tick(path.position(t), path.velocity(t), 1e-3);
    DeviceSample s;
    s.t_ns = static_cast<std::int64_t>(i) * 1'000'000;
    s.valid = true;
    (void)limiter.apply(out.force_n, s.t_ns, s);
    contact_ticks += out.contacts > 0 ? 1u : 0u;
  }
  world.reset(path.position(0.0));
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0) << "heap allocations during ticks";
  EXPECT_GT(contact_ticks, 2000u) << "the path must actually touch the torus for the test to mean anything";
}

TEST(HapticAllocation, CountingWorks) {
  const long before = g_allocations.load();
  std::vector<int>* volatile p = new std::vector<int>(100, 1);
  delete p;
  EXPECT_EQ(g_allocations.load() - before, 2);
}

TEST(HapticAllocation, TickDoesNotAllocateDouble) {
  WorldOptions o;
  run_ticks_without_allocation(o);
}

TEST(HapticAllocation, TickDoesNotAllocateFloatWithPassivity) {
  WorldOptions o;
  o.use_float = true;
  o.passivity_controller = true;
  o.passivity_delay_ticks = 3;
  run_ticks_without_allocation(o);
}

}  // namespace
}  // namespace tactus::haptics
