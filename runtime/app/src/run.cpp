// app::run: the devices, the stage and the session, with the application thread started once both
// loops run and joined once they stopped.
#include "tactus/app/run.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <string>
#include <thread>
#include <utility>

#include "tactus/core/clock.hpp"
#include "tactus/runtime/devices.hpp"
#include "tactus/runtime/signals.hpp"

namespace tactus::app {
namespace {

/// The application thread: on_start, then a frame every render period on the session's clock (a
/// frame that overran is followed by the next at once, never by a burst), until `done`.
class AppThread {
 public:
  AppThread(Application& app, Stage& stage, Clock& clock, double rate_hz)
      : app_(app), stage_(stage), clock_(clock), period_ns_(static_cast<std::int64_t>(1e9 / rate_hz)) {}
  AppThread(const AppThread&) = delete;
  AppThread& operator=(const AppThread&) = delete;
  ~AppThread() { join(); }

  void start() {
    thread_ = std::thread([this] { loop(); });
  }
  void join() {
    done_.store(true, std::memory_order_release);
    if (thread_.joinable()) thread_.join();
  }
  [[nodiscard]] std::uint64_t frames() const noexcept { return frames_; }
  [[nodiscard]] const std::string& error() const noexcept { return error_; }

 private:
  void loop() {
    try {
      stage_.start(app_);
      std::int64_t last = clock_.now_ns();
      std::int64_t next = last + period_ns_;
      while (!done_.load(std::memory_order_acquire)) {
        clock_.sleep_until_ns(next);
        if (done_.load(std::memory_order_acquire)) break;
        const std::int64_t now = clock_.now_ns();
        stage_.frame(app_, static_cast<double>(now - last) * 1e-9);
        ++frames_;
        last = now;
        next = std::max(next + period_ns_, clock_.now_ns());
      }
    } catch (const std::exception& e) {
      error_ = e.what();
      stage_.world().request_stop();
    } catch (...) {
      error_ = "an exception that is not a std::exception";
      stage_.world().request_stop();
    }
  }

  Application& app_;
  Stage& stage_;
  Clock& clock_;
  std::int64_t period_ns_;
  std::atomic<bool> done_{false};
  std::uint64_t frames_ = 0;
  std::string error_;
  std::thread thread_;
};

}  // namespace

Result<RunReport> run(Application& app, const SessionOptions& options) {
  if (options.scene.empty()) return run(app, demo_scene(), options);
  auto scene = load_scene(options.scene);
  if (!scene) return scene.error();
  return run(app, *scene, options);
}

Result<RunReport> run(Application& app, const Scene& scene, const SessionOptions& options) {
  if (!(options.render_hz >= 1.0 && options.render_hz <= 500.0))
    return Error{"application: render rate must be in [1, 500] Hz", ErrorCode::invalid_argument};
  Clock& clock = MonotonicClock::instance();
  runtime::DeviceChoice choice;
  choice.force = options.force_device;
  choice.glove = options.glove;
  choice.cancel = options.stop;
  choice.sim_hand = scene.devices.sim_hand;
  choice.sim_glove = scene.devices.sim_glove;
  // With stop_on_signals the handlers are in before the devices open: Ctrl-C during a Falcon's
  // firmware load ends the open, as in a session.
  if (options.stop_on_signals) (void)runtime::install_stop_signals();
  auto dev = runtime::open_devices(choice, clock);
  if (!dev) return dev.error();
  StageOptions so = options.stage;
  so.device = dev->force->info();
  auto stage = Stage::create(scene, so);
  if (!stage) return stage.error();

  runtime::SessionOptions ro;
  ro.duration_s = options.duration_s;
  ro.haptic_hz = options.haptic_hz;
  ro.render_hz = options.render_hz;
  ro.realtime = options.realtime;
  ro.display = options.headless ? runtime::DisplayMode::headless : runtime::DisplayMode::automatic;
  ro.width = options.width;
  ro.height = options.height;
  ro.out_dir = options.out_dir;
  ro.tick_hook = stage->get();
  ro.frame_hook = stage->get();
  AppThread thread(app, **stage, clock, options.render_hz);
  ro.on_loops_started = [&thread] { thread.start(); };
  if (options.stop_on_signals || options.stop != nullptr) {
    // The supervisor looks every ~5 ms: a signal or the caller's flag ends the session even while
    // on_frame is busy.
    const std::atomic<bool>* signalled = options.stop_on_signals ? &runtime::install_stop_signals() : nullptr;
    ro.on_supervise = [signalled, asked = options.stop, &world = (*stage)->world()](std::int64_t) {
      const bool by_signal = signalled != nullptr && signalled->load(std::memory_order_acquire);
      const bool by_caller = asked != nullptr && asked->load(std::memory_order_acquire);
      if (by_signal || by_caller) world.request_stop();
    };
  }

  auto session = runtime::run_session((*stage)->scene(), dev->session_devices(), ro, clock, (*stage)->stop_flag());
  thread.join();
  if (!thread.error().empty()) return Error{"application: " + thread.error(), ErrorCode::unknown};
  if (!session) return session.error();
  RunReport report;
  report.session = std::move(session).value();
  report.app_frames = thread.frames();
  report.haptic_edits_sent = (*stage)->world().haptic_edits_sent();
  report.edits_refused = (*stage)->world().edits_refused();
  report.events_lost = (*stage)->events_lost();
  const auto rows = (*stage)->world().recorder().rows();
  report.recorded.assign(rows.begin(), rows.end());
  return report;
}

}  // namespace tactus::app
