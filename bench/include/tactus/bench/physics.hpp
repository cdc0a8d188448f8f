// `tactus bench physics`: the rigid bodies' costs. The physics step per body count (2 cm boxes
// resting on a floor), and the haptic thread's tick on the scripted torus path with rigid bodies
// beside the static 134,754-triangle torus against the same tick without them: the bodies' share
// of the haptic period (placed and pushed through runtime::BodyCoupling), apart from the physics
// step, which runs on a thread of its own in a session and here between the ticks, untimed.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "tactus/core/result.hpp"

namespace tactus::physics {

/// Microsecond samples and their quantiles.
struct Times {
  std::vector<double> us;
  /// The p-quantile (0 < p <= 1) by rank; 0 when empty.
  [[nodiscard]] double q(double p) const;
};

struct StepRow {
  int bodies = 0;
  Times step;
};

struct TickRow {
  int bodies = 0;
  std::size_t triangles = 0;
  std::uint64_t contact_ticks = 0;
  Times tick;   // the haptic thread's share before the force: bodies placed, tick, push handed over
  Times total;  // that and prepare_next_tick()
};

/// `steps` physics steps of `bodies` boxes (in layers of a 10 × 10 grid) settled on a floor.
[[nodiscard]] Result<StepRow> bench_step(int bodies, int steps, const std::atomic<bool>& stop);
/// The torus path's ticks for `duration_s` with `bodies` rigid bodies on a floor 2 m from the torus.
[[nodiscard]] Result<TickRow> bench_tick(int bodies, double duration_s, const std::atomic<bool>& stop);

}  // namespace tactus::physics
