// Both loops together (the haptic loop on its real-time thread, the render loop headless on its
// own), run under TSan in CI: they share only triple buffers.
#include "tactus/runtime/session.hpp"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>

#include "tactus/runtime/devices.hpp"
#include "tactus/runtime/latency.hpp"
#include "headless_session.hpp"

namespace tactus::runtime {
namespace {

TEST(Session, BothLoopsRunAndMeasureEveryDistribution) {
  Clock& clock = MonotonicClock::instance();
  auto dev = open_devices(DeviceChoice{}, clock);
  ASSERT_TRUE(dev.ok()) << dev.error().message;
  SessionDevices sd;
  sd.force = dev->force.get();
  sd.mapping = dev->mapping;
  sd.on_start = dev->on_start;
  sd.truth = dev->truth;
  SessionOptions opt = test_support::headless_options(2.5, 64, 48);
  opt.render_hz = 30;
  opt.record_ticks = true;
  std::atomic<bool> stop{false};
  auto r = run_session(demo_scene(), sd, opt, clock, stop);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->render_error.empty()) << r->render_error;
  EXPECT_GT(r->haptic.ticks, 2000u);
  EXPECT_GT(r->frames, 30u);
  EXPECT_GT(r->motion_to_photon_ns.count(), 30u);
  EXPECT_GT(r->input_to_force_ns.count(), 2000u);
  EXPECT_EQ(r->ticks.size(), r->haptic.ticks);
  EXPECT_LE(r->max_force_n, r->max_force_limit_n);
  // Motion-to-photon is at least the age of the sample when the frame started and at most a few
  // frames on this machine.
  EXPECT_LT(r->motion_to_photon_ns.quantile(0.5), 200e6);
  // The ground truth of the twin gives a transport delay: one haptic period for a reply read on
  // the next tick, give or take the wake-up latency.
  const auto d = motion_aligned_delay_ns(r->ticks);
  ASSERT_TRUE(d.has_value());
  EXPECT_GT(*d, 0.3e6);
  EXPECT_LT(*d, 3e6);
}

// A render rate this machine cannot hold at full quality (400 Hz at 640×480 on a software
// rasteriser): the adaptive controller trades LOD error and resolution and the report says what it
// paid; switched off, it pays nothing and draws every frame at full quality.
TEST(Session, AdaptiveRenderingTradesQualityForRateAndSaysWhatItPaid) {
  Clock& clock = MonotonicClock::instance();
  auto run = [&](bool adaptive) {
    auto dev = open_devices(DeviceChoice{}, clock);
    EXPECT_TRUE(dev.ok());
    const SessionDevices sd = dev->session_devices();
    SessionOptions opt = test_support::headless_options(2.0, 640, 480);
    opt.render_hz = 400;
    opt.adaptive = adaptive;
    std::atomic<bool> stop{false};
    auto r = run_session(demo_scene(), sd, opt, clock, stop);
    EXPECT_TRUE(r.ok());
    return r.ok() ? std::move(r).value() : SessionReport{};
  };
  const SessionReport on = run(true);
  ASSERT_TRUE(on.render_error.empty()) << on.render_error;
  ASSERT_GT(on.frames, 20u);
  EXPECT_TRUE(on.adaptive.enabled);
  EXPECT_TRUE(on.adaptive.lod_error_px > 0.5 || on.adaptive.min_resolution_scale < 1.0)
      << "lod " << on.adaptive.lod_error_px << " px, scale " << on.adaptive.min_resolution_scale;
  EXPECT_GT(on.adaptive.max_paying_error_px, 0.0);
  EXPECT_GE(on.adaptive.min_resolution_scale, 0.5) << "never below the controller's floor";
  EXPECT_GT(on.render_work_ns.count(), 20u);
  const SessionReport off = run(false);
  EXPECT_FALSE(off.adaptive.enabled);
  EXPECT_EQ(off.adaptive.max_paying_error_px, 0.0);
  EXPECT_EQ(off.adaptive.min_resolution_scale, 1.0);
}

// A headless renderer slower than the rate asked for (500 Hz at 1280×720 on a software
// rasteriser): every period it did not draw is counted dropped, those a late wake-up skipped and
// those a long frame ran past alike, so frames and dropped frames add up to the periods elapsed.
TEST(Session, AHeadlessRendererSlowerThanItsRateCountsEveryFrameItDropped) {
  Clock& clock = MonotonicClock::instance();
  auto dev = open_devices(DeviceChoice{}, clock);
  ASSERT_TRUE(dev.ok()) << dev.error().message;
  SessionOptions opt = test_support::headless_options(2.0, 1280, 720);
  opt.render_hz = 500;
  opt.adaptive = false;
  std::atomic<bool> stop{false};
  auto r = run_session(demo_scene(), dev->session_devices(), opt, clock, stop);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->render_error.empty()) << r->render_error;
  const double periods = 2.0 * opt.render_hz;
  EXPECT_NEAR(static_cast<double>(r->frames + r->dropped_frames), periods, 0.15 * periods)
      << r->frames << " frames, " << r->dropped_frames << " dropped";
  // (On a software rasteriser these frames take 3–5 ms: most periods are dropped. A GPU that
  // draws them in under 2 ms drops none, and the sum above still holds.)
  if (static_cast<double>(r->frames) < 0.9 * periods) {
    EXPECT_GT(r->dropped_frames, 0u);
  }
}

