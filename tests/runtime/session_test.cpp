// Both loops together (the haptic loop on its real-time thread, the render loop headless on its
// own), run under TSan in CI: they share only triple buffers.
#include "tactus/runtime/session.hpp"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "headless_session.hpp"
#include "loop_checks.hpp"
#include "tactus/runtime/devices.hpp"
#include "tactus/runtime/latency.hpp"

namespace tactus::runtime {
namespace {

// The age of a sample at force that the twin's ground truth should give for this run: the reply
// read at a tick is where the grip was at the previous tick's force stamp, so it lags the truth by
// the interval between the two stamps; a least-squares fit over the run weighs each interval by
// the squared speed of the grip over it. (One haptic period on an idle machine, more where a
// loaded one woke the loop late.)
double expected_age_at_force_ns(const std::vector<TickRecord>& ticks) {
  const TickRecord* previous = nullptr;
  double weights = 0.0, weighted = 0.0;
  for (const auto& t : ticks) {
    if (t.state != DeviceState::ok || t.true_device_m == Vec3{}) continue;
    if (previous != nullptr && t.t_force_ns > previous->t_force_ns) {
      const double interval_ns = static_cast<double>(t.t_force_ns - previous->t_force_ns);
      const Vec3 moved = t.true_device_m - previous->true_device_m;
      const double speed2 = dot(moved, moved) / (interval_ns * interval_ns);
      weights += speed2;
      weighted += speed2 * interval_ns;
    }
    previous = &t;
  }
  return weights > 0.0 ? weighted / weights : 0.0;
}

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
  const std::int64_t t_call = clock.now_ns();
  auto r = run_session(demo_scene(), sd, opt, clock, stop);
  const double call_s = test_support::seconds_since(clock, t_call);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->render_error.empty()) << r->render_error;
  // Both loops kept their schedules for the whole run: every period ticked or drawn, or counted
  // missed or dropped; the ticks on the 1 ms grid.
  test_support::expect_every_period_accounted(r->haptic.ticks, r->haptic.missed, opt.duration_s, call_s, opt.haptic_hz);
  test_support::expect_every_period_accounted(r->frames, r->dropped_frames, opt.duration_s, call_s, opt.render_hz);
  EXPECT_EQ(r->ticks.size(), r->haptic.ticks);
  test_support::expect_ticks_on_their_period_grid(r->ticks, 1'000'000);
  EXPECT_LE(r->max_force_n, r->max_force_limit_n);
  // Every distribution was measured: input-to-force once per fresh sample (the twin answers every
  // tick), motion-to-photon for every frame that showed a snapshot with the device ok.
  EXPECT_LE(r->input_to_force_ns.count(), r->haptic.ticks);
  EXPECT_GE(2 * r->input_to_force_ns.count(), r->haptic.ticks);
  ASSERT_EQ(r->frames_log.size(), r->frames);
  std::uint64_t shown = 0;
  for (const auto& f : r->frames_log) shown += f.snapshot_seq > 0 && f.device_ok;
  EXPECT_EQ(r->motion_to_photon_ns.count(), shown);
  EXPECT_GE(2 * shown, r->frames) << "most frames showed the device's motion";
  // Motion-to-photon is the age of the newest sample: each frame showed the newest snapshot.
  test_support::expect_frames_show_the_newest_snapshot(*r);
  // The ground truth of the twin gives the age of a sample when its force is written: about one
  // tick interval for a reply read on the next tick, as this run's own intervals say. A reply read
  // a tick later, or a stamp taken at the wrong moment, is off by a whole interval.
  const auto d = motion_aligned_delay_ns(r->ticks);
  ASSERT_TRUE(d.has_value());
  const double expected_ns = expected_age_at_force_ns(r->ticks);
  std::printf("sample age at force %.0f µs, expected from the run's tick intervals %.0f µs\n", *d / 1e3,
              expected_ns / 1e3);
  EXPECT_NEAR(*d, expected_ns, 0.25 * expected_ns);
}

