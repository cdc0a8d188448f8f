// Heap allocation counter shared by the tests and benchmarks that prove a real-time path allocates
// nothing (haptic ticks, the haptic pipeline, the text overlay, driver decodes and event paths):
// alloc_counter.cpp replaces the global operator new of the binary it is linked into, and
// heap_allocations() reads the count; a test compares it before and after the path. Link
// alloc_counter.cpp into a binary at most once.
#pragma once

#include <cstdint>

namespace tactus::test {

/// Allocations made through operator new / new[] by any thread since the program started.
[[nodiscard]] std::uint64_t heap_allocations() noexcept;

}  // namespace tactus::test
