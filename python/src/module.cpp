// tactus._tactus: the Python binding (docs/python.md). Scenes, sessions with an application whose
// callbacks are Python methods, the World edits, the recorder and replays as numpy arrays, and
// offscreen renders as numpy images. The package tactus/__init__.py wraps it.
//
// Threads: a session runs on a thread of its own with the GIL released; the application's Python
// methods run on the application thread (never the haptic or render thread), which takes the GIL
// for each call. The calling thread waits, looking every 20 ms for Ctrl-C (PyErr_CheckSignals),
// which ends the session cleanly (the force is zeroed) before KeyboardInterrupt is raised.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <variant>
#include <vector>

#include "tactus/app/application.hpp"
#include "tactus/app/recorder.hpp"
#include "tactus/app/run.hpp"
#include "tactus/app/world.hpp"
#include "tactus/core/path_csv.hpp"
#include "tactus/core/scene.hpp"
#include "tactus/haptics/replay.hpp"
#include "tactus/haptics/world.hpp"
#include "tactus/render/offscreen.hpp"
#include "tactus/runtime/body_coupling.hpp"

namespace py = pybind11;

namespace {

using namespace tactus;

/// A tactus::Error on its way to Python, where it becomes tactus.Error with `code` set.
struct ErrorForPython : std::exception {
  explicit ErrorForPython(Error e) : error(std::move(e)) {}
  [[nodiscard]] const char* what() const noexcept override { return error.message.c_str(); }
  Error error;
};

template <class T>
T value_or_raise(Result<T> r) {
  if (!r) throw ErrorForPython(std::move(r).error());
  return std::move(r).value();
}

void ok_or_raise(const Status& st) {
  if (!st) throw ErrorForPython(st.error());
}

py::array_t<double> vec3(const Vec3& v) {
  py::array_t<double> a(3);
  auto m = a.mutable_unchecked<1>();
  m(0) = v.x;
  m(1) = v.y;
  m(2) = v.z;
  return a;
}

Vec3 to_vec3(const std::vector<double>& v, const char* what) {
  if (v.size() != 3) throw ErrorForPython({std::string(what) + ": expected 3 numbers", ErrorCode::invalid_argument});
  return {v[0], v[1], v[2]};
}

/// Columns of `n` rows by 3, filled by `get(i)`.
template <class Get>
py::array_t<double> columns3(std::size_t n, Get get) {
  py::array_t<double> a({static_cast<py::ssize_t>(n), py::ssize_t{3}});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 v = get(i);
    const auto r = static_cast<py::ssize_t>(i);
    m(r, 0) = v.x;
    m(r, 1) = v.y;
    m(r, 2) = v.z;
  }
  return a;
}

py::dict recorded_arrays(std::span<const app::RecordRow> rows) {
  const std::size_t n = rows.size();
  py::array_t<std::uint64_t> tick(static_cast<py::ssize_t>(n));
  py::array_t<double> t(static_cast<py::ssize_t>(n));
  py::array_t<std::uint32_t> contacts(static_cast<py::ssize_t>(n));
  py::array_t<bool> contact(static_cast<py::ssize_t>(n));
  py::array_t<std::int64_t> wake_ns(static_cast<py::ssize_t>(n));
  py::array_t<std::uint64_t> edits_applied(static_cast<py::ssize_t>(n));
  auto mw = wake_ns.mutable_unchecked<1>();
  auto me = edits_applied.mutable_unchecked<1>();
  auto mt = tick.mutable_unchecked<1>();
  auto ms = t.mutable_unchecked<1>();
  auto mc = contacts.mutable_unchecked<1>();
  auto mb = contact.mutable_unchecked<1>();
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = static_cast<py::ssize_t>(i);
    mt(r) = rows[i].tick;
    ms(r) = rows[i].t_s;
    mc(r) = rows[i].contacts;
    mb(r) = rows[i].contact;
    mw(r) = rows[i].wake_ns;
    me(r) = rows[i].edits_applied;
  }
  py::dict d;
  d["tick"] = tick;
  d["t"] = t;
  d["device"] = columns3(n, [&](std::size_t i) { return rows[i].device_m; });
  d["proxy"] = columns3(n, [&](std::size_t i) { return rows[i].proxy_m; });
  d["force"] = columns3(n, [&](std::size_t i) { return rows[i].force_n; });
  d["contacts"] = contacts;
  d["contact"] = contact;
  d["wake_ns"] = wake_ns;
  d["edits_applied"] = edits_applied;
  return d;
}

const char* toucher_name(app::Toucher t) {
  switch (t) {
    case app::Toucher::device:
      return "device";
    case app::Toucher::thumb:
      return "thumb";
    case app::Toucher::index:
      return "index";
    case app::Toucher::middle:
      return "middle";
    case app::Toucher::ring:
      return "ring";
    case app::Toucher::pinky:
      return "pinky";
  }
  return "device";
}

const char* device_state_name(DeviceState s) {
  switch (s) {
    case DeviceState::ok:
      return "ok";
    case DeviceState::stale:
      return "stale";
    case DeviceState::lost:
      return "lost";
    case DeviceState::error:
      return "error";
  }
  return "error";
}

