// Offline, deterministic replay of the haptic loop along a recorded device path (the
// `tactus replay` contract in DESIGN.md): PATH.csv in, one trace row per tick out.
#pragma once

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "tactus/core/path_csv.hpp"
#include "tactus/core/result.hpp"
#include "tactus/core/vec.hpp"
#include "tactus/haptics/world.hpp"

namespace tactus::haptics {

using PathPoint = tactus::PathPoint;

/// Parses PATH.csv from a stream (tactus::parse_path_csv over the stream's text): a header row naming
/// the columns t, x, y, z (any order; other columns are an error), then one row per sample with
/// strictly increasing t. Errors name the file, line and column:
/// "path.csv:7: column 3 (y): 'abc' is not a number".
[[nodiscard]] Result<std::vector<PathPoint>> parse_path_csv(std::istream& in, const std::string& name);

/// One replayed tick: the trace row's columns (world frame, SI units).
struct ReplayRow {
  double t_s = 0.0;
  Vec3 device_m;
  Vec3 proxy_m;
  Vec3 force_n;
  std::uint32_t contacts = 0;
  std::int64_t tick_ns = 0;
};

/// What replay() checks besides running the world.
struct ReplayOptions {
  /// Forces above this are counted (the device would clamp them); 0 = no limit.
  double max_force_n = 0.0;
  /// A device position moving faster than this between two ticks is counted as a jump no hand makes.
  double max_speed_m_per_s = 10.0;
  /// Set (by a signal handler) to stop between ticks; the summary then has `stopped`.
  const std::atomic<bool>* stop = nullptr;
  /// Called every `progress_every` ticks with (ticks done, ticks planned), from the replaying thread.
  void (*progress)(std::uint64_t done, std::uint64_t total, void* user) = nullptr;
  void* progress_user = nullptr;
  std::uint64_t progress_every = 100'000;
  /// Called after every tick with its row (as the trace writes it), from the replaying thread: for
  /// callers that keep the rows as numbers rather than text.
  void (*row)(const ReplayRow& row, void* user) = nullptr;
  void* row_user = nullptr;
  /// Around every tick, from the replaying thread, outside tick_ns: before_tick once the world's
  /// time is set, after_tick with the tick's output and the device's velocity. The rigid bodies'
  /// physics steps here (tactus::runtime::ReplayBodies), in turn with the ticks, so that a replay
  /// of a scene with bodies is the same every time.
  void (*before_tick)(HapticWorld& world, void* user) = nullptr;
  void (*after_tick)(HapticWorld& world, const TickOutput& out, const Vec3& device_vel, double dt_s,
                     void* user) = nullptr;
  void* tick_user = nullptr;
};

struct ReplaySummary {
  std::uint64_t ticks = 0;  // ticks run (fewer than planned when stopped)
  std::uint64_t contact_ticks = 0;
  double max_force_n = 0.0;  // the largest finite force
  std::int64_t tick_ns_median = 0;
  std::int64_t tick_ns_p99 = 0;
  std::int64_t tick_ns_max = 0;
  std::uint64_t over_limit_ticks = 0;       // force above ReplayOptions::max_force_n
  std::uint64_t nonfinite_force_ticks = 0;  // a force that was inf or NaN (not in max_force_n)
  std::uint64_t jump_ticks = 0;             // device moved faster than ReplayOptions::max_speed_m_per_s
  double max_speed_m_per_s = 0.0;           // the fastest device motion between two ticks
  bool stopped = false;                     // ReplayOptions::stop ended the replay early
};

/// Number of ticks at rate_hz from the path's first time to its last (both included). Saturates at
/// UINT64_MAX when that many ticks is not representable (a span of 1e300 s, a non-finite span), so
/// that a tick cap compares against it before anything is cast.
[[nodiscard]] std::uint64_t replay_tick_count(const std::vector<PathPoint>& path, double rate_hz) noexcept;

/// The trace header: t,device_x,device_y,device_z,proxy_x,proxy_y,proxy_z,force_x,force_y,force_z,contacts,tick_ns
[[nodiscard]] const char* trace_header() noexcept;

/// Runs the world along the path (linear interpolation, velocity = the segment's slope), writing
/// the header and one row per tick to `trace`. The world is reset at the first position.
/// Only tick_ns (the compute time of each tick) varies between runs.
[[nodiscard]] ReplaySummary replay(HapticWorld& world, const std::vector<PathPoint>& path, double rate_hz,
                                   std::ostream& trace, const ReplayOptions& options = {});

}  // namespace tactus::haptics
