#include "tactus/runtime/session.hpp"

#include "tactus/runtime/haptic_pipeline.hpp"
#include "tactus/runtime/report.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <new>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>

#include "tactus/core/periodic.hpp"
#include "tactus/core/snapshot.hpp"
#include "tactus/core/spsc_ring.hpp"
#include "tactus/core/triple_buffer.hpp"
#include "tactus/haptics/limiter.hpp"
#include "tactus/haptics/world.hpp"
#include "tactus/render/adaptive.hpp"
#include "tactus/render/context.hpp"
#include "tactus/render/image.hpp"
#include "tactus/render/renderer.hpp"
#include "tactus/render/text.hpp"

namespace tactus::runtime {
namespace {

/// Records kept of a loop running `per_s` times a second: the first `tick_log_s` seconds, no
/// more than the run's duration with room for its end.
std::size_t log_capacity(const SessionOptions& opt, double per_s) {
  double seconds = opt.tick_log_s;
  if (opt.duration_s > 0) seconds = std::min(seconds, opt.duration_s * 1.2 + 1.0);
  return static_cast<std::size_t>(std::ceil(seconds * per_s)) + 64;
}

const char* state_name_of(DeviceState s) {
  switch (s) {
    case DeviceState::ok: return "ok";
    case DeviceState::stale: return "stale";
    case DeviceState::lost: return "LOST";
    case DeviceState::error: return "ERROR";
  }
  return "?";
}

/// The status line's rates over the interval since the previous call, on the caller's clock: haptic
/// ticks from the snapshot's sequence number, frames from the caller's count. The supervisor (for
/// the terminal) and the render thread (for the window) each keep their own.
class StatusMeter {
 public:
  explicit StatusMeter(std::int64_t t0_ns) noexcept : last_t_ns_(t0_ns) {}
  StatusFigures next(std::int64_t now_ns, const Snapshot& s, std::uint64_t frames) noexcept {
    StatusFigures f;
    const double dt = static_cast<double>(now_ns - last_t_ns_) / 1e9;
    if (dt > 0.0) {
      f.haptic_hz = static_cast<double>(s.seq - last_seq_) / dt;
      f.render_hz = static_cast<double>(frames - last_frames_) / dt;
    }
    f.force_n = norm(s.force_n);
    f.contacts = s.contacts;
    f.device = s.device_state;
    last_t_ns_ = now_ns;
    last_seq_ = s.seq;
    last_frames_ = frames;
    return f;
  }

