#include "tactus/runtime/devices.hpp"
#include "tactus/drivers/transports/backends.hpp"

#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "tactus/drivers/counters.hpp"
#include "tactus/drivers/evdev/evdev.hpp"
#include "tactus/drivers/falcon/falcon.hpp"
#include "tactus/drivers/fivedt/fivedt.hpp"
#include "tactus/drivers/hid/glove.hpp"
#include "tactus/drivers/opengloves/opengloves.hpp"
#include "tactus/drivers/prober.hpp"
#include "tactus/runtime/signals.hpp"
#include "tactus/sim/falcon/twin.hpp"
#include "tactus/sim/hid/twins.hpp"
#include "tactus/sim/opengloves/twin.hpp"

namespace tactus::runtime {

Vec3 demo_hand_target_m(double t) noexcept {
  // Device frame origin maps to world (0, 0.045, 0), just above the demo sphere's top (y = 0.05
  // world). The hand starts 2 cm above, comes down over 1 s to 5 mm below the surface, then
  // circles 2 cm off-axis, pressing a few millimetres into the sphere's shoulder.
  const double descend = std::min(1.0, std::max(0.0, t) / 1.0);
  const double r = 0.02 * std::min(1.0, std::max(0.0, t - 1.0) / 0.5);
  const double phase = 1.6 * std::max(0.0, t - 1.0);
  return {r * std::sin(phase), 0.02 - 0.03 * descend, r * std::cos(phase)};
}

namespace {

/// A driver's summary counters, by the names its counter list gives them.
template <class Stats>
DeviceIoCounts summary_counts(std::string device, const Stats& stats) {
  DeviceIoCounts out{std::move(device), {}};
  drivers::for_each_summary_counter(
      stats, [&](std::string_view name, std::uint64_t value) { out.counts.emplace_back(std::string(name), value); });
  return out;
}

}  // namespace

std::vector<DeviceIoCounts> OpenedDevices::io_counts() const {
  std::vector<DeviceIoCounts> out;
  if (const auto* falcon = dynamic_cast<const drivers::FalconDevice*>(force.get())) {
    out.push_back(summary_counts("falcon", falcon->stats()));
  }
  if (auto* hid = dynamic_cast<drivers::HidGloveDriver*>(glove.get())) {
    out.push_back(summary_counts("5dt", hid->stats()));
    // A 5DT glove's reports kept although a slot its model has no sensor for was out of range.
    if (const auto* fivedt = dynamic_cast<const drivers::fivedt::Decoder*>(&hid->decoder()))
      out.back().counts.emplace_back("unused_out_of_range", fivedt->unused_out_of_range());
  } else if (const auto* og = dynamic_cast<const drivers::OpenGlovesDevice*>(glove.get())) {
    out.push_back(summary_counts("opengloves", og->observed_stats()));
  }
  return out;
}

SessionDevices OpenedDevices::session_devices() const {
  SessionDevices sd;
  sd.force = force.get();
  sd.glove = glove.get();
  sd.finger_servos = dynamic_cast<FingerForceActuator*>(glove.get());
  sd.mapping = mapping;
  sd.reconnect = reconnect;
  sd.on_start = on_start;
  sd.truth = truth;
  return sd;
}

namespace {

/// The simulated hand's target (device frame) at time t_s: the scene's devices.sim_hand (world
/// frame) or the demo script, on a clock that starts when the loops do (t0_s; until then, infinite,
/// the hand holds the script's first position).
std::function<Vec3(double)> scripted_hand(const DeviceChoice& choice, const std::shared_ptr<std::atomic<double>>& t0_s,
                                          const Vec3& world_offset) {
  if (!choice.sim_hand) {
    return [t0_s](double t_s) { return demo_hand_target_m(t_s - t0_s->load(std::memory_order_relaxed)); };
  }
  return [t0_s, path = *choice.sim_hand, world_offset](double t_s) {
    const double t = std::max(0.0, t_s - t0_s->load(std::memory_order_relaxed));
    return motion_pose(path, RigidPose{}, t).translation_m - world_offset;
  };
}

/// The simulated OpenGloves glove's curls (thumb..pinky) at time t_s: the scene's devices.sim_glove
/// on the scripted hand's clock, or a hand that closes and opens every 4 s.
std::function<std::array<float, 5>(double)> scripted_fingers(const DeviceChoice& choice,
                                                             const std::shared_ptr<std::atomic<double>>& t0_s) {
  if (!choice.sim_glove) {
    return [](double t) {
      const float c = static_cast<float>(0.5 - 0.5 * std::cos(2.0 * 3.141592653589793 * t / 4.0));
      return std::array<float, 5>{0.6f * c, c, c, c, c};
    };
  }
  return [t0_s, script = *choice.sim_glove](double t_s) {
    const auto c = script.at(std::max(0.0, t_s - t0_s->load(std::memory_order_relaxed)));
    std::array<float, 5> curl{};
    for (std::size_t f = 0; f < curl.size(); ++f) curl[f] = static_cast<float>(c[f]);
    return curl;
  };
}

/// The serial port of the first OpenGloves glove on the USB bus, or why there is none.
Result<std::string> find_opengloves_port() {
  drivers::ProbeOptions po;
  po.use_libusb = false;  // the glove is a USB serial adapter: sysfs and /dev name its port
  for (const auto& d : drivers::probe(po)) {
    if (d.simulated || d.driver != "opengloves" || d.kind != drivers::NodeKind::serial) continue;
    if (!d.problem.empty()) return Error{"OpenGloves glove on " + d.node + ": " + d.problem, ErrorCode::unavailable};
    return d.node;
  }
  return Error{
      "no OpenGloves glove found on the USB serial ports (`tactus devices` lists what is connected); "
      "name its port: --device opengloves:/dev/ttyUSB0",
      ErrorCode::not_found};
}

}  // namespace

Result<OpenedDevices> open_devices(const DeviceChoice& choice, Clock& clock) {
  if (choice.inject_latency_ns > 0 && choice.force != "sim")
    return Error{"--inject-latency applies to the simulated device only (the force device is " + choice.force + ")",
                 ErrorCode::invalid_argument};
  OpenedDevices out;
  out.mapping.offset_m = {0.0, 0.045, 0.0};
  // The simulated devices' scripts run on a clock that starts when the session starts its loops
  // (on_start); until then the hand and the fingers hold their scripts' first keys.
  auto t0_s = std::make_shared<std::atomic<double>>(std::numeric_limits<double>::infinity());
  drivers::FalconOptions fo;
  // Ctrl-C during the firmware load or while the arms wait to be homed ends the open at once.
  // A caller that keeps its own SIGINT handler (an embedding interpreter) gets none installed here.
  fo.cancelled = [cancel = choice.cancel] {
    return stop_signalled() || (cancel != nullptr && cancel->load(std::memory_order_relaxed));
  };
  if (choice.force == "sim") {
    sim::FalconTwinOptions to;
    to.hand_target_m = scripted_hand(choice, t0_s, out.mapping.offset_m);
    out.on_start = [t0_s, &clock] { t0_s->store(static_cast<double>(clock.now_ns()) * 1e-9); };
    to.start_homed = true;  // the scripted hand does not sweep the grip through its range
    auto twin = std::make_unique<sim::FalconTwin>(clock, to);
    out.twin = twin.get();
    out.truth = [t = twin.get()] { return t->transport_thread_position_m(); };  // on the haptic thread
    // The twin has no real firmware to check: any blob loads (see docs/drivers.md).
    fo.firmware.assign(1024, 0x5a);
    auto dev = drivers::FalconDevice::open(std::move(twin), clock, fo);
    if (!dev) return Error{"simulated Falcon: " + dev.error().message, dev.error().code};
    out.force = std::move(dev).value();
    // Injected transport latency applies once the device runs (the boot-loader handshake has its
    // own short timeouts).
    if (choice.inject_latency_ns > 0) out.twin->set_added_latency_ns(choice.inject_latency_ns);
    out.description = "simulated Novint Falcon (twin, same bytes as the hardware)";
  } else if (choice.force == "falcon") {
    if (choice.firmware.empty())
      return Error{"--device falcon needs --firmware FILE (the Falcon's firmware image)", ErrorCode::invalid_argument};
    auto fw = drivers::load_falcon_firmware(choice.firmware);
    if (!fw) return Error{fw.error().message, fw.error().code};
    fo.firmware = std::move(fw).value();
    auto usb = drivers::open_falcon_usb(choice.index);
    if (!usb) return Error{usb.error().message, usb.error().code};
    auto dev = drivers::FalconDevice::open(std::move(usb).value(), clock, fo);
    if (!dev) return Error{"Novint Falcon: " + dev.error().message, dev.error().code};
    out.force = std::move(dev).value();
    out.description = "Novint Falcon (USB)";
  } else if (choice.force.rfind("evdev:", 0) == 0) {
    const std::string path = choice.force.substr(6);
    auto t = drivers::open_evdev(path);
    if (!t) return Error{t.error().message, t.error().code};
    auto dev = drivers::EvdevForceJoystick::open(std::move(t).value(), clock);
    if (!dev) return Error{path + ": " + dev.error().message, dev.error().code};
    out.force = std::move(dev).value();
    out.mapping.offset_m = {0.0, 0.045, 0.0};
    out.description = "force-feedback joystick " + path + " (evdev)";
  } else if (choice.force != "none") {  // none: a glove alone (`tactus check-device --glove …`)
    return Error{"unknown force device '" + choice.force + "' (expected sim, falcon or evdev:PATH)",
                 ErrorCode::invalid_argument};
  }
  if (auto* falcon = dynamic_cast<drivers::FalconDevice*>(out.force.get())) {
    out.reconnect = [falcon](const std::function<bool()>& cancelled) { return falcon->reconnect(cancelled).ok(); };
  } else if (auto* joy = dynamic_cast<drivers::EvdevForceJoystick*>(out.force.get())) {
    // Reopening a node and uploading two effects: a few system calls, nothing to cancel.
    out.reconnect = [joy](const std::function<bool()>&) { return joy->reconnect().ok(); };
  }

  // The glove, read on its own I/O thread.
  if (choice.glove == "sim") {
    auto sim_glove = open_sim_fivedt_glove(clock);
    if (!sim_glove) return sim_glove.error();
    out.glove_keepalive = std::move(sim_glove->twin);
    out.glove = std::move(sim_glove->glove);
    out.description += " + simulated 5DT Data Glove Ultra";
  } else if (choice.glove == "5dt") {
    auto glove = drivers::fivedt::open_glove(clock);
    if (!glove) return Error{"5DT glove: " + glove.error().message, glove.error().code};
    if (auto st = (*glove)->start(); !st) return Error{"5DT glove: " + st.error().message, st.error().code};
    out.glove = std::move(glove).value();
    out.description += " + 5DT Data Glove Ultra";
  } else if (choice.glove == "sim-opengloves") {
    // A LucidGloves-style glove with servos: the scene's devices.sim_glove, else the simulated hand
    // closes and opens every 4 s.
    sim::OpenGlovesTwinOptions go;
    go.curl01 = scripted_fingers(choice, t0_s);
    if (choice.sim_glove && !out.on_start) {
      out.on_start = [t0_s, &clock] { t0_s->store(static_cast<double>(clock.now_ns()) * 1e-9); };
    }
    auto twin = std::make_unique<sim::OpenGlovesTwin>(clock, std::move(go));
    out.opengloves_twin = twin.get();
    auto glove = drivers::OpenGlovesDevice::open(std::move(twin), clock, {});
    if (!glove) return Error{"simulated OpenGloves: " + glove.error().message, glove.error().code};
    if (auto st = (*glove)->start(); !st) return Error{"simulated OpenGloves: " + st.error().message, st.error().code};
    out.glove = std::move(glove).value();
    out.description += " + simulated OpenGloves (finger servos)";
  } else if (drivers::names_opengloves(choice.glove)) {
    // "opengloves[:TTY][,max=N]", from the command line or the scene's devices.glove.
    const auto spec = drivers::parse_opengloves_spec(choice.glove);
    if (!spec) return spec.error();
    std::string tty = spec->tty;
    if (tty.empty()) {
      auto port = find_opengloves_port();
      if (!port) return Error{port.error().message, port.error().code};
      tty = *port;
    }
    drivers::OpenGlovesOptions go;
    go.max_analog = spec->max_analog;
    auto glove = drivers::open_opengloves(tty, clock, go);
    if (!glove) return Error{"OpenGloves " + tty + ": " + glove.error().message, glove.error().code};
    if (auto st = (*glove)->start(); !st)
      return Error{"OpenGloves " + tty + ": " + st.error().message, st.error().code};
    out.glove = std::move(glove).value();
    out.description += " + OpenGloves " + tty;
  } else if (choice.glove != "none") {
    return Error{
        "unknown glove '" + choice.glove + "' (expected none, sim, sim-opengloves, 5dt, opengloves or opengloves:TTY)",
        ErrorCode::invalid_argument};
  }
  return out;
}

Result<SimFiveDtGlove> open_sim_fivedt_glove(Clock& clock, sim::FiveDtTwinOptions options) {
  auto twin = sim::make_fivedt_twin(clock, std::move(options));
  auto t = twin->open();
  if (!t) return Error{"simulated 5DT glove: " + t.error().message, t.error().code};
  auto decoder = std::make_unique<drivers::fivedt::Decoder>(drivers::fivedt::model_from_product(0x0000));
  auto glove = std::make_unique<drivers::HidGloveDriver>(std::move(t).value(), std::move(decoder), clock);
  if (auto st = glove->check(); !st) return Error{"simulated 5DT glove: " + st.error().message, st.error().code};
  if (auto st = glove->start(); !st) return Error{"simulated 5DT glove: " + st.error().message, st.error().code};
  return SimFiveDtGlove{std::move(twin), std::move(glove)};
}

}  // namespace tactus::runtime
