#include "tactus/runtime/periodic_thread.hpp"

#include <utility>

namespace tactus::runtime {

void PeriodicThread::start(Tick tick) {
  stop();
  stop_.store(false, std::memory_order_release);
  started_.store(false, std::memory_order_release);
  thread_ = std::thread([this, t = std::move(tick)] {
    grant_ = apply_realtime(config_.realtime);
    started_.store(true, std::memory_order_release);
    run(t, stop_);
  });
  while (!started_.load(std::memory_order_acquire)) std::this_thread::yield();
}

void PeriodicThread::stop() {
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
}

void PeriodicThread::run(const Tick& tick, const std::atomic<bool>& stop_flag, std::uint64_t max_ticks) {
  const std::int64_t t0 = clock_.now_ns();
  PeriodicSchedule schedule(t0, config_.period_ns);
  Histogram compute;
  std::uint64_t index = 0;
  std::int64_t first_wake = -1, last_wake = -1;
  while (!stop_flag.load(std::memory_order_acquire) && (max_ticks == 0 || index < max_ticks)) {
    const std::int64_t deadline = schedule.deadline_ns();
    if (config_.spin_ns > 0) {
      clock_.sleep_until_ns(deadline - config_.spin_ns);
      // Bounded: a clock read takes well over 1 ns, so spin_ns reads cover the margin; a clock
      // that does not advance by itself (a manual clock) falls through to the sleep.
      for (std::int64_t spins = 0; clock_.now_ns() < deadline; ++spins) {
        if (spins > config_.spin_ns) {
          clock_.sleep_until_ns(deadline);
          break;
        }
      }
    } else {
      clock_.sleep_until_ns(deadline);
    }
    const std::int64_t wake = clock_.now_ns();
    schedule.on_wake(wake);
    if (first_wake < 0) first_wake = wake;
    last_wake = wake;
    tick(wake, index++, deadline);
    const std::int64_t done = clock_.now_ns();
    compute.record(done - wake);
    schedule.on_tick_done(done);
  }
  stats_.ticks = schedule.ticks();
  stats_.missed = schedule.missed();
  stats_.overruns = schedule.overruns();
  stats_.period_error_ns = schedule.period_error_ns();
  stats_.tick_compute_ns = compute;
  stats_.achieved_hz = (last_wake > first_wake && stats_.ticks > 1)
                           ? static_cast<double>(stats_.ticks - 1) * 1e9 / static_cast<double>(last_wake - first_wake)
                           : 0.0;
}

}  // namespace tactus::runtime