/// The Python side's World: the session's World while it runs, nothing after (a World kept past
/// the session raises tactus.Error with code "cancelled" instead of touching freed memory).
struct WorldHandle {
  app::World* world = nullptr;
  app::World& get() const {
    if (world == nullptr)
      throw ErrorForPython(
          {"the session has ended: a World is valid only inside the application's methods", ErrorCode::cancelled});
    return *world;
  }
  /// An object given by index or by name.
  std::size_t object(const std::variant<std::size_t, std::string>& o) const {
    if (const auto* name = std::get_if<std::string>(&o)) return value_or_raise(get().find(*name));
    return std::get<std::size_t>(o);
  }
};

struct RecorderHandle {
  std::shared_ptr<WorldHandle> world;
  app::Recorder& get() const { return world->get().recorder(); }
};

using ObjectRef = std::variant<std::size_t, std::string>;

/// The C++ application a session runs: each callback calls the Python object's method of the same
/// name, when it has one, holding the GIL. A Python exception is kept, ends the session, and is
/// raised again by run() in the calling thread.
class Bridge final : public app::Application {
 public:
  Bridge(py::object app, std::shared_ptr<WorldHandle> handle)
      : app_(std::move(app)), handle_(std::move(handle)), py_handle_(py::cast(handle_)) {}
  Bridge(const Bridge&) = delete;
  Bridge& operator=(const Bridge&) = delete;
  ~Bridge() override = default;

  void on_start(app::World& world) override {
    handle_->world = &world;
    call("on_start");
  }
  void on_frame(app::World& world, double dt_s) override {
    (void)world;
    call("on_frame", dt_s);
  }
  void on_contact_began(app::World& world, const app::ContactEvent& e) override {
    (void)world;
    call("on_contact_began", e);
  }
  void on_contact_ended(app::World& world, const app::ContactEvent& e) override {
    (void)world;
    call("on_contact_ended", e);
  }
  void on_button_changed(app::World& world, const app::ButtonEvent& e) override {
    (void)world;
    call("on_button_changed", e);
  }
  void on_grasped(app::World& world, const app::GraspEvent& e) override {
    (void)world;
    call("on_grasped", e);
  }
  void on_released(app::World& world, const app::GraspEvent& e) override {
    (void)world;
    call("on_released", e);
  }
  void on_device_lost(app::World& world, const app::DeviceEvent& e) override {
    (void)world;
    call("on_device_lost", e);
  }
  void on_device_found(app::World& world, const app::DeviceEvent& e) override {
    (void)world;
    call("on_device_found", e);
  }

  /// The exception a method raised, if one did (read once the session has ended).
  std::shared_ptr<py::error_already_set> raised() const { return raised_; }

 private:
  template <class... A>
  void call(const char* name, A&&... args) {
    py::gil_scoped_acquire gil;
    if (!py::hasattr(app_, name)) return;
    try {
      app_.attr(name)(py_handle_, std::forward<A>(args)...);
    } catch (py::error_already_set& e) {
      raised_ = std::make_shared<py::error_already_set>(std::move(e));
      throw std::runtime_error(std::string("the application's ") + name + " raised");
    }
  }

  py::object app_;
  std::shared_ptr<WorldHandle> handle_;
  py::object py_handle_;
  std::shared_ptr<py::error_already_set> raised_;
};

py::dict percentiles_us(const Histogram& h) {
  const Percentiles p = h.summary(1000.0);
  py::dict d;
  d["median"] = p.p50;
  d["p99"] = p.p99;
  d["max"] = p.max;
  d["count"] = p.count;
  return d;
}

py::dict report_dict(const app::RunReport& r) {
  const runtime::SessionReport& s = r.session;
  py::dict d;
  d["haptic_hz"] = s.haptic_hz;
  d["render_hz"] = s.render_hz;
  d["ticks"] = s.haptic.ticks;
  d["missed_ticks"] = s.haptic.missed;
  d["overruns"] = s.haptic.overruns;
  d["tick_compute_us"] = percentiles_us(s.haptic.tick_compute_ns);
  d["period_error_us"] = percentiles_us(s.haptic.period_error_ns);
  d["frames"] = s.frames;
  d["dropped_frames"] = s.dropped_frames;
  d["display"] = s.display;
  d["render_error"] = s.render_error;
  d["max_force"] = s.max_force_n;
  d["limiter_clamped"] = s.limiter_clamped;
  d["device_lost_ticks"] = s.device_lost_ticks;
  d["realtime"] = s.grant.fifo;
  d["app_frames"] = r.app_frames;
  d["haptic_edits_sent"] = r.haptic_edits_sent;
  d["edits_refused"] = r.edits_refused;
  d["events_lost"] = r.events_lost;
  d["recorded"] = recorded_arrays(r.recorded);
  if (s.frame_png) d["frame_png"] = *s.frame_png;
  return d;
}

