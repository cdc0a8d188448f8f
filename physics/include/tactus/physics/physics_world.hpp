// The physics world: a scene's rigid bodies (`dynamics` with a mass) on Bullet 3.24 in double
// precision, with every touchable static object as a static collider and every touchable moving
// object (a `motion`) as a kinematic one. It steps on a thread of its own at the haptic rate and
// trades with the haptic thread through BodyLink's two triple buffers: the bodies' poses one way,
// the proxies' pushes on them the other (docs/physics.md). build() and step() are not real-time
// (Bullet may allocate in a step); nothing here runs inside a haptic tick.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>

#include "tactus/core/motion.hpp"
#include "tactus/core/result.hpp"
#include "tactus/core/scene.hpp"
#include "tactus/core/triple_buffer.hpp"
#include "tactus/core/vec.hpp"

namespace tactus::physics {

struct PhysicsOptions {
  double dt_s = 1e-3;          // one step per haptic period
  int solver_iterations = 20;  // Bullet's sequential-impulse iterations
  /// No body moves faster than these: whatever pushes it (a device's bad sample, a body squeezed
  /// out of a crease), its speed is clamped after each step.
  double max_speed_m_per_s = 10.0;
  double max_angular_speed_rad_per_s = 100.0;
  /// The largest force a proxy's push may put on a body (mean over a step); larger ones are
  /// clamped and counted. Above any supported device's force limit.
  double max_push_n = 50.0;
  /// Damping ratio of the coupling's damper: within each step, a body touched by the proxy in the
  /// newest tick gets −b·(v_point − v_device)·n along the contact normal, b = 2ζ·√(k·m), capped
  /// at 0.5·m/dt and at the push's own magnitude (it never pulls the body to the hand). It acts
  /// at the body's velocity of this step, not the tick's of a step ago: the push alone lags the
  /// body by a step, which feeds its contact modes (a box pressed onto the floor rocks and gains
  /// energy); the damper takes that energy out. The user does not feel it.
  double coupling_damping_ratio = 0.5;
  /// Bodies a world may hold. A scene file holds at most kMaxMovingObjects moving objects (its
  /// parser refuses more), as many as a BodyLink carries; a benchmark built from a Scene value
  /// may raise this, and then steps them all without a link.
  std::size_t max_bodies = kMaxMovingObjects;
};

/// What the haptic thread's proxies have pushed each body with, summed since the session began:
/// totals, so that a physics step that misses a publication loses nothing of it. Slot k is body k.
struct BodyPushes {
  std::uint64_t seq = 0;  // haptic ticks summed
  std::uint32_t count = 0;
  Vec3 impulse_n_s[kMaxMovingObjects];   // Σ F·dt on the body
  Vec3 moment_n_m_s[kMaxMovingObjects];  // Σ (p × F)·dt about the world origin (p: where it pushed)
  /// The newest contact with each body: the coupling's damper acts on it within the physics step.
  std::uint64_t contact_seq[kMaxMovingObjects] = {};  // seq of the tick that touched it (0: never)
  Vec3 contact_at_m[kMaxMovingObjects];               // the proxy's surface point
  Vec3 contact_normal[kMaxMovingObjects];             // unit, out of the body toward the proxy
  Vec3 device_velocity_m_per_s[kMaxMovingObjects];
  double contact_force_n[kMaxMovingObjects] = {};  // the push's magnitude that tick
  double contact_stiffness_n_per_m[kMaxMovingObjects] = {};
  /// Grasped: the body is kinematic at held_pose (the object-pose convention) until held drops to
  /// 0, when it is dynamic again with release_velocity; pushes on a held body are ignored.
  std::uint8_t held[kMaxMovingObjects] = {};
  RigidPose held_pose[kMaxMovingObjects];
  Vec3 release_velocity_m_per_s[kMaxMovingObjects];
};

/// The haptic thread's and the physics thread's channels. Neither side ever waits.
struct BodyLink {
  TripleBuffer<ObjectPoses> poses;  // physics → haptic: every body's pose after each step
  TripleBuffer<BodyPushes> pushes;  // haptic → physics
};

/// Counters since the world was built.
struct PhysicsStats {
  std::uint64_t steps = 0;
  std::uint64_t pushes_clamped = 0;  // pushes above max_push_n
  std::uint64_t pushes_dropped = 0;  // non-finite pushes (never reach a body)
  std::uint64_t speeds_clamped = 0;  // body speeds cut to the maximum after a step
};

class PhysicsWorld {
 public:
  PhysicsWorld();
  ~PhysicsWorld();
  PhysicsWorld(PhysicsWorld&&) noexcept;
  PhysicsWorld& operator=(PhysicsWorld&&) noexcept;
  PhysicsWorld(const PhysicsWorld&) = delete;
  PhysicsWorld& operator=(const PhysicsWorld&) = delete;

  /// Whether `scene` has a rigid body with a mass: only such scenes build a physics world.
  [[nodiscard]] static bool needed(const Scene& scene) noexcept;
  /// The bodies at their transforms, at rest. Errors name the object (`objects[3] 'cube':
  /// dynamics.shape box: the mesh has no vertices`, invalid_argument).
  [[nodiscard]] static Result<PhysicsWorld> build(const Scene& scene, const PhysicsOptions& opts = {});

  [[nodiscard]] std::size_t body_count() const noexcept;
  /// The scene object (index into Scene::objects) of body `body`.
  [[nodiscard]] std::uint32_t body_object(std::size_t body) const noexcept;
  /// The body of scene object `scene_index`, -1 when it is none.
  [[nodiscard]] int body_of(std::size_t scene_index) const noexcept;

  /// A force on `body` at world point `at_m` over the next step (non-finite: dropped, counted).
  void push(std::size_t body, const Vec3& force_n, const Vec3& at_m) noexcept;
  /// The link's newest pushes since the last call, as forces over the next step.
  void take_pushes(BodyLink& link) noexcept;
  /// Kinematic objects to their motion's pose at `t_s`, then one step of dt_s.
  void step(double t_s);
  /// take_pushes, step, then every body's pose into the link (one period of the physics thread).
  void step_linked(BodyLink& link, double t_s);

  /// Every body's object pose (the transform's rotation and translation, as HapticWorld and the
  /// render loop place objects), in body order.
  void poses(ObjectPoses& out) const noexcept;
  [[nodiscard]] RigidPose pose(std::size_t body) const noexcept;
  [[nodiscard]] Vec3 centre_of_mass_m(std::size_t body) const noexcept;
  [[nodiscard]] Vec3 velocity_m_per_s(std::size_t body) const noexcept;
  [[nodiscard]] Vec3 angular_velocity_rad_per_s(std::size_t body) const noexcept;
  [[nodiscard]] double mass_kg(std::size_t body) const noexcept;
  /// Held by a grasp (kinematic, following the hand) since the last take_pushes.
  [[nodiscard]] bool held(std::size_t body) const noexcept;
  /// Kinetic energy of every body, J.
  [[nodiscard]] double kinetic_energy_j() const noexcept;
  [[nodiscard]] const PhysicsStats& stats() const noexcept;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace tactus::physics
