// Offline, deterministic replay of the haptic loop along a recorded device path (the
// `tactus replay` contract in DESIGN.md): PATH.csv in, one trace row per tick out.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "tactus/core/result.hpp"
#include "tactus/core/vec.hpp"
#include "tactus/haptics/world.hpp"

namespace tactus::haptics {

struct PathPoint {
  double t_s = 0.0;
  Vec3 position_m;
};

/// Parses PATH.csv: a header row naming the columns t, x, y, z (any order; other columns are an
/// error), then one row per sample with strictly increasing t. Errors name the file, line and
/// column: "path.csv:7: column 3 (y): 'abc' is not a number".
[[nodiscard]] Result<std::vector<PathPoint>> parse_path_csv(std::istream& in, const std::string& name);

struct ReplaySummary {
  std::uint64_t ticks = 0;
  std::uint64_t contact_ticks = 0;
  double max_force_n = 0.0;
  std::int64_t tick_ns_median = 0;
  std::int64_t tick_ns_p99 = 0;
  std::int64_t tick_ns_max = 0;
};

/// Number of ticks at rate_hz from the path's first time to its last (both included).
[[nodiscard]] std::uint64_t replay_tick_count(const std::vector<PathPoint>& path, double rate_hz) noexcept;

/// The trace header: t,device_x,device_y,device_z,proxy_x,proxy_y,proxy_z,force_x,force_y,force_z,contacts,tick_ns
[[nodiscard]] const char* trace_header() noexcept;

/// Runs the world along the path (linear interpolation, velocity = the segment's slope), writing
/// the header and one row per tick to `trace`. The world is reset at the first position.
/// Only tick_ns (the compute time of each tick) varies between runs.
[[nodiscard]] ReplaySummary replay(HapticWorld& world, const std::vector<PathPoint>& path, double rate_hz,
                                   std::ostream& trace);

}  // namespace tactus::haptics