py::dict run_session(const py::object& app, const Scene& scene, const std::string& device, const std::string& glove,
                     bool headless, double duration_s, double haptic_hz, double render_hz, int width, int height,
                     const std::optional<std::filesystem::path>& out_dir, const std::vector<std::string>& movable,
                     std::size_t recorder_ticks, bool realtime) {
  app::SessionOptions o;
  o.force_device = device;
  o.glove = glove;
  o.headless = headless;
  o.duration_s = duration_s;
  o.haptic_hz = haptic_hz;
  o.render_hz = render_hz;
  o.width = width;
  o.height = height;
  if (out_dir) o.out_dir = *out_dir;
  o.stage.movable = movable;
  o.stage.recorder_capacity_ticks = recorder_ticks;
  if (!realtime) {
    o.realtime.fifo = false;
    o.realtime.lock_memory = false;
    o.realtime.hold_cpu_latency = false;
  }
  // Python keeps SIGINT: the wait below turns Ctrl-C into this flag.
  o.stop_on_signals = false;
  std::atomic<bool> stop{false};
  o.stop = &stop;

  auto handle = std::make_shared<WorldHandle>();
  Bridge bridge(app, handle);
  std::optional<Result<app::RunReport>> result;
  std::atomic<bool> done{false};
  bool interrupted = false;
  {
    py::gil_scoped_release release;
    std::thread session([&] {
      result.emplace(app::run(bridge, scene, o));
      done.store(true, std::memory_order_release);
    });
    while (!done.load(std::memory_order_acquire)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      if (interrupted) continue;
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) {  // KeyboardInterrupt (or a handler's exception) is now set
        interrupted = true;
        stop.store(true, std::memory_order_release);
      }
    }
    session.join();
  }
  handle->world = nullptr;
  if (interrupted) throw py::error_already_set();
  if (auto raised = bridge.raised()) {
    raised->restore();
    throw py::error_already_set();
  }
  return report_dict(value_or_raise(std::move(*result)));
}

py::array_t<std::uint8_t> render_image(const Scene& scene, int width, int height,
                                       const std::optional<std::string>& shading, bool blinn, bool stereo, double ipd_m,
                                       double lod_error_px) {
  render::OffscreenJob job;
  job.width = width;
  job.height = height;
  if (shading) {
    job.shading = parse_shading(*shading);
    if (!job.shading)
      throw ErrorForPython({"shading: expected wireframe, flat, gouraud or phong, got \"" + *shading + "\"",
                            ErrorCode::invalid_argument});
  }
  job.blinn = blinn;
  job.stereo = stereo;
  job.ipd_m = ipd_m;
  job.lod_error_px = lod_error_px;
  std::optional<Result<render::OffscreenResult>> frame;
  {
    py::gil_scoped_release release;
    frame.emplace(render::render_offscreen(scene, job));
  }
  render::OffscreenResult f = value_or_raise(std::move(*frame));
  const render::Image& im = f.image;
  py::array_t<std::uint8_t> a(
      {static_cast<py::ssize_t>(im.height), static_cast<py::ssize_t>(im.width), py::ssize_t{4}});
  std::copy(im.rgba.begin(), im.rgba.end(), a.mutable_data());
  return a;
}

/// Most ticks one replay keeps in memory (about 100 bytes each): 5,000 s at 1 kHz.
constexpr std::uint64_t kMaxReplayTicks = 5'000'000;

struct ReplayRows {
  std::vector<haptics::ReplayRow> rows;
  std::atomic<bool> stop{false};
  bool interrupted = false;
};

