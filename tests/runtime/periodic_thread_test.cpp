#include "tactus/runtime/periodic_thread.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "tactus/runtime/latency.hpp"
#include "tactus/runtime/rt_thread.hpp"

namespace tactus::runtime {
namespace {

TEST(PeriodicThread, ManualClockRunsExactPeriodsAndCountsOverruns) {
  ManualClock clock(1'000'000'000);
  PeriodicConfig cfg;
  cfg.period_ns = 1'000'000;
  cfg.spin_ns = 50'000;  // spinning on a manual clock must not hang
  PeriodicThread loop(clock, cfg);
  std::vector<std::int64_t> wakes;
  std::atomic<bool> stop{false};
  loop.run(
      [&](std::int64_t now, std::uint64_t i) {
        wakes.push_back(now);
        clock.advance_ns(i == 10 ? 2'500'000 : 100'000);  // tick 10 overruns by 2.5 periods
      },
      stop, 20);
  ASSERT_EQ(wakes.size(), 20u);
  for (std::size_t i = 1; i < wakes.size(); ++i) {
    const std::int64_t gap = wakes[i] - wakes[i - 1];
    if (i == 11) {
      EXPECT_EQ(gap, 3'000'000) << "after the overrun the loop resumes on the next free deadline";
    } else {
      EXPECT_EQ(gap, 1'000'000) << "tick " << i;
    }
  }
  EXPECT_EQ(loop.stats().overruns, 1u);
  EXPECT_EQ(loop.stats().missed, 2u);
  EXPECT_EQ(loop.stats().ticks, 20u);
  EXPECT_EQ(loop.stats().tick_compute_ns.max(), 2'500'000);
}

TEST(PeriodicThread, RealThreadReportsWhatWasGranted) {
  PeriodicConfig cfg;
  cfg.period_ns = 1'000'000;
  cfg.realtime.lock_memory = false;
  PeriodicThread loop(MonotonicClock::instance(), cfg);
  std::atomic<std::uint64_t> n{0};
  loop.start([&](std::int64_t, std::uint64_t) { n.fetch_add(1); });
  const std::string granted = loop.grant().scheduling;
  EXPECT_TRUE(granted == "SCHED_FIFO:80" || granted == "SCHED_OTHER") << granted;
  if (granted == "SCHED_OTHER") {
    EXPECT_NE(loop.grant().notes.find("SCHED_FIFO"), std::string::npos) << "a refusal is reported";
    EXPECT_EQ(loop.grant().timer_slack_ns, 1) << "normal scheduling falls back to 1 ns timer slack";
  }
  while (n.load() < 50) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  loop.stop();
  EXPECT_GE(loop.stats().ticks, 50u);
  EXPECT_GT(loop.stats().achieved_hz, 500.0);
  EXPECT_LT(loop.stats().achieved_hz, 1100.0);
}

}  // namespace
}  // namespace tactus::runtime

// The environment header says which preemption model the kernel runs: on a PREEMPT_DYNAMIC kernel
// the mode it was booted in (none, voluntary, full) and where that was read, or that it is unknown.
namespace tactus::runtime {
namespace {

TEST(Environment, NamesThePreemptionModelTheKernelRuns) {
  const Environment e = read_environment(RealtimeGrant{});
  ASSERT_FALSE(e.preemption.empty());
  ASSERT_FALSE(e.kernel.empty());
  if (e.kernel.find("PREEMPT_DYNAMIC") != std::string::npos && e.kernel.find("PREEMPT_RT") == std::string::npos) {
    EXPECT_EQ(e.preemption.rfind("PREEMPT_DYNAMIC (", 0), 0u) << e.preemption;
    EXPECT_EQ(e.preemption.back(), ')') << e.preemption;
    std::ifstream boot("/proc/cmdline");
    std::string cmdline;
    std::getline(boot, cmdline);
    const auto at = cmdline.find("preempt=");
    if (at != std::string::npos && (at == 0 || cmdline[at - 1] == ' ')) {
      const std::string mode = cmdline.substr(at + 8, cmdline.find(' ', at) - at - 8);
      EXPECT_NE(e.preemption.find(mode), std::string::npos) << e.preemption << " vs boot parameter " << mode;
    }
  }
  EXPECT_FALSE(e.clocksource.empty());
  EXPECT_GE(e.cpus, 1);
}

}  // namespace
}  // namespace tactus::runtime
