// What the haptic thread tells an application: contacts that began or ended (per object, for the
// device's proxy and for each fingertip of a glove with finger servos), a rigid body grasped or let
// go, buttons, and a device lost or found. Detected every tick on the haptic thread, queued without waiting, and
// delivered on the application thread (Application's callbacks) before its next frame.
#pragma once

#include <cstdint>

namespace tactus::app {

/// Which proxy touched: the force device's, or a glove's fingertip.
enum class Toucher : std::uint8_t { device, thumb, index, middle, ring, pinky };

/// A contact between a proxy and a touchable object began or ended.
struct ContactEvent {
  std::uint32_t object = 0;  // index into Scene::objects
  Toucher by = Toucher::device;
  std::uint64_t tick = 0;  // the haptic tick that saw it
  std::int64_t t_ns = 0;   // that tick's wake time on the session's clock
};

/// Which device's buttons changed.
enum class ButtonSource : std::uint8_t { force_device, glove };

struct ButtonEvent {
  ButtonSource source = ButtonSource::force_device;
  std::uint32_t previous = 0;  // bit mask, as the device reports it
  std::uint32_t current = 0;
  std::uint64_t tick = 0;
  std::int64_t t_ns = 0;
};

/// The glove's hand took hold of a graspable rigid body (pinched between the thumb and a finger)
/// or let it go (docs/physics.md).
struct GraspEvent {
  std::uint32_t object = 0;  // index into Scene::objects
  std::uint64_t tick = 0;
  std::int64_t t_ns = 0;
};

/// The force device went lost (unplugged, failed) or came back.
struct DeviceEvent {
  std::uint64_t tick = 0;
  std::int64_t t_ns = 0;
};

}  // namespace tactus::app