py::dict replay_path(const Scene& scene, const std::vector<PathPoint>& path, double rate_hz, double max_force_n,
                     double max_speed_m_per_s) {
  if (!(rate_hz >= 1.0 && rate_hz <= 100'000.0))
    throw ErrorForPython({"rate_hz: must be in [1, 100000] Hz", ErrorCode::invalid_argument});
  const std::uint64_t ticks = haptics::replay_tick_count(path, rate_hz);
  if (ticks > kMaxReplayTicks)
    throw ErrorForPython({"path: " + (ticks == UINT64_MAX ? std::string("too many") : std::to_string(ticks)) +
                              " ticks, more than the " + std::to_string(kMaxReplayTicks) + " one replay keeps",
                          ErrorCode::out_of_range});
  auto bodies = value_or_raise(runtime::ReplayBodies::make(scene, rate_hz));
  haptics::WorldOptions wo;
  wo.rate_hz = rate_hz;
  wo.rigid_bodies = bodies != nullptr;
  auto world = value_or_raise(haptics::HapticWorld::build(scene, wo));
  ReplayRows out;
  out.rows.reserve(static_cast<std::size_t>(ticks));
  haptics::ReplayOptions ro;
  ro.max_force_n = max_force_n;
  ro.max_speed_m_per_s = max_speed_m_per_s;
  ro.stop = &out.stop;
  ro.row = [](const haptics::ReplayRow& row, void* user) { static_cast<ReplayRows*>(user)->rows.push_back(row); };
  ro.row_user = &out;
  if (bodies) bodies->attach(ro);
  // Every 20,000 ticks, with the GIL, a look for Ctrl-C.
  ro.progress_every = 20'000;
  ro.progress_user = &out;
  ro.progress = [](std::uint64_t, std::uint64_t, void* user) {
    auto* rows = static_cast<ReplayRows*>(user);
    if (rows->interrupted) return;
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) {
      rows->interrupted = true;
      rows->stop.store(true, std::memory_order_relaxed);
    }
  };
  haptics::ReplaySummary s;
  {
    py::gil_scoped_release release;
    std::ostream no_trace(nullptr);  // the rows are kept as numbers; no text is written
    s = haptics::replay(world, path, rate_hz, no_trace, ro);
  }
  if (out.interrupted) throw py::error_already_set();
  const auto& rows = out.rows;
  const std::size_t n = rows.size();
  py::array_t<double> t(static_cast<py::ssize_t>(n));
  py::array_t<std::uint32_t> contacts(static_cast<py::ssize_t>(n));
  py::array_t<std::int64_t> tick_ns(static_cast<py::ssize_t>(n));
  auto mt = t.mutable_unchecked<1>();
  auto mc = contacts.mutable_unchecked<1>();
  auto mn = tick_ns.mutable_unchecked<1>();
  for (std::size_t i = 0; i < n; ++i) {
    const auto r = static_cast<py::ssize_t>(i);
    mt(r) = rows[i].t_s;
    mc(r) = rows[i].contacts;
    mn(r) = rows[i].tick_ns;
  }
  py::dict d;
  d["t"] = t;
  d["device"] = columns3(n, [&](std::size_t i) { return rows[i].device_m; });
  d["proxy"] = columns3(n, [&](std::size_t i) { return rows[i].proxy_m; });
  d["force"] = columns3(n, [&](std::size_t i) { return rows[i].force_n; });
  d["contacts"] = contacts;
  d["tick_ns"] = tick_ns;
  d["ticks"] = s.ticks;
  d["contact_ticks"] = s.contact_ticks;
  d["max_force"] = s.max_force_n;
  d["over_limit_ticks"] = s.over_limit_ticks;
  d["nonfinite_force_ticks"] = s.nonfinite_force_ticks;
  d["jump_ticks"] = s.jump_ticks;
  py::list names;
  for (const auto& o : world.objects()) names.append(o.name);
  d["objects"] = names;
  return d;
}

/// A path given as rows of (t, x, y, z): written as path CSV text and read back by the same parser
/// as a file, so its checks (finite, strictly increasing t) and their messages are the file's.
std::vector<PathPoint> path_from_rows(const py::array_t<double, py::array::c_style | py::array::forcecast>& a) {
  if (a.ndim() != 2 || a.shape(1) != 4)
    throw ErrorForPython({"path: expected an array of rows (t, x, y, z), shape (N, 4)", ErrorCode::invalid_argument});
  auto v = a.unchecked<2>();
  std::ostringstream csv;
  csv.precision(17);
  csv << "t,x,y,z\n";
  for (py::ssize_t i = 0; i < v.shape(0); ++i)
    csv << v(i, 0) << ',' << v(i, 1) << ',' << v(i, 2) << ',' << v(i, 3) << '\n';
  return value_or_raise(parse_path_csv(csv.str(), "path"));
}

const char* light_type_name(LightType t) {
  switch (t) {
    case LightType::point:
      return "point";
    case LightType::directional:
      return "directional";
    case LightType::spot:
      return "spot";
  }
  return "point";
}

py::dict light_dict(const Light& l) {
  py::dict d;
  d["type"] = light_type_name(l.type);
  d["position"] = vec3(l.position);
  d["direction"] = vec3(l.direction);
  d["intensity"] = vec3({l.intensity.r, l.intensity.g, l.intensity.b});
  d["attenuation"] = vec3({l.attenuation[0], l.attenuation[1], l.attenuation[2]});
  d["inner_cone"] = l.inner_cone_deg;
  d["outer_cone"] = l.outer_cone_deg;
  d["shadows"] = l.shadows;
  return d;
}

py::dict camera_dict(const Camera& c) {
  py::dict d;
  d["position"] = vec3(c.position);
  d["target"] = vec3(c.target);
  d["up"] = vec3(c.up);
  d["fov"] = c.fov_y_deg;
  d["near"] = c.near_m;
  d["far"] = c.far_m;
  return d;
}

using OptVec = std::optional<std::vector<double>>;

py::dict effect_dict(const app::EffectSlot& s) {
  const HapticEffect& e = s.effect;
  py::dict d;
  d["type"] = to_string(e.type);
  d["object"] = s.object;
  d["enabled"] = s.enabled;
  switch (e.type) {
    case EffectType::spring:
      d["point"] = vec3(e.point_m);
      d["axis"] = e.axis ? py::object(vec3(*e.axis)) : py::none();
      d["stiffness"] = e.stiffness_n_per_m;
      d["max_force"] = e.max_force_n;
      break;
    case EffectType::viscous:
      d["damping"] = e.damping_n_s_per_m;
      d["max_force"] = e.max_force_n;
      break;
    case EffectType::constant:
      d["force"] = vec3(e.force_n);
      break;
    case EffectType::vibration:
      d["frequency"] = e.frequency_hz;
      d["amplitude"] = e.amplitude_n;
      d["direction"] = vec3(e.direction);
      break;
    case EffectType::magnet:
      d["stiffness"] = e.stiffness_n_per_m;
      d["max_force"] = e.max_force_n;
      d["distance"] = e.distance_m;
      break;
    case EffectType::stick_slip:
      d["stiffness"] = e.stiffness_n_per_m;
      d["max_force"] = e.max_force_n;
      break;
  }
  return d;
}

/// `base` with the keys of `params` (the scene file's effect keys) applied; "type" picks the type
/// of a new effect. Unknown keys are errors, as in a scene file.
HapticEffect effect_from(const py::dict& params, HapticEffect base) {
  for (const auto& item : params) {
    const std::string key = py::cast<std::string>(item.first);
    const py::handle v = item.second;
    const auto vec = [&] { return to_vec3(py::cast<std::vector<double>>(v), key.c_str()); };
    if (key == "type") {
      const std::string t = py::cast<std::string>(v);
      bool found = false;
      for (const EffectType et : {EffectType::spring, EffectType::viscous, EffectType::constant, EffectType::vibration,
                                  EffectType::magnet, EffectType::stick_slip})
        if (t == to_string(et)) {
          base.type = et;
          found = true;
        }
      if (!found)
        throw ErrorForPython(
            {"effect.type: expected spring, viscous, constant, vibration, magnet or stick_slip, got \"" + t + "\"",
             ErrorCode::invalid_argument});
    } else if (key == "point") {
      base.point_m = vec();
    } else if (key == "axis") {
      base.axis = v.is_none() ? std::nullopt : std::optional<Vec3>(vec());
    } else if (key == "stiffness") {
      base.stiffness_n_per_m = py::cast<double>(v);
    } else if (key == "damping") {
      base.damping_n_s_per_m = py::cast<double>(v);
    } else if (key == "force") {
      base.force_n = vec();
    } else if (key == "frequency") {
      base.frequency_hz = py::cast<double>(v);
    } else if (key == "amplitude") {
      base.amplitude_n = py::cast<double>(v);
    } else if (key == "direction") {
      base.direction = vec();
    } else if (key == "distance") {
      base.distance_m = py::cast<double>(v);
    } else if (key == "max_force") {
      base.max_force_n = py::cast<double>(v);
    } else {
      throw ErrorForPython({"effect." + key + ": not an effect key", ErrorCode::invalid_argument});
    }
  }
  return base;
}

std::vector<std::string> object_names(const Scene& s) {
  std::vector<std::string> names;
  names.reserve(s.objects.size());
  for (const auto& o : s.objects) names.push_back(o.name);
  return names;
}

}  // namespace

