// The haptic world: every touchable object of a scene as a BVH in world coordinates, a sphere
// proxy (god object) constrained against their faces, edges and vertices, and the force response.
// build() is setup code (allocates, returns Result); tick() and reset() are real-time.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tactus/core/device.hpp"
#include "tactus/core/result.hpp"
#include "tactus/core/scene.hpp"
#include "tactus/core/vec.hpp"
#include "tactus/haptics/bvh.hpp"
#include "tactus/haptics/stability.hpp"

namespace tactus::haptics {

struct WorldOptions {
  bool use_float = false;  // geometry queries in single precision (proxy state stays double)
  bool use_bvh = true;     // false: test every triangle (reference and benchmarks)
  /// Sweeps are served from a per-object cache of the triangles within proxy radius + this
  /// margin of a recent motion while the motion stays inside it (same results as the full walk,
  /// bit for bit); 0 turns the cache off. Only with use_bvh.
  double query_cache_margin_m = 0.002;
  bool rebase_origin = true;  // store each object's geometry relative to its own centre
  bool friction = true;       // Coulomb friction from the materials
  /// While in contact, decide stick/slip from the frictionless goal on the planes the proxy rests
  /// on and sweep only the motion the proxy then makes (one short sweep); the sweep to the
  /// frictionless goal and back runs only when that motion hits something. false: always sweep
  /// to the frictionless goal first and back to the friction cone (the earlier algorithm). The
  /// two agree bit for bit on every tick where neither long sweep would touch anything; where
  /// one would (a facet ahead of a concave crease), the prediction keeps the proxy where it
  /// is instead of anchoring it on the crease (tests/haptics/friction_predict_test.cpp).
  bool friction_predict = true;
  bool force_shading = true;  // honour each material's force_shading flag
  int max_iterations = 8;     // sweep/solve rounds per tick (each adds at most one constraint)
  /// A moving object whose surface moves farther than this speed × the tick in one tick (a jump:
  /// an application putting it elsewhere with set_object_pose) is taken as teleported: it neither
  /// carries the proxy resting on it nor pushes one it lands on, and gives no surface velocity to
  /// damping and friction. Without the cap a jump drags the proxy along and the device's hand
  /// after it at the limiter's full force. 10 m/s, 1 cm a tick at 1 kHz: faster than a hand moves.
  double max_carry_speed_m_per_s = 10.0;
  /// true: a rigid body (`dynamics` with a mass) is a moving object whose pose the caller sets
  /// before every tick with set_object_pose, from the physics world (tactus::physics); false:
  /// such a scene is refused (ErrorCode::unimplemented), never treated as static.
  bool rigid_bodies = false;
  std::optional<double> proxy_radius_m;  // overrides scene.haptics.proxy_radius_m

  // Time-domain passivity observer / controller (Hannaford & Ryu). The observer pairs each
  // observed device displacement with the force commanded `passivity_delay_ticks` + 1 ticks
  // earlier (the transport delay of the device's position, in ticks).
  bool passivity_controller = false;
  int passivity_delay_ticks = 0;
  double passivity_max_damping_n_s_per_m = 100.0;

  // Sampled-wall stability check of every material against `device` at `rate_hz`.
  StabilityPolicy stability = StabilityPolicy::off;
  DeviceInfo device;
  double rate_hz = 1000.0;
};

struct TickOutput {
  Vec3 proxy_m;
  Vec3 force_n;
  std::uint32_t contacts = 0;                // constraints active at the final proxy position (0..3)
  std::int32_t object = -1;                  // index (into object names) of the main contact, -1 when free
  std::uint32_t iterations = 0;              // sweep rounds used this tick
  bool stuck = false;                        // friction held the proxy (static cone)
  double passivity_damping_n_s_per_m = 0.0;  // damping the passivity controller added this tick
};

/// Counters of the proxy's geometry queries over every object, since the world was built.
struct QueryStats {
  std::uint64_t cache_fills = 0;      // sphere queries run to refill a sweep cache
  std::uint64_t cache_overflows = 0;  // fills with more triangles than the cache holds
  std::uint64_t cache_served = 0;     // sweeps answered from a cache
  std::uint64_t full_walks = 0;       // sweeps a cache could not serve (walked the hierarchy);
                                      // with the cache off (margin 0) every sweep walks, uncounted
};

struct ObjectInfo {
  std::string name;
  HapticMaterial material;  // after the stability policy
  BvhStats bvh;
};

class HapticWorld {
 public:
  HapticWorld();
  ~HapticWorld();
  HapticWorld(HapticWorld&&) noexcept;
  HapticWorld& operator=(HapticWorld&&) noexcept;
  HapticWorld(const HapticWorld&) = delete;
  HapticWorld& operator=(const HapticWorld&) = delete;

