// A session: the haptic loop on a real-time thread and the render loop on its own thread, over one
// scene, sharing state only through wait-free triple buffers. `tactus run` and `tactus latency` are
// both sessions; they differ in what they report.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tactus/core/clock.hpp"
#include "tactus/core/device.hpp"
#include "tactus/core/result.hpp"
#include "tactus/core/scene.hpp"
#include "tactus/core/stats.hpp"
#include "tactus/runtime/periodic_thread.hpp"
#include "tactus/runtime/rt_thread.hpp"

namespace tactus::render {
class SceneRenderer;
}

namespace tactus::runtime {

class TickHook;  // haptic_pipeline.hpp

/// An application stage's side of the render loop (tactus::app): called on the render thread at
/// the start of every frame, after the moving objects were placed, to change what is drawn and
/// from where: `camera` is the loop's own (in a window the mouse orbits on from what it is set to).
class FrameHook {
 public:
  virtual ~FrameHook() = default;
  virtual void before_frame(render::SceneRenderer& renderer, Camera& camera) noexcept = 0;
};

/// device frame → world frame: world = offset + device (metres, no rotation or scaling, so forces
/// carry over unchanged and the device's stiffness limits keep their meaning).
struct DeviceMapping {
  Vec3 offset_m;
};

enum class DisplayMode { automatic, window, headless };

/// Faults a session injects on purpose (tests, `tactus latency --stall-render / --overrun-haptic`);
/// none by default. They act through decorators of what the loops use (the render loop's frame
/// pacer, the force device): the loops themselves hold no fault code.
struct SessionFaults {
  /// The render loop stalls for `render_stall_ms` once, `render_stall_at_s` after it starts.
  double render_stall_at_s = 0.0;
  double render_stall_ms = 0.0;
  /// One haptic tick, the first woken `haptic_overrun_at_s` or more after the haptic loop starts,
  /// runs `haptic_overrun_ms` longer between reading its sample and writing its force.
  double haptic_overrun_at_s = 0.0;
  double haptic_overrun_ms = 0.0;
};

struct SessionOptions {
  double duration_s = 0.0;  // 0 = until stopped (Ctrl-C / window closed)
  double haptic_hz = 1000.0;
  double render_hz = 60.0;
  std::int64_t spin_ns = 0;  // spin before each haptic deadline
  RealtimeRequest realtime;
  DisplayMode display = DisplayMode::automatic;
  int width = 1280;
  int height = 720;
  std::optional<Shading> shading;  // overrides the scene's
  std::filesystem::path out_dir;   // frame.png is written here when set
  bool keep_last_frame = true;
  std::int64_t watchdog_ns = 5'000'000;  // a tick running longer than this gets its force zeroed
  bool record_ticks = false;             // keep a per-tick (and per-frame) record in memory
  /// With record_ticks: the records of the first `tick_log_s` seconds are kept (preallocated; a
  /// tick never allocates), at most the run's duration (with room for its end).
  double tick_log_s = 600.0;
  /// Stream a per-tick CSV here while the session runs (`tactus run --trace`): the supervisor
  /// thread drains the haptic thread's ring into it every 5 ms, so a run of any length is traced
  /// whole, and the file is complete (renamed into place) when the session ends, Ctrl-C included.
  std::filesystem::path trace_path;
  std::function<void(const std::string&)> status_line;  // called ~2×/s with a human status line
  /// Called on the calling thread once both loops run (before a pinned haptic thread's CPU is
  /// cleared of the process's other threads): `tactus latency --vs-cyclictest` starts cyclictest
  /// here, so that it measures the machine under the same load as the loops.
  std::function<void()> on_loops_started;
  /// Called on the calling (supervisor) thread every ~5 ms while the loops run, with the time since
  /// they started: `tactus latency` pulls a simulated device's cable or garbles its replies here.
  std::function<void(std::int64_t since_start_ns)> on_supervise;
  /// In a window, draw the status line over the scene (top-left, also in the final frame.png); the
  /// window title carries it either way. Headless frames never carry it.
  bool hud = true;
  SessionFaults faults;
  /// Hold render_hz by trading LOD error and render resolution (render::AdaptiveController). Off:
  /// every frame at full resolution with the sub-pixel LOD budget.
  bool adaptive = true;
  /// An application stage attached to the haptic loop (tactus::app): called at the start and the
  /// end of every tick; it must outlive the session. nullptr: the loop calls nothing.
  TickHook* tick_hook = nullptr;
  /// Its render side: called at the start of every frame; nullptr: nothing.
  FrameHook* frame_hook = nullptr;
};

/// What the adaptive controller did over a run.
struct AdaptiveSummary {
  bool enabled = false;
  double holding_fraction = 0.0;  // frames whose smoothed time was within the budget
  double lod_error_px = 0.0;      // at the end of the run
  double resolution_scale = 1.0;  // at the end of the run
  double min_resolution_scale = 1.0;
  double max_paying_error_px = 0.0;  // the largest image error paid, output pixels
  double paying_error_px = 0.0;      // at the end of the run
};

/// One haptic tick as recorded for traces (fixed size, preallocated).
struct TickRecord {
  std::int64_t t_wake_ns;
  std::int64_t t_sample_ns;
  std::int64_t t_force_ns;
  Vec3 device_m;
  Vec3 proxy_m;
  Vec3 force_n;
  std::uint32_t contacts;
  DeviceState state;
  Vec3 true_device_m;              // a simulated device's ground-truth position at the tick (world frame), else 0
  std::int64_t t_deadline_ns = 0;  // the period's deadline the tick woke for (0: not known)
};

struct FrameRecord {
  std::int64_t t_start_ns;
  std::int64_t t_presented_ns;
  std::int64_t t_sample_ns;  // sample timestamp of the snapshot shown
  std::uint64_t snapshot_seq;
  bool device_ok = true;  // the snapshot's device state was ok (else it shows no motion)
};

struct SessionReport {
  RealtimeGrant grant;
  Isolation isolation;              // with a pinned haptic thread: the process's other threads moved off its CPU
  std::uint64_t trace_rows = 0;     // rows the streamed trace got
  std::uint64_t trace_refused = 0;  // ticks its ring had no room for (the writer fell behind)
  std::string trace_error;          // the streamed trace could not be completed
  std::string cpu_latency = "not requested";  // the /dev/cpu_dma_latency request (CpuLatencyHold::state)
  PeriodicStats haptic;
  /// The physics thread's (a scene with rigid bodies; bodies 0 and no ticks otherwise). Its step
  /// time is tick_compute_ns.
  PeriodicStats physics;
  std::size_t bodies = 0;
  std::uint64_t physics_speeds_clamped = 0, physics_pushes_clamped = 0, physics_pushes_dropped = 0;
  std::uint64_t grasps = 0, releases = 0;  // bodies the glove's hand took and let go
  double haptic_hz = 0.0;
  double render_hz = 0.0;
  /// The rate the render loop paced itself to: the rate asked for, or in a window the monitor's
  /// refresh where vsync holds it slower. The frame budgets are its period.
  double render_target_hz = 0.0;
  std::uint64_t frames = 0;
  std::uint64_t dropped_frames = 0;  // render deadlines missed
  std::string display;               // "window", "headless: <EGL description>", or "none: <why>"
  Histogram frame_time_ns;           // start of frame → presented
  Histogram render_work_ns;          // start of frame → drawn (before a window's swap waits for vsync)
  AdaptiveSummary adaptive;
  Histogram motion_to_photon_ns;  // device sample timestamp → frame presented
  Histogram input_to_force_ns;    // device sample timestamp → force written
  std::uint64_t limiter_clamped = 0, limiter_nonfinite = 0, limiter_stale = 0, watchdog_trips = 0;
  std::uint64_t device_lost_ticks = 0;
  double max_force_n = 0.0;
  double max_force_limit_n = 0.0;
  bool finger_servos = false;                                  // a glove with finger servos was driven
  std::array<float, HandPose::kFingers> max_finger_force01{};  // per finger, over the run
  std::vector<TickRecord> ticks;                               // when record_ticks
  std::vector<FrameRecord> frames_log;
  std::optional<std::filesystem::path> frame_png;
  std::string render_error;  // when the render loop could not start
};

/// What drives the session: a force device (real or simulated), optionally a glove.
struct SessionDevices {
  ForceDevice* force = nullptr;                  // required
  HandPoseSource* glove = nullptr;               // optional
  FingerForceActuator* finger_servos = nullptr;  // the glove's finger servos, when it has them
  DeviceMapping mapping;
  /// Called from a supervisor thread when the force device reports lost; may reconnect it. It
  /// asks `cancelled` between its steps and gives up once it says true (the session is ending).
  std::function<bool(const std::function<bool()>& cancelled)> reconnect;
  /// Called once the haptic loop runs, its real-time setup done (starts a simulated device's
  /// script, so that the first tick finds the hand where the script begins).
  std::function<void()> on_start;
  /// A simulated device's ground-truth position (device frame), recorded with each tick so that
  /// `tactus latency` can measure the transport delay; empty for real devices. Called on the haptic
  /// thread only while the device is neither lost nor failed (the haptic thread owns its transport).
  std::function<Vec3()> truth;
};

/// What the status line shows: the terminal line of `tactus run` and the window's HUD and title.
struct StatusFigures {
  double haptic_hz = 0.0;  // haptic ticks per second over the last interval
  double render_hz = 0.0;  // frames per second over the last interval
  double force_n = 0.0;    // |force| sent in the newest snapshot
  std::uint32_t contacts = 0;
  DeviceState device = DeviceState::ok;
};
/// "haptic 1000.0 Hz | render  60.0 Hz | force  0.42 N | contacts 1 | device ok" (LOST, ERROR in
/// capitals): one wording wherever the status is shown; numbers padded so the line keeps its width.
[[nodiscard]] std::string format_status_line(const StatusFigures& f);

/// Runs until options.duration_s elapsed or `stop` is set. Blocking.
[[nodiscard]] Result<SessionReport> run_session(const Scene& scene, SessionDevices devices,
                                                const SessionOptions& options, Clock& clock,
                                                const std::atomic<bool>& stop);

}  // namespace tactus::runtime
