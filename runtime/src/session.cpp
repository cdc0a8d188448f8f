#include "tactus/runtime/session.hpp"

#include "tactus/runtime/haptic_pipeline.hpp"
#include "tactus/runtime/report.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <new>
#include <string>
#include <thread>

#include "fault_injection.hpp"
#include "hud.hpp"
#include "render_loop.hpp"
#include "tactus/core/snapshot.hpp"
#include "tactus/core/spsc_ring.hpp"
#include "tactus/core/triple_buffer.hpp"
#include "tactus/haptics/world.hpp"
#include "truth_recorder.hpp"

namespace tactus::runtime {
namespace {

/// Records kept of a loop running `per_s` times a second: the first `tick_log_s` seconds, no
/// more than the run's duration with room for its end.
std::size_t log_capacity(const SessionOptions& opt, double per_s) {
  double seconds = opt.tick_log_s;
  if (opt.duration_s > 0) seconds = std::min(seconds, opt.duration_s * 1.2 + 1.0);
  return static_cast<std::size_t>(std::ceil(seconds * per_s)) + 64;
}

Status check_request(const SessionDevices& devices, const SessionOptions& opt) {
  if (devices.force == nullptr) return Error{"no force device", ErrorCode::internal};
  if (!(opt.haptic_hz >= 100.0 && opt.haptic_hz <= 20000.0))
    return Error{"haptic rate must be in [100, 20000] Hz", ErrorCode::invalid_argument};
  if (!(opt.render_hz >= 1.0 && opt.render_hz <= 500.0))
    return Error{"render rate must be in [1, 500] Hz", ErrorCode::invalid_argument};
  if (opt.record_ticks && !(opt.tick_log_s >= 1.0 && opt.tick_log_s <= 3600.0))
    return Error{"the tick log must keep between 1 and 3600 s", ErrorCode::invalid_argument};
  return Ok{};
}

/// One run of the two loops: run_session's steps, in order, over the state they share. The haptic
/// pipeline, the buffers and the trace outlive both loops' threads. The force device is driven only
/// through the pipeline's LimitedForceOutput: the session keeps no other way to it.
class Session {
 public:
  Session(const Scene& scene, const SessionOptions& opt, Clock& clock, const std::atomic<bool>& stop)
      : scene_(scene), opt_(opt), clock_(clock), stop_(stop) {}
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  ~Session() {
    if (haptic_thread_) haptic_thread_->stop();
    if (render_thread_.joinable()) {
      shared_.stop.store(true, std::memory_order_release);
      render_thread_.join();
    }
  }

  [[nodiscard]] Result<SessionReport> run(SessionDevices devices) {
    if (auto st = build_pipeline(devices); !st) return st.error();
    reconnect_ = std::move(devices.reconnect);
    on_start_ = std::move(devices.on_start);
    if (auto st = open_trace(); !st) return st.error();
    if (auto st = start_render(); !st) return st.error();
    start_haptics();
    supervise();
    stop_loops();
    return assemble_report();
  }

 private:
  [[nodiscard]] Status build_pipeline(const SessionDevices& devices);
  [[nodiscard]] ForceDevice& driven_device(ForceDevice& device);
  [[nodiscard]] Status open_trace();
  [[nodiscard]] Status start_render();
  void start_haptics();
  void supervise();
  void stop_loops();
  void drain_trace();
  [[nodiscard]] SessionReport assemble_report();
  void add_render_figures(SessionReport& report);
  void add_haptic_figures(SessionReport& report) const;

