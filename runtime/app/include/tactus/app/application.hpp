// The application stage a user writes: on_start once, on_frame at the render rate, and the event
// callbacks, all on the application thread of its own (never the haptic thread, never the render
// thread). From there it reads the newest haptic state and edits the scene through World.
#pragma once

#include "tactus/app/events.hpp"
#include "tactus/app/world.hpp"

namespace tactus::app {

/// Every call comes from the application thread, one at a time, in this order per frame: the
/// events queued since the last frame (oldest first), then on_frame. A callback may take its time
/// (allocate, log, write files): the loops never wait for it; a slow frame only delays the next.
class Application {
 public:
  Application() = default;
  Application(const Application&) = delete;
  Application& operator=(const Application&) = delete;
  virtual ~Application() = default;

  /// Once, before the first frame, with both loops running.
  virtual void on_start(World& world) { (void)world; }
  /// Every frame; dt_s is the time since the previous frame's call (the frame period for the first).
  virtual void on_frame(World& world, double dt_s) {
    (void)world;
    (void)dt_s;
  }
  virtual void on_contact_began(World& world, const ContactEvent& e) {
    (void)world;
    (void)e;
  }
  virtual void on_contact_ended(World& world, const ContactEvent& e) {
    (void)world;
    (void)e;
  }
  virtual void on_button_changed(World& world, const ButtonEvent& e) {
    (void)world;
    (void)e;
  }
  /// The glove's hand took hold of a graspable body (docs/physics.md).
  virtual void on_grasped(World& world, const GraspEvent& e) {
    (void)world;
    (void)e;
  }
  /// The hand let the body go (it falls from where the hand left it).
  virtual void on_released(World& world, const GraspEvent& e) {
    (void)world;
    (void)e;
  }
  virtual void on_device_lost(World& world, const DeviceEvent& e) {
    (void)world;
    (void)e;
  }
  virtual void on_device_found(World& world, const DeviceEvent& e) {
    (void)world;
    (void)e;
  }
};

}  // namespace tactus::app