// A render rate this machine cannot hold at full quality (400 Hz at 640×480 on a software
// rasteriser): the adaptive controller trades LOD error and resolution and the report says what it
// paid; switched off, it pays nothing and draws every frame at full quality.
TEST(Session, AdaptiveRenderingTradesQualityForRateAndSaysWhatItPaid) {
  Clock& clock = MonotonicClock::instance();
  auto run = [&](bool adaptive, double seconds) {
    auto dev = open_devices(DeviceChoice{}, clock);
    EXPECT_TRUE(dev.ok());
    const SessionDevices sd = dev->session_devices();
    SessionOptions opt = test_support::headless_options(seconds, 640, 480);
    opt.render_hz = 400;
    opt.adaptive = adaptive;
    std::atomic<bool> stop{false};
    auto r = run_session(demo_scene(), sd, opt, clock, stop);
    EXPECT_TRUE(r.ok());
    return r.ok() ? std::move(r).value() : SessionReport{};
  };
  // Long enough for the controller to have frames to act on: 2 s, longer where this machine draws
  // fewer than 20 frames in that (a sanitizer build beside other work; 16 s at most).
  SessionReport on = run(true, 2.0);
  for (double seconds = 4.0; on.frames <= 20 && on.render_error.empty() && seconds <= 16.0; seconds *= 2)
    on = run(true, seconds);
  ASSERT_TRUE(on.render_error.empty()) << on.render_error;
  ASSERT_GT(on.frames, 20u);
  EXPECT_TRUE(on.adaptive.enabled);
  EXPECT_TRUE(on.adaptive.lod_error_px > 0.5 || on.adaptive.min_resolution_scale < 1.0)
      << "lod " << on.adaptive.lod_error_px << " px, scale " << on.adaptive.min_resolution_scale;
  EXPECT_GT(on.adaptive.max_paying_error_px, 0.0);
  EXPECT_GE(on.adaptive.min_resolution_scale, 0.5) << "never below the controller's floor";
  EXPECT_GT(on.render_work_ns.count(), 20u);
  const SessionReport off = run(false, 2.0);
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
  const std::int64_t t_call = clock.now_ns();
  auto r = run_session(demo_scene(), dev->session_devices(), opt, clock, stop);
  const double call_s = test_support::seconds_since(clock, t_call);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->render_error.empty()) << r->render_error;
  // (Not more than the periods of the time the session took: none counted twice.)
  const double periods = opt.duration_s * opt.render_hz;
  std::printf("%llu frames + %llu dropped in a %.2f s session\n", static_cast<unsigned long long>(r->frames),
              static_cast<unsigned long long>(r->dropped_frames), call_s);
  test_support::expect_every_period_accounted(r->frames, r->dropped_frames, opt.duration_s, call_s, opt.render_hz);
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
  opt.width = 0;                                                     // no framebuffer to be had
  SessionDevices sd = dev->session_devices();
  bool haptic_started = false;
  sd.on_start = [&haptic_started] { haptic_started = true; };  // called just before the haptic loop starts
  std::atomic<bool> stop{false}, over{false};
  // A session that waited for a stop gets one, in the end, from this thread (rather than hang).
  std::thread last_resort([&] {
    for (int i = 0; i < 6000 && !over.load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    stop.store(true);
  });
  auto r = run_session(demo_scene(), sd, opt, clock, stop);
  const bool stopped = stop.load();
  over.store(true);
  last_resort.join();
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message.rfind("render: ", 0), 0u) << r.error().message;
  EXPECT_EQ(r.error().code, ErrorCode::unavailable);
  EXPECT_FALSE(stopped) << "it waited for a stop that never comes";
  EXPECT_FALSE(haptic_started) << "the haptic loop drove the device with nothing on screen";
}

