// The haptic thread's side of the rigid bodies: before each tick the physics thread's newest poses
// go into the haptic worlds (every body is a moving object there), after it the reaction of the
// force the user is sent goes to the body the proxy touches, at the contact point. Both through
// BodyLink's triple buffers: the haptic tick never waits for a physics step, and keeps its rules
// (no allocation, lock, logging, exception; work bounded by the body count).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "tactus/core/result.hpp"
#include "tactus/core/scene.hpp"
#include "tactus/haptics/replay.hpp"
#include "tactus/haptics/world.hpp"
#include "tactus/physics/physics_world.hpp"

namespace tactus::runtime {

class BodyCoupling {
 public:
  /// `link` outlives the coupling; `physics` is only read here (which scene object is which body).
  BodyCoupling(const Scene& scene, const physics::PhysicsWorld& physics, physics::BodyLink& link);

  /// Takes the newest poses the physics thread published; false while it has published none.
  bool acquire() noexcept;
  /// Puts every body of the acquired poses into `world` (set_object_pose). Real-time.
  void place(haptics::HapticWorld& world) const noexcept;
  /// The proxy's push on the body it touches: −F·s, F the world's force, s ≤ 1 the share of it
  /// the device was sent (`sent_n`, after the limiter), at the proxy's surface point
  /// proxy − radius·F/|F|; summed into the totals. Non-finite values never enter them.
  /// `device_vel` and the touched object's stiffness drive the physics step's coupling damper.
  void push(const haptics::TickOutput& out, const Vec3& sent_n, const Vec3& device_vel, double stiffness_n_per_m,
            double proxy_radius_m, double dt_s) noexcept;
  /// Hands the totals to the physics thread (once per tick).
  void publish() noexcept;

  /// A grasp holds body `body` at `pose` this tick (the object-pose convention): the physics
  /// world moves it there as a kinematic body and ignores pushes on it. Call every tick it is held.
  void hold(int body, const RigidPose& pose) noexcept;
  /// The grasp lets go: the body is dynamic again, moving at `velocity`.
  void release(int body, const Vec3& velocity) noexcept;
  /// Body `body`'s pose as last acquired; false while none was.
  [[nodiscard]] bool pose_of(int body, RigidPose& out) const noexcept;
  /// The scene object of body `body`, -1 for no body.
  [[nodiscard]] std::int32_t body_object(int body) const noexcept;
  /// Whether the scene marks body `body` graspable.
  [[nodiscard]] bool graspable(int body) const noexcept;

  /// The body (slot) of touchable object `object`, -1 when it is none.
  [[nodiscard]] int body_of_touchable(std::int32_t object) const noexcept;
  [[nodiscard]] const physics::BodyPushes& totals() const noexcept { return totals_; }

 private:
  physics::BodyLink& link_;
  std::vector<int> body_of_touchable_;
  std::vector<std::uint8_t> graspable_;       // per body
  std::vector<std::int32_t> object_of_body_;  // scene index per body
  physics::BodyPushes totals_{};
  bool have_poses_ = false;
};

/// The rigid bodies of an offline replay (`tactus replay`, Python's tactus.replay): one physics
/// step before each tick and the coupling after it, on the replaying thread. The steps and ticks
/// alternate in a fixed order, so two replays of the same path give the same trace.
class ReplayBodies {
 public:
  /// nullptr for a scene without rigid bodies (nothing to step).
  [[nodiscard]] static Result<std::unique_ptr<ReplayBodies>> make(const Scene& scene, double rate_hz);
  /// Hooks the bodies into `options` (before_tick, after_tick).
  void attach(haptics::ReplayOptions& options) noexcept;
  [[nodiscard]] const physics::PhysicsWorld& physics() const noexcept { return physics_; }

 private:
  ReplayBodies(const Scene& scene, physics::PhysicsWorld physics, double rate_hz);
  physics::PhysicsWorld physics_;
  std::unique_ptr<physics::BodyLink> link_;
  BodyCoupling coupling_;
  double dt_s_;
  std::uint64_t steps_ = 0;
};

}  // namespace tactus::runtime
