// Counts the heap allocations Bullet makes inside physics steps: the measurement behind stepping
// the rigid bodies on a thread of their own rather than inside the haptic tick (docs/physics.md).
// Bullet allocates with malloc (btAlignedAlloc), not operator new, so this program interposes
// malloc, calloc and realloc and counts every call. Ten 2 cm boxes fall 4 cm onto a floor and
// rest; each step that allocated is counted.
//   cmake --build build --target physics_step_allocations && build/bench/physics/physics_step_allocations
#include <atomic>
#include <cstddef>
#include <cstdio>
#include <string>

#include "tactus/core/scene.hpp"
#include "tactus/physics/physics_world.hpp"

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

extern "C" void* malloc(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t count, std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, size);
}
extern "C" void* realloc(void* p, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}

int main() {
  std::string objects =
      R"({"name": "floor", "mesh": {"builtin": "plate", "size": [1, 1], "thickness": 0.02},
          "transform": {"translate": [0, -0.01, 0]}, "haptic": {}})";
  for (int i = 0; i < 10; ++i) {
    objects += R"(, {"mesh": {"builtin": "box", "size": [0.02, 0.02, 0.02]}, "transform": {"translate": [)" +
               std::to_string(0.03 * i) + R"(, 0.05, 0]}, "dynamics": {"mass_kg": 0.1, "shape": "box"}})";
  }
  auto scene = tactus::parse_scene(R"({"objects": [)" + objects + "]}", ".");
  if (!scene.ok()) {
    std::fprintf(stderr, "%s\n", scene.error().message.c_str());
    return 1;
  }
  auto world = tactus::physics::PhysicsWorld::build(*scene);
  if (!world.ok()) {
    std::fprintf(stderr, "%s\n", world.error().message.c_str());
    return 1;
  }
  constexpr int kSteps = 3000;
  long steps_that_allocated = 0, allocations = 0, first = -1, last = -1;
  for (int i = 0; i < kSteps; ++i) {
    const long before = g_allocations.load(std::memory_order_relaxed);
    world->step(i * 1e-3);
    const long n = g_allocations.load(std::memory_order_relaxed) - before;
    if (n > 0) {
      ++steps_that_allocated;
      allocations += n;
      if (first < 0) first = i;
      last = i;
    }
  }
  std::printf("%ld of %d steps allocated (%ld allocations; first at step %ld, last at step %ld)\n",
              steps_that_allocated, kSteps, allocations, first, last);
  return 0;
}