TEST(Session, StopFlagEndsAnOpenEndedSession) {
  Clock& clock = MonotonicClock::instance();
  auto dev = open_devices(DeviceChoice{}, clock);
  ASSERT_TRUE(dev.ok());
  SessionDevices sd;
  sd.force = dev->force.get();
  sd.mapping = dev->mapping;
  SessionOptions opt = test_support::headless_options(0);  // until stopped
  std::atomic<bool> stop{false}, started{false};
  opt.on_loops_started = [&started] { started.store(true); };
  std::int64_t t_stop = 0;
  std::thread stopper([&] {
    // Once both loops run (however long start-up took), let them run 300 ms, then Ctrl-C.
    for (int i = 0; i < 6000 && !started.load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    t_stop = clock.now_ns();
    stop.store(true);
  });
  auto r = run_session(demo_scene(), sd, opt, clock, stop);
  const std::int64_t t_end = clock.now_ns();
  stopper.join();
  ASSERT_TRUE(started.load()) << "the loops never started";
  ASSERT_TRUE(r.ok());
  // Ending takes a few milliseconds (the supervisor looks every 5 ms); a session that did not see
  // the flag would never end.
  EXPECT_LT(t_end - t_stop, 5'000'000'000) << "the stop flag ended the run";
  EXPECT_GT(r->haptic.ticks, 0u);
  EXPECT_GE(r->haptic.ticks + r->haptic.missed, 250u) << "the loop ran the 300 ms before the stop";
}

// A scene with a rigid body adds a third loop: the physics thread steps the demo's sphere (a body
// here, resting on the floor) while the simulated hand presses on it. Under TSan the three share
// only triple buffers.
TEST(Session, RigidBodiesStepOnTheirOwnThreadBesideBothLoops) {
  Clock& clock = MonotonicClock::instance();
  auto dev = open_devices(DeviceChoice{}, clock);
  ASSERT_TRUE(dev.ok()) << dev.error().message;
  SessionDevices sd;
  sd.force = dev->force.get();
  sd.mapping = dev->mapping;
  sd.on_start = dev->on_start;
  Scene scene = demo_scene();
  scene.objects[1].dynamics = Dynamics{0.5, 0.0, 0.5, BodyShape::sphere};
  SessionOptions opt = test_support::headless_options(2.0, 64, 48);
  std::atomic<bool> stop{false};
  const std::int64_t t_call = clock.now_ns();
  auto r = run_session(scene, sd, opt, clock, stop);
  const double call_s = test_support::seconds_since(clock, t_call);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->bodies, 1u);
  test_support::expect_every_period_accounted(r->physics.ticks, r->physics.missed, opt.duration_s, call_s,
                                              opt.haptic_hz);
  test_support::expect_every_period_accounted(r->haptic.ticks, r->haptic.missed, opt.duration_s, call_s, opt.haptic_hz);
  EXPECT_EQ(r->physics_pushes_dropped, 0u);
  EXPECT_LE(r->max_force_n, r->max_force_limit_n);
  // A static scene starts no physics thread.
  auto still = run_session(demo_scene(), sd, test_support::headless_options(0.3, 64, 48), clock, stop);
  ASSERT_TRUE(still.ok());
  EXPECT_EQ(still->bodies, 0u);
  EXPECT_EQ(still->physics.ticks, 0u);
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
  EXPECT_EQ(r.error().code, ErrorCode::not_found);
  EXPECT_EQ(r.error().message.rfind("/proc/tactus-no-such-dir/trace.csv: ", 0), 0u) << r.error().message;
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
  const std::int64_t t_call = clock.now_ns();
  auto r = run_session(demo_scene(), sd, opt, clock, stop);
  const double call_s = test_support::seconds_since(clock, t_call);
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
  test_support::expect_every_period_accounted(r->haptic.ticks, r->haptic.missed, opt.duration_s, call_s, opt.haptic_hz);
}

}  // namespace
TEST(Devices, ChoicesThatCannotBeOpenedSayWhyWithTheirCode) {
  auto& clock = MonotonicClock::instance();
  DeviceChoice glove;
  glove.glove = "spacemouse";
  auto a = open_devices(glove, clock);
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.error().code, ErrorCode::invalid_argument);
  DeviceChoice falcon;
  falcon.force = "falcon";  // a real Falcon without its firmware image
  auto b = open_devices(falcon, clock);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.error().code, ErrorCode::invalid_argument);
  DeviceChoice latency;
  latency.force = "evdev:/dev/input/tactus-no-such-event";
  latency.inject_latency_ns = 1'000'000;  // injected latency is for the simulated device only
  auto c = open_devices(latency, clock);
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.error().code, ErrorCode::invalid_argument);
}

}  // namespace tactus::runtime
