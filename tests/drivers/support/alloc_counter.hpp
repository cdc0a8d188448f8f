// Heap allocation counter shared by the driver tests and benchmarks (tests/drivers, tests/drivers/hid,
// bench/drivers, drivers/hid/bench): alloc_counter.cpp replaces the global operator new of the binary
// it is linked into, and heap_allocations() reads the count, so a test can prove that a decode or an
// event path allocates nothing. Link alloc_counter.cpp into a binary at most once.
#pragma once

#include <cstdint>

namespace tactus::test {

/// Allocations made through operator new / new[] by any thread since the program started.
[[nodiscard]] std::uint64_t heap_allocations() noexcept;

}  // namespace tactus::test
