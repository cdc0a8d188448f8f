#include "cli_common.hpp"

#include <cmath>
#include <cstdlib>
#include <string>
#include <string_view>
#include <system_error>

#include "tactus/core/input_file.hpp"
#include "tactus/core/output_file.hpp"

#include "tactus/drivers/opengloves/opengloves.hpp"

namespace tactus::cli {
namespace {

bool is_force_device(const std::string& v) {
  return v == "sim" || v == "falcon" || (v.rfind("evdev:", 0) == 0 && v.size() > 6);
}
bool is_real_glove(const std::string& v) { return v == "5dt" || drivers::parse_opengloves_spec(v).ok(); }
/// The check of a --device or --glove value: empty when good, else what is wrong with it.
std::string glove_problem(const std::string& v, const std::string& expected) {
  if (drivers::names_opengloves(v)) {
    const auto spec = drivers::parse_opengloves_spec(v);
    if (!spec) return spec.error().message;
  }
  return "expected " + expected + ", got '" + v + "'";
}

}  // namespace

Result<NamedDevices> named_devices(const SessionFlags& f) {
  NamedDevices n;
  std::string glove_from;  // which flag named the glove, for the error
  for (const std::string& v : f.devices) {
    if (is_force_device(v)) {
      if (!n.force.empty() && n.force != v)
        return Error{"--device " + n.force + " and --device " + v + " both name a force device; give one",
                     ErrorCode::invalid_argument};
      n.force = v;
    } else if (is_real_glove(v)) {
      if (!n.glove.empty() && n.glove != v)
        return Error{"--device " + n.glove + " and --device " + v + " both name a glove; give one",
                     ErrorCode::invalid_argument};
      n.glove = v;
      glove_from = "--device " + v;
    } else {
      return Error{"unknown device '" + v + "' (expected sim, falcon, evdev:PATH, 5dt, opengloves or opengloves:TTY)",
                   ErrorCode::invalid_argument};
    }
  }
  if (!f.glove.empty()) {
    if (!n.glove.empty() && n.glove != f.glove)
      return Error{glove_from + " and --glove " + f.glove + " both name a glove; give one",
                   ErrorCode::invalid_argument};
    n.glove = f.glove;
  }
  if (f.sim) {
    if (!n.force.empty() && n.force != "sim")
      return Error{"--sim and --device " + n.force + " exclude each other", ErrorCode::invalid_argument};
    if (is_real_glove(n.glove))
      return Error{"--sim and " + (glove_from.empty() ? "--glove " + n.glove : glove_from) +
                       " exclude each other (a simulated glove: --glove sim or sim-opengloves)",
                   ErrorCode::invalid_argument};
  }
  return n;
}

void add_session_flags(CLI::App& sub, SessionFlags& f, double default_duration_s) {
  f.duration_s = default_duration_s;
  sub.add_option("--scene", f.scene, "Scene file (JSON); default: the built-in demo")->check(CLI::ExistingFile);
  sub.add_flag("--sim", f.sim, "Simulated devices (the default when no --device is given)");
  sub.add_option(
         "--device", f.devices,
         "A device, repeatable: force device sim, falcon or evdev:/dev/input/eventN (FF joystick); glove 5dt, "
         "opengloves (found on the USB serial ports) or opengloves:/dev/ttyUSB0, either with ,max=N (the glove's "
         "ANALOG_MAX: 1023 AVR, 4095 ESP32; found from the stream when not given)")
      ->check([](const std::string& v) {
        return is_force_device(v) || is_real_glove(v)
                   ? std::string()
                   : glove_problem(v, "sim, falcon, evdev:PATH, 5dt, opengloves or opengloves:TTY (,max=N)");
      });
  sub.add_option("--glove", f.glove,
                 "Glove: none, sim (simulated 5DT), sim-opengloves (simulated glove with finger servos), 5dt, "
                 "opengloves or opengloves:/dev/ttyUSB0 (default: sim with simulated devices, none with real ones)")
      ->check([](const std::string& v) {
        return v == "none" || v == "sim" || v == "sim-opengloves" || is_real_glove(v)
                   ? std::string()
                   : glove_problem(v, "none, sim, sim-opengloves, 5dt, opengloves or opengloves:TTY (,max=N)");
      });
  sub.add_option("--firmware", f.firmware, "Firmware image for --device falcon")->check(CLI::ExistingFile);
  sub.add_flag("--headless", f.headless, "Render offscreen (EGL) even when a display exists");
  sub.add_flag("--window", f.window, "Require a window");
  sub.add_option("--duration", f.duration_s, "Seconds to run (0 = until Ctrl-C or the window closes)")
      ->check(CLI::Range(0.0, 86400.0));
  sub.add_option("--out", f.out_dir, "Directory for the last frame (frame.png) and reports");
  sub.add_option("--json", f.json, "Write machine-readable results to FILE");
  sub.add_option("--trace", f.trace, "Write a per-tick CSV trace of the haptic loop to FILE");
  sub.add_option("--width", f.width, "Render width in pixels")->check(CLI::Range(16, 8192));
  sub.add_option("--height", f.height, "Render height in pixels")->check(CLI::Range(16, 8192));
  sub.add_option("--shading", f.shading, "wireframe, flat, gouraud or phong (overrides the scene)")
      ->check(CLI::IsMember({"wireframe", "flat", "gouraud", "phong"}));
  sub.add_option("--haptic-hz", f.haptic_hz, "Haptic loop rate")->check(CLI::Range(100.0, 20000.0));
  sub.add_option("--render-hz", f.render_hz, "Render rate (a window follows vsync, capped at this rate)")
      ->check(CLI::Range(1.0, 500.0));
  sub.add_option("--spin-us", f.spin_us, "Busy-wait this many µs before each haptic deadline")
      ->check(CLI::Range(0.0, 500.0));
  sub.add_flag("--no-rt", f.no_rt, "Do not request SCHED_FIFO, mlockall or a CPU wake-up latency of 0 µs");
  sub.add_flag("--no-adaptive", f.no_adaptive,
               "Draw every frame at full resolution and LOD detail instead of holding the render rate");
  sub.add_option("--priority", f.priority, "SCHED_FIFO priority")->check(CLI::Range(1, 99));
  sub.add_option("--cpu", f.cpu, "Pin the haptic thread to this CPU")->check(CLI::Range(0, 1023));
  sub.add_option("--inject-latency", f.inject_latency_ms, "Added transport latency of the simulated device, ms")
      ->check(CLI::Range(0.0, 100.0));
}

void refuse_nonfinite_numbers(CLI::App& app) {
  const CLI::Validator finite(
      [](std::string& text) {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str()) return std::string();  // not a number at all: CLI11's conversion says so
        if (!std::isfinite(v)) return "'" + text + "' is not a finite number";
        if (v < 0.0) return "'" + text + "' is negative";
        return std::string();
      },
      "", "finite");
  for (CLI::Option* opt : app.get_options()) {
    if (opt->get_type_size() != 0 && opt->get_type_name().find("FLOAT") != std::string::npos) opt->check(finite);
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) refuse_nonfinite_numbers(*sub);
}

