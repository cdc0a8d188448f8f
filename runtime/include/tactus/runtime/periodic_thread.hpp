// A periodic real-time thread: applies the real-time request on the thread itself and reports what
// was granted, sleeps to absolute deadlines (clock_nanosleep TIMER_ABSTIME through the Clock) with
// an optional spin of `spin_ns` before each deadline, skips missed periods instead of catching up,
// and keeps statistics (period error, tick compute time, overruns).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <thread>

#include "tactus/core/clock.hpp"
#include "tactus/core/periodic.hpp"
#include "tactus/core/stats.hpp"
#include "tactus/runtime/rt_thread.hpp"

namespace tactus::runtime {

struct PeriodicConfig {
  std::int64_t period_ns = 1'000'000;  // 1 kHz
  std::int64_t spin_ns = 0;            // busy-wait this long before each deadline (0 = sleep only)
  RealtimeRequest realtime;
};

struct PeriodicStats {
  std::uint64_t ticks = 0;
  std::uint64_t missed = 0;
  std::uint64_t overruns = 0;
  double achieved_hz = 0.0;
  Histogram period_error_ns;  // |wake time − deadline|
  Histogram tick_compute_ns;  // time inside the tick function
};

class PeriodicThread {
 public:
  /// The tick gets the wake time, the tick index and the deadline it woke for. It runs on the
  /// real-time thread.
  using Tick = std::function<void(std::int64_t now_ns, std::uint64_t index, std::int64_t deadline_ns)>;

  PeriodicThread(Clock& clock, PeriodicConfig config) : clock_(clock), config_(config) {}
  PeriodicThread(const PeriodicThread&) = delete;
  PeriodicThread& operator=(const PeriodicThread&) = delete;
  ~PeriodicThread() { stop(); }

  /// Starts the thread; returns once the real-time grant is known.
  void start(Tick tick);
  /// Asks the loop to end after the current tick and joins it.
  void stop();
  /// Runs the loop on the calling thread until `stop_flag` is set or `max_ticks` ticks ran
  /// (0 = no limit). Used by start() and by tests with a manual clock.
  void run(const Tick& tick, const std::atomic<bool>& stop_flag, std::uint64_t max_ticks = 0);

  [[nodiscard]] const RealtimeGrant& grant() const noexcept { return grant_; }
  /// Valid after stop() (or after run() returned).
  [[nodiscard]] const PeriodicStats& stats() const noexcept { return stats_; }

 private:
  Clock& clock_;
  PeriodicConfig config_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> started_{false};
  RealtimeGrant grant_;
  PeriodicStats stats_;
};

}  // namespace tactus::runtime
