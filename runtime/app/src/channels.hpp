// What the application stage's three threads share: the edit queues (application → haptic,
// application → render), the event queue (haptic → application), the state triple buffer (haptic →
// application) and the recorder; and the haptic thread's own event-detection state. Private to
// runtime/app/src.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "tactus/app/events.hpp"
#include "tactus/app/recorder.hpp"
#include "tactus/app/world.hpp"
#include "tactus/core/motion.hpp"
#include "tactus/core/scene.hpp"
#include "tactus/core/spsc_ring.hpp"
#include "tactus/core/triple_buffer.hpp"

namespace tactus::app::detail {

enum class HapticEditKind : std::uint8_t { pose, material, effect_add, effect_set, effect_enable };

/// One change for the haptic thread (trivially copyable: it travels through an SpscRing).
struct HapticEdit {
  HapticEditKind kind = HapticEditKind::pose;
  std::uint32_t scene_index = 0;
  std::uint32_t haptic_index = 0;  // material: among the touchable objects
  RigidPose pose;
  HapticMaterial material;
  HapticEffect effect;              // effect_add, effect_set
  std::int32_t effect_object = -1;  // effect_add: the world object it acts at, -1 everywhere
  std::uint32_t slot = 0;           // effect_set, effect_enable
  bool enabled = true;              // effect_enable
};

enum class RenderEditKind : std::uint8_t { visible, material, light, camera };

struct RenderEdit {
  RenderEditKind kind = RenderEditKind::visible;
  std::uint32_t scene_index = 0;  // visible, material: the object; light: the light
  bool visible = true;
  Material material;
  Light light;
  Camera camera;
};

enum class EventKind : std::uint8_t {
  contact_began,
  contact_ended,
  button_changed,
  device_lost,
  device_found,
  grasped,
  released
};

struct Event {
  EventKind kind = EventKind::contact_began;
  ContactEvent contact;
  ButtonEvent button;
  DeviceEvent device;
  GraspEvent grasp;
};

/// Proxies whose contacts are tracked: the device's, then the five fingertips.
inline constexpr std::size_t kTouchers = 6;

struct Channels {
  Channels(unsigned edit_log2, unsigned event_log2, std::size_t recorder_ticks)
      : haptic_edits(edit_log2), render_edits(edit_log2), events(event_log2), recorder(recorder_ticks) {}

  SpscRing<HapticEdit> haptic_edits;
  SpscRing<RenderEdit> render_edits;
  SpscRing<Event> events;
  TripleBuffer<HapticState> state;
  Recorder recorder;
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> events_lost{0};
  std::vector<std::uint32_t> touchable_to_scene;  // read-only once the stage is made
  std::size_t max_edits_per_tick = 16;

  // The haptic thread's.
  std::uint64_t edits_applied = 0;
  std::int64_t first_wake_ns = -1;
  std::array<std::array<std::int32_t, 3>, kTouchers> touching{};  // scene indices
  std::array<std::size_t, kTouchers> touching_count{};
  bool lost = false;
  std::int32_t held = -1;  // the scene object the hand holds, -1: none
  bool have_device_buttons = false;
  bool have_glove_buttons = false;
  std::uint32_t device_buttons = 0;
  std::uint32_t glove_buttons = 0;
};

}  // namespace tactus::app::detail