  /// Only objects with a `haptic` block; meshes transformed to world coordinates (double), a
  /// moving object's at its transform (its rest pose). Rigid bodies (`dynamics` with a mass) are
  /// moving objects placed by the caller with WorldOptions::rigid_bodies, refused without it.
  [[nodiscard]] static Result<HapticWorld> build(const Scene& scene, const WorldOptions& opts = {});

  /// Moving objects (a scene's `motion`): places each at its pose for time `t_s` (seconds from the
  /// session's or replay's first tick); the next tick() carries and pushes the proxy by the
  /// motion since the last tick. Does nothing in a world without moving objects. Real-time.
  void set_time(double t_s) noexcept;
  /// Every moving object of the scene (touchable or only drawn): the pose at the last set_time().
  void object_poses(ObjectPoses& out) const noexcept;
  /// Scene objects with a motion (0: a static world, whose tick is the static code).
  [[nodiscard]] std::size_t moving_object_count() const noexcept;
  /// Kinematic control of a moving object (`scene_index` into Scene::objects): from now on it is at
  /// `pose` (rotation and translation; its scale stays) whatever its motion says, and the next
  /// tick() carries and pushes the proxy by the change, like a motion's. A rigid body is placed
  /// this way every tick. False (nothing changed) for an object that does not move or a
  /// non-finite pose. Real-time (a scan of the moving objects).
  bool set_object_pose(std::size_t scene_index, const RigidPose& pose) noexcept;
  /// Replaces touchable object `object`'s haptic material (index into objects()); the next tick's
  /// force uses it. False for an index out of range. Real-time.
  bool set_material(std::size_t object, const HapticMaterial& material) noexcept;
  /// The touchable objects the proxy rested on at the end of the last tick (at most 3, no
  /// repeats), written to `out`; returns how many. Real-time.
  std::size_t touched_objects(std::array<std::int32_t, 3>& out) const noexcept;

  /// Real-time: no allocation, lock, exception, logging or unbounded loop. World-frame device
  /// position and velocity; dt_s is the tick period.
  TickOutput tick(const Vec3& device_pos_m, const Vec3& device_vel_m_per_s, double dt_s) noexcept;

  /// After the force is sent: refills the query caches around where the next tick's motion is
  /// expected (never changes a result; real-time safe).
  void prepare_next_tick() noexcept;

  /// Puts the proxy at the device, or pushed out to the nearest free spot when the device is
  /// within the proxy radius of a surface's front side. Clears friction and passivity state.
  void reset(const Vec3& device_pos_m) noexcept;

  [[nodiscard]] double proxy_radius_m() const noexcept;
  [[nodiscard]] std::size_t object_count() const noexcept;
  [[nodiscard]] const std::vector<ObjectInfo>& objects() const noexcept;
  /// Setup-time findings (stability warnings, dropped triangles), one line each.
  [[nodiscard]] const std::vector<std::string>& warnings() const noexcept;
  [[nodiscard]] Vec3 proxy_m() const noexcept;
  /// Energy the observer has seen the world absorb, J (negative: it generated energy).
  [[nodiscard]] double passivity_energy_j() const noexcept;
  /// Ticks that got a non-finite device position/velocity or period (force zero, proxy held).
  [[nodiscard]] std::uint64_t bad_input_count() const noexcept;
  /// Real-time safe (reads counters).
  [[nodiscard]] QueryStats query_stats() const noexcept;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace tactus::haptics