PYBIND11_MODULE(_tactus, m) {
  m.doc() = "Tactus: dual-rate haptic + graphics VR runtime (the compiled part of the tactus package)";
  m.attr("__version__") = "0.1.0";

  static py::exception<ErrorForPython> error_type(m, "Error", PyExc_RuntimeError);
  // pybind11 takes a plain function pointer of void(std::exception_ptr): the parameter is by value.
  py::register_exception_translator([](std::exception_ptr p) {  // NOLINT(performance-unnecessary-value-param)
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ErrorForPython& e) {
      py::object instance = py::handle(error_type.ptr())(e.error.message);
      instance.attr("code") = std::string(to_string(e.error.code));
      PyErr_SetObject(error_type.ptr(), instance.ptr());
    }
  });

  py::class_<Scene>(m, "Scene", "A loaded scene (tactus.load_scene, tactus.parse_scene, tactus.demo_scene).")
      .def_property_readonly("object_names", &object_names, "Names of the scene's objects, in index order.")
      .def_property_readonly(
          "touchable",
          [](const Scene& s) {
            std::vector<std::string> names;
            for (const auto& o : s.objects)
              if (o.haptic) names.push_back(o.name);
            return names;
          },
          "Names of the objects that have a haptic block.")
      .def_property_readonly("warnings", [](const Scene& s) { return s.warnings; })
      .def_property_readonly("light_count", [](const Scene& s) { return s.lights.size(); })
      .def("__repr__", [](const Scene& s) {
        return "<tactus.Scene with " + std::to_string(s.objects.size()) + " objects, " +
               std::to_string(s.lights.size()) + " lights>";
      });

  m.def(
      "load_scene", [](const std::filesystem::path& path) { return value_or_raise(load_scene(path)); }, py::arg("path"),
      "Loads a scene file; meshes resolve relative to its folder.");
  m.def(
      "_parse_scene_text",
      [](const std::string& text, const std::filesystem::path& base_dir, const std::string& origin) {
        return value_or_raise(parse_scene(text, base_dir, origin));
      },
      py::arg("text"), py::arg("base_dir"), py::arg("origin"));
  m.def("demo_scene", &demo_scene, "The built-in demo scene: a lit sphere above a floor, both touchable.");

  py::class_<app::ContactEvent>(m, "ContactEvent", "A contact between a proxy and an object began or ended.")
      .def_readonly("object", &app::ContactEvent::object)
      .def_property_readonly("by", [](const app::ContactEvent& e) { return toucher_name(e.by); })
      .def_readonly("tick", &app::ContactEvent::tick)
      .def_readonly("t_ns", &app::ContactEvent::t_ns)
      .def("__repr__", [](const app::ContactEvent& e) {
        return "<tactus.ContactEvent object=" + std::to_string(e.object) + " by=" + toucher_name(e.by) +
               " tick=" + std::to_string(e.tick) + ">";
      });
  py::class_<app::ButtonEvent>(m, "ButtonEvent", "A device's buttons changed (bit masks as the device reports).")
      .def_property_readonly(
          "source",
          [](const app::ButtonEvent& e) { return e.source == app::ButtonSource::glove ? "glove" : "force_device"; })
      .def_readonly("previous", &app::ButtonEvent::previous)
      .def_readonly("current", &app::ButtonEvent::current)
      .def_readonly("tick", &app::ButtonEvent::tick)
      .def_readonly("t_ns", &app::ButtonEvent::t_ns);
  py::class_<app::GraspEvent>(m, "GraspEvent", "The glove's hand took hold of a rigid body or let it go.")
      .def_readonly("object", &app::GraspEvent::object)
      .def_readonly("tick", &app::GraspEvent::tick)
      .def_readonly("t_ns", &app::GraspEvent::t_ns);

  py::class_<app::DeviceEvent>(m, "DeviceEvent", "The force device was lost or found again.")
      .def_readonly("tick", &app::DeviceEvent::tick)
      .def_readonly("t_ns", &app::DeviceEvent::t_ns);

  py::class_<app::HapticState>(m, "HapticState", "What the haptic thread published after its newest tick.")
      .def_readonly("seq", &app::HapticState::seq, "The tick's index + 1; 0 before the first tick.")
      .def_readonly("t_tick_ns", &app::HapticState::t_tick_ns)
      .def_property_readonly("device", [](const app::HapticState& s) { return vec3(s.device_m); })
      .def_property_readonly("proxy", [](const app::HapticState& s) { return vec3(s.proxy_m); })
      .def_property_readonly("force", [](const app::HapticState& s) { return vec3(s.force_n); })
      .def_readonly("contacts", &app::HapticState::contacts)
      .def_property_readonly("touching",
                             [](const app::HapticState& s) {
                               return std::vector<std::uint32_t>(s.touching.begin(),
                                                                 s.touching.begin() + s.touching_count);
                             })
      .def_property_readonly("device_state",
                             [](const app::HapticState& s) { return device_state_name(s.device_state); })
      .def_readonly("buttons", &app::HapticState::buttons)
      .def_readonly("glove_ok", &app::HapticState::glove_ok)
      .def_property_readonly("flexion",
                             [](const app::HapticState& s) {
                               // fingers (thumb to pinky) × joints, 0 open to 1 closed
                               py::array_t<float> a({py::ssize_t{HandPose::kFingers}, py::ssize_t{HandPose::kJoints}});
                               auto cells = a.mutable_unchecked<2>();
                               for (int f = 0; f < HandPose::kFingers; ++f)
                                 for (int j = 0; j < HandPose::kJoints; ++j)
                                   cells(f, j) =
                                       s.hand.flexion[static_cast<std::size_t>(f)][static_cast<std::size_t>(j)];
                               return a;
                             })
      .def_readonly("edits_applied", &app::HapticState::edits_applied);

  py::class_<RecorderHandle>(m, "Recorder", "Per-tick device, proxy, force and contact over a window.")
      .def(
          "start", [](const RecorderHandle& r, std::size_t ticks) { ok_or_raise(r.get().start(ticks)); },
          py::arg("ticks"), "Records the next `ticks` haptic ticks (an earlier window's rows are dropped).")
      .def(
          "stop", [](const RecorderHandle& r) { r.get().stop(); }, "Ends the window at the next tick.")
      .def_property_readonly("recording", [](const RecorderHandle& r) { return r.get().recording(); })
      .def_property_readonly("capacity", [](const RecorderHandle& r) { return r.get().capacity(); })
      .def("__len__", [](const RecorderHandle& r) { return r.get().rows().size(); })
      .def(
          "arrays", [](const RecorderHandle& r) { return recorded_arrays(r.get().rows()); },
          "The rows so far as numpy arrays: tick, t, device, proxy, force (N×3), contacts, contact.")
      .def(
          "write_csv",
          [](const RecorderHandle& r, const std::filesystem::path& path) { ok_or_raise(r.get().write_csv(path)); },
          py::arg("path"));

  py::class_<WorldHandle, std::shared_ptr<WorldHandle>>(
      m, "World", "The running world, given to the application's methods; valid only while the session runs.")
      .def(
          "latest", [](const WorldHandle& w) { return w.get().latest(); },
          "The newest published haptic state (a copy).")
      .def_property_readonly("object_names", [](const WorldHandle& w) { return object_names(w.get().scene()); })
      .def(
          "find", [](const WorldHandle& w, const std::string& name) { return value_or_raise(w.get().find(name)); },
          py::arg("name"))
      .def(
          "set_pose",
          [](const WorldHandle& w, const ObjectRef& o, const std::vector<double>& position,
             const std::vector<double>& rotation) {
            if (rotation.size() != 4)
              throw ErrorForPython({"rotation: expected a quaternion (w, x, y, z)", ErrorCode::invalid_argument});
            const RigidPose pose{Quat{rotation[0], rotation[1], rotation[2], rotation[3]},
                                 to_vec3(position, "position")};
            ok_or_raise(w.get().set_pose(w.object(o), pose));
          },
          py::arg("object"), py::arg("position"), py::arg("rotation") = std::vector<double>{1.0, 0.0, 0.0, 0.0},
          "Kinematic pose of a movable object (position in m, rotation as a quaternion w, x, y, z).")
      .def(
          "set_stiffness",
          [](const WorldHandle& w, const ObjectRef& o, double k) {
            ok_or_raise(w.get().set_stiffness(w.object(o), k));
          },
          py::arg("object"), py::arg("stiffness"), "Haptic stiffness in N/m.")
      .def(
          "set_friction",
          [](const WorldHandle& w, const ObjectRef& o, double static_mu, double dynamic_mu) {
            ok_or_raise(w.get().set_friction(w.object(o), static_mu, dynamic_mu));
          },
          py::arg("object"), py::arg("static"), py::arg("dynamic"))
      .def(
          "set_damping",
          [](const WorldHandle& w, const ObjectRef& o, double b) { ok_or_raise(w.get().set_damping(w.object(o), b)); },
          py::arg("object"), py::arg("damping"), "Surface damping in N·s/m.")
      .def(
          "set_force_shading",
          [](const WorldHandle& w, const ObjectRef& o, bool on) {
            ok_or_raise(w.get().set_force_shading(w.object(o), on));
          },
          py::arg("object"), py::arg("on"))
      .def(
          "haptic_material",
          [](const WorldHandle& w, const ObjectRef& o) {
            const HapticMaterial h = value_or_raise(w.get().haptic_material(w.object(o)));
            py::dict d;
            d["stiffness"] = h.stiffness_n_per_m;
            d["damping"] = h.damping_n_s_per_m;
            d["static_friction"] = h.static_friction;
            d["dynamic_friction"] = h.dynamic_friction;
            d["force_shading"] = h.force_shading;
            return d;
          },
          py::arg("object"))
      .def(
          "set_visible",
          [](const WorldHandle& w, const ObjectRef& o, bool v) { ok_or_raise(w.get().set_visible(w.object(o), v)); },
          py::arg("object"), py::arg("visible"))
      .def(
          "set_colour",
          [](const WorldHandle& w, const ObjectRef& o, const std::vector<double>& kd) {
            const Vec3 c = to_vec3(kd, "colour");
            ok_or_raise(w.get().set_colour(w.object(o), Rgb{c.x, c.y, c.z}));
          },
          py::arg("object"), py::arg("kd"), "The material's diffuse colour (RGB in [0, 1]).")
      .def_property_readonly(
          "lights",
          [](const WorldHandle& w) {
            py::list out;
            for (const Light& l : w.get().lights()) out.append(light_dict(l));
            return out;
          },
          "The scene's lights as last set (dicts: type, position, direction, intensity, attenuation, "
          "inner_cone, outer_cone, shadows).")
      .def(
          "set_light",
          [](const WorldHandle& w, std::size_t index, const OptVec& position, const OptVec& direction,
             const OptVec& intensity, const OptVec& attenuation, std::optional<double> inner_cone,
             std::optional<double> outer_cone) {
            app::World& world = w.get();
            if (index >= world.lights().size())
              throw ErrorForPython({"light " + std::to_string(index) + ": the scene has " +
                                        std::to_string(world.lights().size()) + " lights",
                                    ErrorCode::not_found});
            Light l = world.lights()[index];
            if (position) l.position = to_vec3(*position, "position");
            if (direction) l.direction = to_vec3(*direction, "direction");
            if (intensity) {
              const Vec3 i = to_vec3(*intensity, "intensity");
              l.intensity = {i.x, i.y, i.z};
            }
            if (attenuation) {
              const Vec3 a = to_vec3(*attenuation, "attenuation");
              l.attenuation = {a.x, a.y, a.z};
            }
            if (inner_cone) l.inner_cone_deg = *inner_cone;
            if (outer_cone) l.outer_cone_deg = *outer_cone;
            ok_or_raise(world.set_light(index, l));
          },
          py::arg("index"), py::kw_only(), py::arg("position") = std::nullopt, py::arg("direction") = std::nullopt,
          py::arg("intensity") = std::nullopt, py::arg("attenuation") = std::nullopt,
          py::arg("inner_cone") = std::nullopt, py::arg("outer_cone") = std::nullopt,
          "Changes the given values of a light (the others stay); its type and shadows stay the scene's.")
      .def_property_readonly(
          "camera", [](const WorldHandle& w) { return camera_dict(w.get().camera()); },
          "The camera as last set (position, target, up, fov, near, far).")
      .def(
          "set_camera",
          [](const WorldHandle& w, const OptVec& position, const OptVec& target, const OptVec& up,
             std::optional<double> fov, std::optional<double> near, std::optional<double> far) {
            app::World& world = w.get();
            Camera c = world.camera();
            if (position) c.position = to_vec3(*position, "position");
            if (target) c.target = to_vec3(*target, "target");
            if (up) c.up = to_vec3(*up, "up");
            if (fov) c.fov_y_deg = *fov;
            if (near) c.near_m = *near;
            if (far) c.far_m = *far;
            ok_or_raise(world.set_camera(c));
          },
          py::kw_only(), py::arg("position") = std::nullopt, py::arg("target") = std::nullopt,
          py::arg("up") = std::nullopt, py::arg("fov") = std::nullopt, py::arg("near") = std::nullopt,
          py::arg("far") = std::nullopt, "Changes the given values of the camera from the next frame.")
      .def_property_readonly(
          "effects",
          [](const WorldHandle& w) {
            py::list out;
            for (const app::EffectSlot& s : w.get().effects()) out.append(effect_dict(s));
            return out;
          },
          "The haptic effects in slot order (dicts with the scene file's keys, and object, enabled).")
      .def(
          "add_effect",
          [](const WorldHandle& w, const py::dict& effect, const std::optional<ObjectRef>& object) {
            if (!effect.contains("type")) throw ErrorForPython({"effect.type: required", ErrorCode::invalid_argument});
            HapticEffect base;
            base.max_force_n = std::numeric_limits<double>::infinity();  // the scene file's default: no clamp
            const HapticEffect e = effect_from(effect, base);
            const std::int32_t o = object ? static_cast<std::int32_t>(w.object(*object)) : -1;
            return value_or_raise(w.get().add_effect(e, o));
          },
          py::arg("effect"), py::arg("object") = std::nullopt,
          "Adds an effect given as the scene file writes one ({\"type\": \"spring\", \"point\": ..., ...}), acting "
          "everywhere or while touching `object`; returns its slot.")
      .def(
          "set_effect",
          [](const WorldHandle& w, std::size_t slot, const py::kwargs& values) {
            app::World& world = w.get();
            if (slot >= world.effects().size())
              throw ErrorForPython({"effect " + std::to_string(slot) + ": there are " +
                                        std::to_string(world.effects().size()) + " effects",
                                    ErrorCode::not_found});
            ok_or_raise(world.set_effect(slot, effect_from(values, world.effects()[slot].effect)));
          },
          py::arg("slot"), "Changes the given values of a slot's effect (the scene file's keys), the others stay.")
      .def(
          "set_effect_enabled",
          [](const WorldHandle& w, std::size_t slot, bool on) { ok_or_raise(w.get().set_effect_enabled(slot, on)); },
          py::arg("slot"), py::arg("enabled"))
      .def_property_readonly("haptic_edits_sent", [](const WorldHandle& w) { return w.get().haptic_edits_sent(); })
      .def_property_readonly("edits_refused", [](const WorldHandle& w) { return w.get().edits_refused(); })
      .def_property_readonly("queue_capacity", [](const WorldHandle& w) { return w.get().queue_capacity(); })
      .def_property_readonly("device",
                             [](const WorldHandle& w) {
                               const DeviceInfo& i = w.get().device();
                               py::dict d;
                               d["name"] = i.name;
                               d["driver"] = i.driver;
                               d["max_force"] = i.max_force_n;
                               d["max_stiffness"] = i.max_stiffness_n_per_m;
                               d["max_damping"] = i.max_damping_n_s_per_m;
                               d["workspace_min"] = vec3(i.workspace_min_m);
                               d["workspace_max"] = vec3(i.workspace_max_m);
                               return d;
                             })
      .def_property_readonly("recorder", [](const std::shared_ptr<WorldHandle>& w) { return RecorderHandle{w}; })
      .def(
          "request_stop", [](const WorldHandle& w) { w.get().request_stop(); },
          "Asks the session to end; tactus.run returns once the loops stopped.");

  m.def("_run", &run_session, py::arg("app"), py::arg("scene"), py::arg("device"), py::arg("glove"),
        py::arg("headless"), py::arg("duration"), py::arg("haptic_hz"), py::arg("render_hz"), py::arg("width"),
        py::arg("height"), py::arg("out_dir"), py::arg("movable"), py::arg("recorder_ticks"), py::arg("realtime"));
  m.def("render", &render_image, py::arg("scene"), py::arg("width") = 640, py::arg("height") = 480,
        py::arg("shading") = std::nullopt, py::arg("blinn") = false, py::arg("stereo") = false, py::arg("ipd") = 0.064,
        py::arg("lod_error_px") = 0.5,
        "One frame of the scene, headless (EGL), as a numpy array of shape (height, width, 4), RGBA, top row first.");
  m.def(
      "_replay_rows",
      [](const Scene& scene, const py::array_t<double, py::array::c_style | py::array::forcecast>& rows, double rate_hz,
         double max_force,
         double max_speed) { return replay_path(scene, path_from_rows(rows), rate_hz, max_force, max_speed); },
      py::arg("scene"), py::arg("path"), py::arg("rate_hz"), py::arg("max_force"), py::arg("max_speed"));
  m.def(
      "_replay_file",
      [](const Scene& scene, const std::filesystem::path& path, double rate_hz, double max_force, double max_speed) {
        return replay_path(scene, value_or_raise(load_path_csv(path)), rate_hz, max_force, max_speed);
      },
      py::arg("scene"), py::arg("path"), py::arg("rate_hz"), py::arg("max_force"), py::arg("max_speed"));
}