Result<Scene> load_scene_or_demo(const SessionFlags& f) {
  if (f.scene.empty()) return demo_scene();
  return load_scene(f.scene);
}

Status check_early_output(const std::filesystem::path& path, std::string_view what) {
  if (path.empty()) return Ok{};
  // A missing folder is made when the session writes (as --out DIR is); anything else that cannot
  // be written is refused now, not after the run.
  std::error_code ec;
  const auto parent = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::exists(parent, ec)) return Ok{};
  return check_output_path(path, what);
}

Result<runtime::SessionOptions> session_options(const SessionFlags& f) {
  if (f.headless && f.window) return Error{"--headless and --window exclude each other", ErrorCode::invalid_argument};
  if (auto st = check_early_output(f.json, "--json"); !st) return st.error();
  if (auto st = check_early_output(f.trace, "--trace"); !st) return st.error();
  if (!f.firmware.empty()) {
    if (auto st = check_input_file(f.firmware, InputKind::firmware); !st) return st.error();
  }
  const auto named = named_devices(f);
  if (!named) return Error{named.error().message, named.error().code};
  if (f.inject_latency_ms > 0.0 && !named->force.empty() && named->force != "sim")
    return Error{"--inject-latency applies to the simulated device only", ErrorCode::invalid_argument};
  runtime::SessionOptions o;
  o.duration_s = f.duration_s;
  o.haptic_hz = f.haptic_hz;
  o.render_hz = f.render_hz;
  o.spin_ns = static_cast<std::int64_t>(std::llround(f.spin_us * 1000.0));
  o.realtime.fifo = !f.no_rt;
  o.realtime.lock_memory = !f.no_rt;
  o.realtime.hold_cpu_latency = !f.no_rt;
  o.realtime.priority = f.priority;
  o.realtime.cpu = f.cpu;
  o.display = f.headless ? runtime::DisplayMode::headless
                         : (f.window ? runtime::DisplayMode::window : runtime::DisplayMode::automatic);
  o.width = f.width;
  o.height = f.height;
  if (!f.shading.empty()) o.shading = parse_shading(f.shading);
  o.out_dir = f.out_dir;
  o.record_ticks = !f.trace.empty();
  o.adaptive = !f.no_adaptive;
  return o;
}

runtime::DeviceChoice device_choice(const SessionFlags& f, const Scene& scene) {
  // The command line wins over the scene's "devices"; --sim forces the simulated devices.
  // (session_options has already refused flags that contradict each other.)
  const auto named = named_devices(f);
  const NamedDevices n = named ? *named : NamedDevices{};
  runtime::DeviceChoice c;
  c.force = f.sim ? "sim" : (!n.force.empty() ? n.force : (!scene.devices.force.empty() ? scene.devices.force : "sim"));
  const std::string glove = !n.glove.empty() ? n.glove : scene.devices.glove;
  c.glove = !glove.empty() ? glove : (c.force == "sim" ? "sim" : "none");
  // --sim makes a glove the scene names simulated too.
  if (f.sim && c.glove != "none" && c.glove != "sim-opengloves") c.glove = "sim";
  c.firmware = f.firmware;
  c.sim_hand = scene.devices.sim_hand;
  c.sim_glove = scene.devices.sim_glove;
  c.inject_latency_ns = static_cast<std::int64_t>(std::llround(f.inject_latency_ms * 1e6));
  return c;
}

nlohmann::json device_io_json(const std::vector<runtime::DeviceIoCounts>& io) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& d : io) {
    nlohmann::json c = nlohmann::json::object();
    for (const auto& [name, n] : d.counts) c[name] = n;
    j[d.device] = c;
  }
  return j;
}

std::string device_io_line(const std::vector<runtime::DeviceIoCounts>& io) {
  std::string line;
  for (const auto& d : io) {
    line += (line.empty() ? "" : " | ") + d.device;
    for (std::size_t i = 0; i < d.counts.size(); ++i)
      line += (i == 0 ? " " : ", ") + std::to_string(d.counts[i].second) + " " + d.counts[i].first;
  }
  return line.empty() ? "no counters (the kernel delivers whole events)" : line;
}

}  // namespace tactus::cli