 private:
  std::int64_t last_t_ns_;
  std::uint64_t last_seq_ = 0, last_frames_ = 0;
};

constexpr std::int64_t kStatusPeriodNs = 500'000'000;  // twice a second: fresh, and slow enough to read

struct RenderShared {
  std::atomic<bool> stop{false};
  std::atomic<bool> window_closed{false};
  std::atomic<bool> ready{false};
  std::atomic<std::uint64_t> frames{0};
};

struct RenderResult {
  std::uint64_t frames = 0;
  std::uint64_t dropped = 0;
  double hz = 0.0;
  double target_hz = 0.0;
  std::string display;
  std::string error;
  Histogram frame_time_ns, render_work_ns, motion_to_photon_ns;
  AdaptiveSummary adaptive;
  std::vector<FrameRecord> log;
  std::optional<std::filesystem::path> png;
};

/// The HUD's text colour: white while the device is ok, amber when its data is stale, red when it
/// is lost or failed.
std::array<std::uint8_t, 4> hud_colour(DeviceState s) {
  switch (s) {
    case DeviceState::ok: return {235, 235, 235, 255};
    case DeviceState::stale: return {255, 200, 64, 255};
    case DeviceState::lost:
    case DeviceState::error: return {255, 72, 64, 255};
  }
  return {255, 72, 64, 255};
}

/// The status line as the HUD shows it in a w × h framebuffer: whole where it fits, else broken at
/// its " | " separators into as few lines as fit (a narrow window still shows the device state).
std::string wrap_status(const std::string& line, int w, int h, const render::TextStyle& style) {
  if (render::text_fits(line, w, h, style)) return line;
  static constexpr std::string_view kSep = " | ";
  std::string out, row;
  std::size_t start = 0;
  for (;;) {
    const std::size_t sep = line.find(kSep, start);
    const std::string_view part =
        std::string_view(line).substr(start, sep == std::string::npos ? std::string::npos : sep - start);
    std::string longer = row.empty() ? std::string(part) : row + std::string(kSep) + std::string(part);
    if (!row.empty() && !render::text_fits(longer, w, h, style)) {
      out += row + "\n";
      row = std::string(part);
    } else {
      row = std::move(longer);
    }
    if (sep == std::string::npos) break;
    start = sep + kSep.size();
  }
  return out + row;
}

render::Overlay overlay_from(const Snapshot& snap, double proxy_radius_m) {
  render::Overlay o;
  o.show_proxy = snap.seq > 0;
  o.proxy_m = snap.proxy_position_m;
  o.proxy_radius_m = std::max(proxy_radius_m, 0.002);
  o.show_device = snap.seq > 0;
  o.device_m = snap.device_position_m;
  o.device_lost = snap.device_state != DeviceState::ok;
  return o;
}

void render_loop(const Scene& scene, const SessionOptions& opt, Clock& clock, TripleBuffer<Snapshot>& from_haptics,
                 HandPoseSource* glove, double proxy_radius_m, RenderShared& shared, RenderResult& res) {
  const bool want_window = opt.display == DisplayMode::window ||
                           (opt.display == DisplayMode::automatic && render::Window::display_available());
  std::optional<render::Window> window;
  std::optional<render::HeadlessContext> headless;
  if (want_window) {
    auto w = render::Window::create(opt.width, opt.height, "Tactus", true);
    if (w) {
      window.emplace(std::move(w).value());
      res.display = "window";
    } else if (opt.display == DisplayMode::window) {
      res.error = w.error().message;
    }
  }
  if (!window && res.error.empty()) {
    auto h = render::HeadlessContext::create(opt.width, opt.height);
    if (h) {
      headless.emplace(std::move(h).value());
      res.display = "headless: " + headless->description();
    } else {
      res.error = h.error().message;
    }
  }
  std::optional<render::SceneRenderer> renderer;
  if (res.error.empty()) {
    render::RendererOptions ro;
    ro.shading = opt.shading.value_or(scene.shading);
    auto r = render::SceneRenderer::create(scene, ro);
    if (r) {
      renderer.emplace(std::move(r).value());
    } else {
      res.error = r.error().message;
    }
  }
  // The status line over the scene, in a window only (a headless frame is an image of the scene).
  std::optional<render::TextOverlay> hud;
  if (res.error.empty() && window && opt.hud) {
    auto t = render::TextOverlay::create();
    if (t) {
      hud.emplace(std::move(t).value());
    } else {
      res.error = t.error().message;
    }
  }
  shared.ready.store(true, std::memory_order_release);
  if (!res.error.empty()) return;

  Camera camera = scene.camera;
  const auto period_ns = static_cast<std::int64_t>(1e9 / opt.render_hz);
  PeriodicSchedule schedule(clock.now_ns(), period_ns);
  const std::size_t max_log = opt.record_ticks ? log_capacity(opt, opt.render_hz * 1.5) : 0;
  res.log.reserve(max_log);
  std::int64_t first = -1, last = -1;
  HandPose hand;
  render::Overlay overlay;
  auto draw_frame = [&](const Snapshot& snap, int w, int h) {
    overlay = overlay_from(snap, proxy_radius_m);
    if (glove) {
      hand = snap.hand;  // read on the haptic thread, the glove's one consumer
      overlay.show_hand = snap.glove_ok;
      overlay.hand = hand;
      overlay.hand_m = snap.device_position_m + Vec3{0.0, 0.03, 0.0};
    }
    renderer->draw(camera, w, h, overlay);
  };
  const std::int64_t loop_start = clock.now_ns();
  bool stalled_once = false;
  render::AdaptiveController adaptive({.target_hz = opt.render_hz});
  constexpr int kScaleSteps = 16;
  std::array<std::optional<render::RenderTarget>, kScaleSteps> reduced;  // per resolution step, made on first use
  std::uint64_t holding_frames = 0;
  std::int64_t last_start = -1;
  // A window's vsync holds it to the monitor's refresh where that is slower than render_hz.
  const double refresh_hz = window ? window->refresh_hz() : 0.0;
  const bool refresh_slower = refresh_hz > 0 && refresh_hz < opt.render_hz;
  const std::int64_t window_period_ns = refresh_slower ? static_cast<std::int64_t>(1e9 / refresh_hz) : period_ns;
  res.target_hz = refresh_slower ? refresh_hz : opt.render_hz;
  // The window's status (HUD and title), composed here from what this thread has: the newest
  // snapshot, its own frame count and clock. Rates are refreshed twice a second; a change of device
  // state shows at once (with the rates of the last refresh).
  StatusMeter meter(loop_start);
  StatusFigures shown;
  std::string status_text, hud_text;  // hud_text: status_text wrapped for the window's width
  int hud_w = 0, hud_h = 0;            // the size hud_text was wrapped for
  render::TextStyle hud_style;
  std::int64_t next_status = loop_start + kStatusPeriodNs;
  auto show_status = [&](const StatusFigures& f) {
    shown = f;
    status_text = format_status_line(f);
    hud_w = hud_h = 0;  // wrap again
    hud_style.colour = hud_colour(f.device);
    window->set_title("Tactus \u2014 " + status_text);
  };
  res.adaptive.enabled = opt.adaptive;
  while (!shared.stop.load(std::memory_order_acquire)) {
    if (opt.render_stall_ms > 0 && !stalled_once &&
        clock.now_ns() - loop_start >= static_cast<std::int64_t>(opt.render_stall_at_s * 1e9)) {
      stalled_once = true;
      clock.sleep_until_ns(clock.now_ns() + static_cast<std::int64_t>(opt.render_stall_ms * 1e6));
    }
    if (window) {
      // Vsync paces a window; where the swap does not wait (no vsync, a virtual display) the loop
      // is capped at render_hz instead of spinning: a frame never starts sooner than 0.9 periods
      // after the previous one.
      if (last_start >= 0 && clock.now_ns() - last_start < period_ns * 9 / 10) clock.sleep_until_ns(last_start + period_ns);
      window->poll_events();
      if (window->should_close()) {
        shared.window_closed.store(true, std::memory_order_release);
        break;
      }
      window->update_camera(camera, 1.0 / opt.render_hz);
      if (auto s = window->shading_override()) renderer->set_shading(*s);
      // A frame that starts more than 1.5 frame periods after the previous one dropped the
      // periods in between (a missed vblank): the period is the display's where vsync paces it
      // slower than render_hz.
      if (last_start >= 0) {
        const std::int64_t gap = clock.now_ns() - last_start;
        if (gap > window_period_ns * 3 / 2)
          res.dropped += static_cast<std::uint64_t>((gap + window_period_ns / 2) / window_period_ns - 1);
      }
    } else {
      clock.sleep_until_ns(schedule.deadline_ns());
      (void)schedule.on_wake(clock.now_ns());
    }
    const std::int64_t t0 = clock.now_ns();
    last_start = t0;
    const Snapshot& snap = from_haptics.read();
    if (window) {
      if (t0 >= next_status) {
        show_status(meter.next(t0, snap, res.frames));
        next_status = t0 + kStatusPeriodNs;
      } else if (!status_text.empty() && snap.device_state != shown.device) {
        StatusFigures f = shown;
        f.force_n = norm(snap.force_n);
        f.contacts = snap.contacts;
        f.device = snap.device_state;
        show_status(f);
      }
    }
    const int out_w = window ? window->width() : opt.width;
    const int out_h = window ? window->height() : opt.height;
    const std::uint32_t out_fbo = window ? 0u : headless->target().framebuffer();
    // The adaptive controller's settings for this frame: the LOD error budget, and a reduced
    // render resolution whose image is scaled up into the output (RenderTarget::blit_to).
    // The scale is taken in steps of 1/16 so that a target is made once per step and size, not
    // every frame the controller moves a little.
    const int step = opt.adaptive ? std::clamp(static_cast<int>(std::ceil(adaptive.state().resolution_scale * kScaleSteps - 1e-9)), 1, kScaleSteps)
                                  : kScaleSteps;
    const int draw_w = std::max(1, out_w * step / kScaleSteps);
    const int draw_h = std::max(1, out_h * step / kScaleSteps);
    if (opt.adaptive) renderer->set_lod_error_px(adaptive.state().lod_error_px);
    bool drawn = false;
    if (step < kScaleSteps) {
      auto& small = reduced[static_cast<std::size_t>(step)];
      if (!small || small->width() != draw_w || small->height() != draw_h) {
        small.reset();
        if (auto t = render::RenderTarget::create(draw_w, draw_h)) small.emplace(std::move(t).value());
      }
      if (small) {
        small->bind();
        draw_frame(snap, draw_w, draw_h);
        small->blit_to(out_fbo, out_w, out_h);
        drawn = true;
      }
    }
    if (!drawn) {
      if (window) window->bind(); else headless->bind();
      draw_frame(snap, out_w, out_h);
    }
    // At the output resolution, after any scaled-up blit, so the text stays sharp.
    if (hud) {
      if (hud_w != out_w || hud_h != out_h) {
        hud_text = wrap_status(status_text, out_w, out_h, hud_style);
        hud_w = out_w;
        hud_h = out_h;
      }
      hud->draw(hud_text, out_w, out_h, hud_style);
    }
    // Presented: headless when the GL work is done; a window when the swap is done and the GL
    // work behind it has finished (glFinish after the swap).
    std::int64_t t_drawn = 0;
    if (window) {
      render::finish_gl();
      t_drawn = clock.now_ns();
      window->swap_buffers();
      render::finish_gl();
    } else {
      headless->finish();
      t_drawn = clock.now_ns();
    }
    const std::int64_t t1 = clock.now_ns();
    if (!window) {
      // Dropped: the periods skipped by a late wake-up and those a frame ran past (a renderer
      // slower than the rate asked for drops them every frame).
      schedule.on_tick_done(t1);
      res.dropped = schedule.missed();
    }
    res.frame_time_ns.record(t1 - t0);
    res.render_work_ns.record(t_drawn - t0);
    if (opt.adaptive) {
      // Fed the work time: a window's swap waits for vsync, which is not the renderer's cost.
      const auto& st = adaptive.update(static_cast<double>(t_drawn - t0) * 1e-9, renderer->last_stats().max_projected_error_px);
      holding_frames += st.holding ? 1 : 0;
      res.adaptive.min_resolution_scale = std::min(res.adaptive.min_resolution_scale, st.resolution_scale);
      res.adaptive.max_paying_error_px = std::max(res.adaptive.max_paying_error_px, st.paying_error_px);
    }
    // Motion-to-photon: the age of the sample a frame shows, when it shows the device's motion (not
    // before the first snapshot, not while the device is lost or stale).
    const bool device_ok = snap.device_state == DeviceState::ok;
    if (snap.seq > 0 && device_ok) res.motion_to_photon_ns.record(t1 - snap.t_sample_ns);
    if (res.log.size() < max_log) res.log.push_back(FrameRecord{t0, t1, snap.t_sample_ns, snap.seq, device_ok});
    if (first < 0) first = t1;
    last = t1;
    ++res.frames;
    shared.frames.store(res.frames, std::memory_order_relaxed);
  }
  if (opt.adaptive) {
    const auto& st = adaptive.state();
    res.adaptive.holding_fraction = res.frames ? static_cast<double>(holding_frames) / static_cast<double>(res.frames) : 0.0;
    res.adaptive.lod_error_px = st.lod_error_px;
    res.adaptive.resolution_scale = st.resolution_scale;
    res.adaptive.paying_error_px = st.paying_error_px;
  }
  res.hz = (res.frames > 1 && last > first) ? static_cast<double>(res.frames - 1) * 1e9 / static_cast<double>(last - first) : 0.0;
  // A window whose swap does not wait for a slower monitor (no vsync, a virtual display) ran at
  // the rate asked for: that is the rate it paced itself to.
  if (window && res.target_hz < opt.render_hz && res.hz > res.target_hz * 1.1) res.target_hz = opt.render_hz;
  if (opt.keep_last_frame && !opt.out_dir.empty()) {
    const int w = window ? window->width() : opt.width;
    const int h = window ? window->height() : opt.height;
    if (window) window->bind(); else headless->bind();
    const Snapshot& snap = from_haptics.read();
    draw_frame(snap, w, h);
    if (hud) {
      // The frame as the user saw it, with the status line; a run too short for one refresh gets
      // one over the whole run.
      if (status_text.empty()) show_status(meter.next(clock.now_ns(), snap, res.frames));
      hud->draw(wrap_status(status_text, w, h, hud_style), w, h, hud_style);
    }
    const render::Image img = render::read_framebuffer(w, h);
    const auto path = opt.out_dir / "frame.png";
    if (auto st = render::write_png(path, img); st) {
      res.png = path;
    } else {
      res.error = st.error().message;
    }
  }
}

}  // namespace

std::string format_status_line(const StatusFigures& f) {
  char line[256];
  std::snprintf(line, sizeof line, "haptic %6.1f Hz | render %5.1f Hz | force %5.2f N | contacts %u | device %s",
                f.haptic_hz, f.render_hz, f.force_n, f.contacts, state_name_of(f.device));
  return line;
}

Result<SessionReport> run_session(const Scene& scene, SessionDevices devices, const SessionOptions& opt, Clock& clock,
                                  const std::atomic<bool>& stop) {
  if (devices.force == nullptr) return Error{"no force device"};
  if (!(opt.haptic_hz >= 100.0 && opt.haptic_hz <= 20000.0)) return Error{"haptic rate must be in [100, 20000] Hz"};
  if (!(opt.render_hz >= 1.0 && opt.render_hz <= 500.0)) return Error{"render rate must be in [1, 500] Hz"};
  if (opt.record_ticks && !(opt.tick_log_s >= 1.0 && opt.tick_log_s <= 3600.0))
    return Error{"the tick log must keep between 1 and 3600 s"};

  haptics::WorldOptions wo;
  wo.device = devices.force->info();
  wo.rate_hz = opt.haptic_hz;
  auto world = haptics::HapticWorld::build(scene, wo);
  if (!world) return Error{"haptic world: " + world.error().message};

  TripleBuffer<Snapshot> to_render, to_supervisor;
  SessionReport report;
  // The tick log is preallocated (a tick never allocates): ticks past it are not recorded.
  if (opt.record_ticks) {
    const std::size_t n = log_capacity(opt, opt.haptic_hz);
    try {
      report.ticks.reserve(n);
    } catch (const std::bad_alloc&) {
      return Error{"cannot keep " + std::to_string(n) + " ticks (" + std::to_string(n * sizeof(TickRecord) >> 20) +
                   " MiB) in memory: keep fewer seconds of them"};
    }
  }
  HapticPipeline hs(std::move(world).value(), devices.force, devices.mapping, clock, 1.0 / opt.haptic_hz,
                    opt.watchdog_ns, to_render, to_supervisor, opt.record_ticks ? &report.ticks : nullptr);
  hs.truth = devices.truth;
  if (opt.haptic_overrun_ms > 0) {
    hs.overrun_after_ns = static_cast<std::int64_t>(std::llround(std::max(0.0, opt.haptic_overrun_at_s) * 1e9));
    hs.overrun_ns = static_cast<std::int64_t>(std::llround(opt.haptic_overrun_ms * 1e6));
  }
  hs.glove = devices.glove;
  if (devices.glove && devices.finger_servos) {
    // Fingertip proxies only for a glove with servos (a scene's other gloves cost nothing here).
    auto ff = FingerForces::build(scene, wo);
    if (!ff) return Error{"haptic world: " + ff.error().message};
    hs.fingers.emplace(std::move(ff).value());
    hs.finger_servos = devices.finger_servos;
  }
  const double proxy_radius = hs.world.proxy_radius_m();
  // A streamed trace: opened before the loops start (a path that cannot be written fails the
  // session here), fed through a ring of 32 s of ticks.
  std::optional<TickCsvWriter> trace;
  std::unique_ptr<SpscRing<TickRecord>> trace_ring;
  if (!opt.trace_path.empty()) {
    auto w = TickCsvWriter::open(opt.trace_path);
    if (!w) return Error{w.error().message};
    trace.emplace(std::move(w).value());
    trace_ring = std::make_unique<SpscRing<TickRecord>>(15);
    hs.stream = trace_ring.get();
  }
  auto drain_trace = [&] {
    if (!trace) return;
    TickRecord rec{};
    while (trace_ring->pop(rec)) trace->write(rec);
  };

  // A glove's driver reads it on its own I/O thread and publishes through its own triple buffer;
  // the haptic loop is that buffer's one reader and passes the pose on in its snapshots.
  RenderShared shared;
  RenderResult rres;
  std::thread render_thread([&] {
    render_loop(scene, opt, clock, to_render, devices.glove, proxy_radius, shared, rres);
  });
  while (!shared.ready.load(std::memory_order_acquire)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  // No picture, no session: a display or GL context that cannot be had ends it here, before the
  // haptic loop drives the device (an open-ended run would otherwise push forces until Ctrl-C
  // with nothing on screen).
  if (!rres.error.empty()) {
    render_thread.join();
    if (trace) trace->discard();
    return Error{"render: " + rres.error};
  }

  PeriodicConfig pc;
  pc.period_ns = static_cast<std::int64_t>(std::llround(1e9 / opt.haptic_hz));
  pc.spin_ns = opt.spin_ns;
  pc.realtime = opt.realtime;
  // Real-time runs keep the CPUs out of deep idle states for the session (both loops wake from
  // sleep every period; a deep C-state's exit would add to every wake-up).
  std::optional<CpuLatencyHold> cpu_latency;
  if (opt.realtime.hold_cpu_latency) cpu_latency.emplace(0);
  report.cpu_latency = cpu_latency ? cpu_latency->state() : "not requested";
  PeriodicThread haptic_thread(clock, pc);
  if (devices.on_start) devices.on_start();
  haptic_thread.start([&hs](std::int64_t now, std::uint64_t i, std::int64_t deadline) { hs.tick(now, i, deadline); });
  // A pinned haptic thread gets its CPU to itself within the process: every other thread (this
  // one, the render loop and the GL driver's workers it started, device I/O threads) moves to the
  // other CPUs. Those still running get their masks back when the session ends.
  if (opt.on_loops_started) opt.on_loops_started();
  if (haptic_thread.grant().pinned_cpu >= 0)
    report.isolation = keep_other_threads_off(haptic_thread.grant().pinned_cpu, haptic_thread.grant().tid);

  const std::int64_t t_start = clock.now_ns();
  const auto end_ns = opt.duration_s > 0 ? t_start + static_cast<std::int64_t>(opt.duration_s * 1e9) : INT64_MAX;
  std::int64_t next_status = t_start + kStatusPeriodNs;
  StatusMeter meter(t_start);
  std::int64_t next_reconnect = 0;
  // The session ends on Ctrl-C, at its duration or when the window closes; a reconnect in progress
  // (a firmware load, arms waiting to be homed) gives up then rather than hold the session open.
  const std::function<bool()> ending = [&] {
    return stop.load(std::memory_order_acquire) || clock.now_ns() >= end_ns ||
           shared.window_closed.load(std::memory_order_acquire);
  };
  while (!ending()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    drain_trace();
    const Snapshot& s = to_supervisor.read();
    const std::int64_t now = clock.now_ns();
    if ((s.device_state == DeviceState::lost || s.device_state == DeviceState::error) && devices.reconnect &&
        now >= next_reconnect) {
      devices.reconnect(ending);
      next_reconnect = now + 200'000'000;
    }
    if (opt.status_line && now >= next_status) {
      opt.status_line(format_status_line(meter.next(now, s, shared.frames.load(std::memory_order_relaxed))));
      next_status = now + kStatusPeriodNs;
    }
    if (opt.on_supervise) opt.on_supervise(now - t_start);
  }
  haptic_thread.stop();
  // Leave the device with zero force, before anything else (the trace's backlog can wait).
  if (const DeviceState s = devices.force->state(); s == DeviceState::ok || s == DeviceState::stale)
    devices.force->write_force(Vec3{});
  drain_trace();
  if (trace) {
    report.trace_rows = trace->rows();
    report.trace_refused = hs.stream_refused;
    if (auto st = trace->close(); !st) report.trace_error = st.error().message;
  }
  shared.stop.store(true, std::memory_order_release);
  render_thread.join();
  restore_other_threads(report.isolation);

  report.grant = haptic_thread.grant();
  report.haptic = haptic_thread.stats();
  report.haptic_hz = report.haptic.achieved_hz;
  report.render_hz = rres.hz;
  report.render_target_hz = rres.target_hz;
  report.frames = rres.frames;
  report.dropped_frames = rres.dropped;
  report.display = rres.display;
  report.frame_time_ns = rres.frame_time_ns;
  report.motion_to_photon_ns = rres.motion_to_photon_ns;
  report.render_work_ns = rres.render_work_ns;
  report.adaptive = rres.adaptive;
  report.input_to_force_ns = hs.input_to_force_ns;
  report.limiter_clamped = hs.limiter.clamp_count();
  report.limiter_nonfinite = hs.limiter.nonfinite_count();
  report.limiter_stale = hs.limiter.stale_count();
  report.watchdog_trips = hs.watchdog_trips;
  report.device_lost_ticks = hs.lost_ticks;
  report.max_force_n = hs.max_force_n;
  report.max_force_limit_n = devices.force->info().max_force_n;
  report.finger_servos = hs.fingers.has_value();
  report.max_finger_force01 = hs.max_finger_force;
  report.frames_log = std::move(rres.log);
  report.frame_png = rres.png;
  report.render_error = rres.error;
  return report;
}

}  // namespace tactus::runtime