// A GL context that cannot be had ends the session at once, before the haptic loop drives the
// device: an error, no ticks.
TEST(Session, ARenderLoopThatCannotStartEndsTheSessionBeforeTheHapticLoop) {
  Clock& clock = MonotonicClock::instance();
  auto dev = open_devices(DeviceChoice{}, clock);
  ASSERT_TRUE(dev.ok()) << dev.error().message;
  SessionOptions opt = test_support::headless_options(0.0, 64, 48);  // open-ended
  opt.width = 0;  // no framebuffer to be had
  std::atomic<bool> stop{false};
  const std::int64_t t0 = clock.now_ns();
  auto r = run_session(demo_scene(), dev->session_devices(), opt, clock, stop);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message.rfind("render: ", 0), 0u) << r.error().message;
  EXPECT_LT(clock.now_ns() - t0, 10'000'000'000) << "it did not wait for a stop that never comes";
}

TEST(Session, StopFlagEndsAnOpenEndedSession) {
  Clock& clock = MonotonicClock::instance();
  auto dev = open_devices(DeviceChoice{}, clock);
  ASSERT_TRUE(dev.ok());
  SessionDevices sd;
  sd.force = dev->force.get();
  sd.mapping = dev->mapping;
  SessionOptions opt = test_support::headless_options(0);  // until stopped
  std::atomic<bool> stop{false};
  std::thread stopper([&] {
    // Long enough for start-up (device handshake, GL context) even under TSan on a loaded machine.
    std::this_thread::sleep_for(std::chrono::milliseconds(3000));
    stop.store(true);
  });
  const auto t0 = std::chrono::steady_clock::now();
  auto r = run_session(demo_scene(), sd, opt, clock, stop);
  stopper.join();
  ASSERT_TRUE(r.ok());
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(15)) << "the stop flag ended the run";
  EXPECT_GT(r->haptic.ticks, 100u);
}

// `tactus run --trace`: the trace streams to its file while the session runs (nothing kept in
// memory, so no length limit), one complete row per tick, renamed into place when it ends.
TEST(Session, AStreamedTraceHasEveryTickWithoutKeepingThemInMemory) {
  Clock& clock = MonotonicClock::instance();
  auto dev = open_devices(DeviceChoice{}, clock);
  ASSERT_TRUE(dev.ok());
  const SessionDevices sd = dev->session_devices();
  SessionOptions opt = test_support::headless_options(1.5);
  const auto path = std::filesystem::temp_directory_path() / ("tactus_stream_" + std::to_string(::getpid()) + ".csv");
  std::filesystem::remove(path);
  opt.trace_path = path;
  bool tmp_while_running = false;
  opt.status_line = [&](const std::string&) {
    tmp_while_running = tmp_while_running || std::filesystem::exists(path.string() + ".tmp");
  };
  std::atomic<bool> stop{false};
  auto r = run_session(demo_scene(), sd, opt, clock, stop);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->ticks.empty()) << "nothing kept in memory";
  EXPECT_TRUE(r->trace_error.empty()) << r->trace_error;
  EXPECT_EQ(r->trace_refused, 0u);
  EXPECT_EQ(r->trace_rows, r->haptic.ticks);
  EXPECT_TRUE(tmp_while_running) << "written while the session ran";
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".tmp"));
  std::ifstream f(path);
  std::string line, header;
  std::getline(f, header);
  const auto columns = std::count(header.begin(), header.end(), ',');
  std::uint64_t rows = 0;
  double last_t = -1.0;
  while (std::getline(f, line)) {
    ++rows;
    ASSERT_EQ(std::count(line.begin(), line.end(), ','), columns) << line;
    const double t = std::stod(line.substr(0, line.find(',')));
    ASSERT_GT(t, last_t) << "in time order";
    last_t = t;
  }
  EXPECT_EQ(rows, r->haptic.ticks);
  std::filesystem::remove(path);
}

