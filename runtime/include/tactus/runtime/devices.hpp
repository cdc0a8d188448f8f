// Opens the devices a session runs with: simulated twins (`--sim`) or real hardware
// (`--device falcon`), behind the same driver code.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "tactus/core/clock.hpp"
#include "tactus/core/device.hpp"
#include "tactus/core/motion.hpp"
#include "tactus/core/result.hpp"
#include "tactus/core/scene.hpp"
#include "tactus/runtime/session.hpp"
#include "tactus/sim/hid/twins.hpp"

namespace tactus::sim {
class FalconTwin;
class OpenGlovesTwin;
}  // namespace tactus::sim

namespace tactus::runtime {

struct DeviceChoice {
  std::string force = "sim";           // "sim", "falcon", "evdev:/dev/input/eventN" (FF joystick), "none"
  std::string glove = "sim";           // "none", "sim" (5DT twin), "sim-opengloves", "5dt", "opengloves[:TTY][,max=N]"
  std::filesystem::path firmware;      // Falcon firmware file (real device only)
  std::int64_t inject_latency_ns = 0;  // simulated transport latency
  int index = 0;                       // which matching device
  /// Ends a Falcon open part way (firmware load, homing) once set, besides SIGINT/SIGTERM where
  /// their handlers are installed (runtime::install_stop_signals). Opening installs no handler.
  const std::atomic<bool>* cancel = nullptr;
  /// The simulated force device's scripted hand (a scene's devices.sim_hand, world frame);
  /// absent: demo_hand_target_m.
  std::optional<Motion> sim_hand;
  /// The simulated OpenGloves glove's scripted fingers (a scene's devices.sim_glove), on the same
  /// clock as sim_hand; absent: it closes and opens every 4 s.
  std::optional<FingerScript> sim_glove;
};

/// What a device's driver counted of its traffic, in the driver's own terms (frames decoded,
/// garbage bytes skipped, malformed frames or reports rejected, replies that never came…).
struct DeviceIoCounts {
  std::string device;  // "falcon", "5dt", "opengloves"
  std::vector<std::pair<std::string, std::uint64_t>> counts;
};

struct OpenedDevices {
  std::unique_ptr<ForceDevice> force;
  std::shared_ptr<void> glove_keepalive;           // a simulated glove's twin
  std::unique_ptr<HandPoseSource> glove;           // read on its own I/O thread (already started)
  sim::FalconTwin* twin = nullptr;                 // when simulated: fault injection and ground truth
  sim::OpenGlovesTwin* opengloves_twin = nullptr;  // glove "sim-opengloves": what its servos received
  DeviceMapping mapping;
  std::function<bool(const std::function<bool()>& cancelled)> reconnect;
  std::function<void()> on_start;  // starts a simulated device's motion script, once the loop runs
  std::function<Vec3()> truth;     // a simulated device's true position (device frame)
  std::string description;

  /// What a session needs of these devices (they must outlive the session).
  [[nodiscard]] SessionDevices session_devices() const;
  /// Each driver's counters. Call from the thread that ran the session, once it has ended (the
  /// force device's counters belong to the haptic thread while it runs; a glove's are published
  /// by its I/O thread). An evdev device has none: the kernel delivers whole events.
  [[nodiscard]] std::vector<DeviceIoCounts> io_counts() const;
};

/// The scripted hand of the simulated demo, device frame: descends onto the demo sphere, presses
/// in and circles around its top, so the loops see contact, friction and release.
Vec3 demo_hand_target_m(double t_s) noexcept;

[[nodiscard]] Result<OpenedDevices> open_devices(const DeviceChoice& choice, Clock& clock);

/// The simulated 5DT Data Glove Ultra (14 sensors, right hand) behind the real HID glove driver,
/// checked and started; `twin` must outlive `glove`.
struct SimFiveDtGlove {
  std::shared_ptr<void> twin;
  std::unique_ptr<HandPoseSource> glove;
};
[[nodiscard]] Result<SimFiveDtGlove> open_sim_fivedt_glove(Clock& clock, sim::FiveDtTwinOptions options = {});

}  // namespace tactus::runtime