  const Scene& scene_;
  const SessionOptions& opt_;
  Clock& clock_;
  const std::atomic<bool>& stop_;
  std::function<bool(const std::function<bool()>& cancelled)> reconnect_;  // SessionDevices::reconnect
  std::function<void()> on_start_;                                         // SessionDevices::on_start
  TripleBuffer<Snapshot> to_render_, to_supervisor_;
  TripleBuffer<ObjectPoses> poses_;  // moving objects' poses, haptic thread → render loop
  SessionReport report_;
  std::optional<OverrunInjectingDevice> overrun_device_;  // SessionFaults::haptic_overrun_ms
  std::optional<TruthRecorder> truth_;                    // a simulated device's ground truth
  std::optional<HapticPipeline> pipeline_;
  std::optional<TickCsvWriter> trace_;
  std::unique_ptr<SpscRing<TickRecord>> trace_ring_;
  RenderShared shared_;
  RenderResult render_;
  std::thread render_thread_;
  std::optional<CpuLatencyHold> cpu_latency_;
  std::optional<PeriodicThread> haptic_thread_;
  // Rigid bodies (a scene with dynamics of a mass): Bullet on a thread of its own, linked to the
  // haptic thread by two triple buffers (docs/physics.md).
  std::optional<physics::PhysicsWorld> physics_;
  std::unique_ptr<physics::BodyLink> link_;
  std::optional<BodyCoupling> bodies_;
  std::optional<PeriodicThread> physics_thread_;
};

/// The haptic world, the tick log (preallocated: a tick never allocates, ticks past it are not
/// recorded) and the pipeline over them, with the devices' observers and the glove.
Status Session::build_pipeline(const SessionDevices& devices) {
  haptics::WorldOptions wo;
  wo.device = devices.force->info();
  wo.rate_hz = opt_.haptic_hz;
  wo.rigid_bodies = physics::PhysicsWorld::needed(scene_);
  if (wo.rigid_bodies) {
    physics::PhysicsOptions po;
    po.dt_s = 1.0 / opt_.haptic_hz;
    auto pw = physics::PhysicsWorld::build(scene_, po);
    if (!pw) return Error{"physics world: " + pw.error().message, pw.error().code};
    physics_.emplace(std::move(pw).value());
    link_ = std::make_unique<physics::BodyLink>();
  }
  auto world = haptics::HapticWorld::build(scene_, wo);
  if (!world) return Error{"haptic world: " + world.error().message, world.error().code};
  if (opt_.record_ticks) {
    const std::size_t n = log_capacity(opt_, opt_.haptic_hz);
    try {
      report_.ticks.reserve(n);
    } catch (const std::bad_alloc&) {
      return Error{"cannot keep " + std::to_string(n) + " ticks (" + std::to_string(n * sizeof(TickRecord) >> 20) +
                       " MiB) in memory: keep fewer seconds of them",
                   ErrorCode::out_of_range};
    }
  }
  const HapticPipelineConfig config{
      .dt_s = 1.0 / opt_.haptic_hz, .watchdog_ns = opt_.watchdog_ns, .mapping = devices.mapping};
  auto& pipeline = pipeline_.emplace(std::move(world).value(), LimitedForceOutput(driven_device(*devices.force)),
                                     clock_, config, to_render_, to_supervisor_);
  auto effects = haptics::HapticEffects::build(scene_, pipeline.world());
  if (!effects) return Error{"haptic effects: " + effects.error().message, effects.error().code};
  pipeline.set_effects(std::move(effects).value());
  pipeline.record_to(opt_.record_ticks ? &report_.ticks : nullptr);
  if (pipeline.world().moving_object_count() > 0) pipeline.publish_poses_to(&poses_);
  if (physics_) pipeline.attach_bodies(&bodies_.emplace(scene_, *physics_, *link_));
  if (devices.truth) pipeline.observe_records(&truth_.emplace(*devices.force, devices.mapping, devices.truth));
  // A glove's driver reads it on its own I/O thread and publishes through its own triple buffer;
  // the haptic loop is that buffer's one reader and passes the pose on in its snapshots.
  pipeline.attach_glove(devices.glove);
  pipeline.attach_hook(opt_.tick_hook);
  if (devices.glove && devices.finger_servos) {
    // Fingertip proxies only for a glove with servos (a scene's other gloves cost nothing here).
    auto ff = FingerForces::build(scene_, wo);
    if (!ff) return Error{"haptic world: " + ff.error().message, ff.error().code};
    pipeline.attach_finger_servos(std::move(ff).value(), LimitedFingerOutput(*devices.finger_servos));
  }
  return Ok{};
}

/// The device the pipeline drives: `device`, behind the overrun fault when the options ask for it.
ForceDevice& Session::driven_device(ForceDevice& device) {
  const SessionFaults& faults = opt_.faults;
  if (!(faults.haptic_overrun_ms > 0)) return device;
  const auto after_ns = static_cast<std::int64_t>(std::llround(std::max(0.0, faults.haptic_overrun_at_s) * 1e9));
  const auto overrun_ns = static_cast<std::int64_t>(std::llround(faults.haptic_overrun_ms * 1e6));
  return overrun_device_.emplace(device, clock_, after_ns, overrun_ns);
}

/// A streamed trace: opened before the loops start (a path that cannot be written fails the
/// session here), fed through a ring of 32 s of ticks.
Status Session::open_trace() {
  if (opt_.trace_path.empty()) return Ok{};
  auto writer = TickCsvWriter::open(opt_.trace_path);
  if (!writer) return writer.error();
  trace_.emplace(std::move(writer).value());
  trace_ring_ = std::make_unique<SpscRing<TickRecord>>(15);
  pipeline_->stream_to(trace_ring_.get());
  return Ok{};
}

void Session::drain_trace() {
  if (!trace_) return;
  TickRecord rec{};
  while (trace_ring_->pop(rec)) trace_->write(rec);
}

/// No picture, no session: a display or GL context that cannot be had ends it here, before the
/// haptic loop drives the device (an open-ended run would otherwise push forces until Ctrl-C with
/// nothing on screen).
Status Session::start_render() {
  const RenderLoopSetup setup{.scene = scene_,
                              .options = opt_,
                              .clock = clock_,
                              .from_haptics = to_render_,
                              .draw_hand = pipeline_->has_glove(),
                              .proxy_radius_m = pipeline_->world().proxy_radius_m(),
                              .frame_log_capacity = opt_.record_ticks ? log_capacity(opt_, opt_.render_hz * 1.5) : 0,
                              .poses = pipeline_->world().moving_object_count() > 0 ? &poses_ : nullptr};
  render_thread_ = std::thread([this, setup] {
    RenderLoop loop(setup, shared_, render_);
    loop.run();
  });
  while (!shared_.ready.load(std::memory_order_acquire)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (render_.error.empty()) return Ok{};
  render_thread_.join();
  if (trace_) trace_->discard();
  return Error{"render: " + render_.error, ErrorCode::unavailable};
}

void Session::start_haptics() {
  PeriodicConfig pc;
  pc.period_ns = static_cast<std::int64_t>(std::llround(1e9 / opt_.haptic_hz));
  pc.spin_ns = opt_.spin_ns;
  pc.realtime = opt_.realtime;
  // Real-time runs keep the CPUs out of deep idle states for the session (both loops wake from
  // sleep every period; a deep C-state's exit would add to every wake-up).
  if (opt_.realtime.hold_cpu_latency) cpu_latency_.emplace(0);
  report_.cpu_latency = cpu_latency_ ? cpu_latency_->state() : "not requested";
  if (physics_) {
    // Not real-time: Bullet may allocate in a step, and a late step only delays the bodies (the
    // haptic tick uses the newest poses it has and never waits).
    PeriodicConfig ppc;
    ppc.period_ns = pc.period_ns;
    ppc.realtime =
        RealtimeRequest{.fifo = false, .priority = 0, .lock_memory = false, .cpu = -1, .hold_cpu_latency = false};
    physics_thread_.emplace(clock_, ppc)
        .start([this, first = std::int64_t{-1}](std::int64_t, std::uint64_t i, std::int64_t deadline) mutable {
          if (first < 0) first = deadline;
          const double t =
              deadline > 0 ? static_cast<double>(deadline - first) * 1e-9 : static_cast<double>(i) / opt_.haptic_hz;
          physics_->step_linked(*link_, t);
        });
  }
  auto& haptic_thread = haptic_thread_.emplace(clock_, pc);
  haptic_thread.start(
      [hs = &*pipeline_](std::int64_t now, std::uint64_t i, std::int64_t deadline) { hs->tick(now, i, deadline); });
  // Only now, with the loop ticking: the thread's real-time setup (mlockall faults in every page)
  // can take most of a second on a loaded machine, and a scripted hand started before it would
  // reach into an object before the first tick places the proxy, which then starts inside.
  if (on_start_) on_start_();
  // A pinned haptic thread gets its CPU to itself within the process: every other thread (this
  // one, the render loop and the GL driver's workers it started, device I/O threads) moves to the
  // other CPUs. Those still running get their masks back when the session ends.
  if (opt_.on_loops_started) opt_.on_loops_started();
  if (haptic_thread.grant().pinned_cpu >= 0)
    report_.isolation = keep_other_threads_off(haptic_thread.grant().pinned_cpu, haptic_thread.grant().tid);
}

/// The supervisor, on the calling thread: drains the trace, reconnects a lost device, shows the
/// status line and runs the options' hook, every 5 ms until the session ends.
void Session::supervise() {
  const std::int64_t t_start = clock_.now_ns();
  const auto end_ns = opt_.duration_s > 0 ? t_start + static_cast<std::int64_t>(opt_.duration_s * 1e9) : INT64_MAX;
  std::int64_t next_status = t_start + kStatusPeriodNs;
  StatusMeter meter(t_start);
  std::int64_t next_reconnect = 0;
  // The session ends on Ctrl-C, at its duration or when the window closes; a reconnect in progress
  // (a firmware load, arms waiting to be homed) gives up then rather than hold the session open.
  const std::function<bool()> ending = [&] {
    return stop_.load(std::memory_order_acquire) || clock_.now_ns() >= end_ns ||
           shared_.window_closed.load(std::memory_order_acquire);
  };
  while (!ending()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    drain_trace();
    const Snapshot& s = to_supervisor_.read();
    const std::int64_t now = clock_.now_ns();
    if ((s.device_state == DeviceState::lost || s.device_state == DeviceState::error) && reconnect_ &&
        now >= next_reconnect) {
      reconnect_(ending);
      next_reconnect = now + 200'000'000;
    }
    if (opt_.status_line && now >= next_status) {
      opt_.status_line(format_status_line(meter.next(now, s, shared_.frames.load(std::memory_order_relaxed))));
      next_status = now + kStatusPeriodNs;
    }
    if (opt_.on_supervise) opt_.on_supervise(now - t_start);
  }
}

void Session::stop_loops() {
  haptic_thread_->stop();
  // Leave the device with zero force, before anything else (the trace's backlog can wait).
  pipeline_->force_output().zero();
  if (physics_thread_) physics_thread_->stop();
  drain_trace();
  if (trace_) {
    report_.trace_rows = trace_->rows();
    report_.trace_refused = pipeline_->stats().stream_refused;
    if (auto st = trace_->close(); !st) report_.trace_error = st.error().message;
  }
  shared_.stop.store(true, std::memory_order_release);
  render_thread_.join();
  restore_other_threads(report_.isolation);
}

/// The report: the tick log, trace and isolation figures gathered as the session ran, and what the
/// haptic thread, the pipeline and the render loop measured.
SessionReport Session::assemble_report() {
  report_.grant = haptic_thread_->grant();
  report_.haptic = haptic_thread_->stats();
  report_.haptic_hz = report_.haptic.achieved_hz;
  if (physics_thread_) {
    report_.physics = physics_thread_->stats();
    report_.bodies = physics_->body_count();
    report_.physics_speeds_clamped = physics_->stats().speeds_clamped;
    report_.physics_pushes_clamped = physics_->stats().pushes_clamped;
    report_.physics_pushes_dropped = physics_->stats().pushes_dropped;
    report_.grasps = pipeline_->grasp().grasps();
    report_.releases = pipeline_->grasp().releases();
  }
  add_haptic_figures(report_);
  add_render_figures(report_);
  return std::move(report_);
}

void Session::add_haptic_figures(SessionReport& report) const {
  const HapticPipelineStats& hs = pipeline_->stats();
  const LimitedForceOutput& force = pipeline_->force_output();
  report.input_to_force_ns = hs.input_to_force_ns;
  report.limiter_clamped = force.limiter().clamp_count();
  report.limiter_nonfinite = force.limiter().nonfinite_count();
  report.limiter_stale = force.limiter().stale_count();
  report.watchdog_trips = hs.watchdog_trips;
  report.device_lost_ticks = hs.lost_ticks;
  report.max_force_n = hs.max_force_n;
  report.max_force_limit_n = force.info().max_force_n;
  report.finger_servos = pipeline_->drives_finger_servos();
  report.max_finger_force01 = hs.max_finger_force01;
}

void Session::add_render_figures(SessionReport& report) {
  report.render_hz = render_.hz;
  report.render_target_hz = render_.target_hz;
  report.frames = render_.frames;
  report.dropped_frames = render_.dropped;
  report.display = render_.display;
  report.frame_time_ns = render_.frame_time_ns;
  report.motion_to_photon_ns = render_.motion_to_photon_ns;
  report.render_work_ns = render_.render_work_ns;
  report.adaptive = render_.adaptive;
  report.frames_log = std::move(render_.log);
  report.frame_png = render_.png;
  report.render_error = render_.error;
}

}  // namespace

Result<SessionReport> run_session(const Scene& scene, SessionDevices devices, const SessionOptions& opt, Clock& clock,
                                  const std::atomic<bool>& stop) {
  if (auto st = check_request(devices, opt); !st) return st.error();
  Session session(scene, opt, clock, stop);
  return session.run(std::move(devices));
}

}  // namespace tactus::runtime