// A trace that cannot be written fails the session before its loops start, in one line.
TEST(Session, AnUnwritableTraceFailsBeforeTheLoopsStart) {
  Clock& clock = MonotonicClock::instance();
  auto dev = open_devices(DeviceChoice{}, clock);
  ASSERT_TRUE(dev.ok());
  SessionOptions opt = test_support::headless_options(1.0);
  opt.trace_path = "/proc/tactus-no-such-dir/trace.csv";
  std::atomic<bool> stop{false};
  auto r = run_session(demo_scene(), dev->session_devices(), opt, clock, stop);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "/proc/tactus-no-such-dir/trace.csv: cannot write: No such file or directory");
}

// --cpu N: once both loops run the session calls on_loops_started once, moves the process's other
// threads off N while it runs (this thread included, as its status calls see) and gives them their
// masks back at the end; the CPU wake-up latency request is made for the session.
TEST(Session, APinnedHapticThreadHasItsCpuToItselfAndTheMasksComeBack) {
  cpu_set_t before;
  ASSERT_EQ(pthread_getaffinity_np(pthread_self(), sizeof(before), &before), 0);
  if (CPU_COUNT(&before) < 2) GTEST_SKIP() << "needs two CPUs";
  int cpu = CPU_SETSIZE - 1;
  while (!CPU_ISSET(cpu, &before)) --cpu;
  Clock& clock = MonotonicClock::instance();
  auto dev = open_devices(DeviceChoice{}, clock);
  ASSERT_TRUE(dev.ok());
  const SessionDevices sd = dev->session_devices();
  SessionOptions opt = test_support::headless_options(1.2);
  opt.realtime.cpu = cpu;
  int started = 0, status_calls = 0, status_on_cpu = 0;
  opt.on_loops_started = [&] { ++started; };
  opt.status_line = [&](const std::string&) {
    cpu_set_t now;
    CPU_ZERO(&now);
    pthread_getaffinity_np(pthread_self(), sizeof(now), &now);
    ++status_calls;
    status_on_cpu += CPU_ISSET(cpu, &now) ? 1 : 0;
  };
  std::atomic<bool> stop{false};
  auto r = run_session(demo_scene(), sd, opt, clock, stop);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(started, 1);
  EXPECT_EQ(r->grant.pinned_cpu, cpu) << r->grant.notes;
  EXPECT_EQ(r->grant.affinity, std::to_string(cpu));
  EXPECT_GE(r->isolation.moved, 2) << "this thread and the render loop at least: " << r->isolation.notes;
  EXPECT_GE(status_calls, 1);
  EXPECT_EQ(status_on_cpu, 0) << "the supervisor ran off the haptic CPU";
  cpu_set_t after;
  ASSERT_EQ(pthread_getaffinity_np(pthread_self(), sizeof(after), &after), 0);
  EXPECT_TRUE(CPU_EQUAL(&before, &after)) << "this thread's mask is back";
  EXPECT_TRUE(r->cpu_latency == "0 µs, held for the session" || r->cpu_latency.rfind("not held: ", 0) == 0)
      << r->cpu_latency;
  EXPECT_GT(r->haptic.ticks, 500u);
}

}  // namespace
}  // namespace tactus::runtime
