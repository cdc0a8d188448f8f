// The haptic tick: read the device sample → map to the world → proxy and force response → safety
// limiter → watchdog → write the force → publish snapshots. Everything it touches is allocated
// before the loop starts: tick() makes no heap allocation, takes no lock, logs nothing and never
// throws (tests/runtime checks the allocation rule by counting operator new calls). What the tick
// does not need for force (a simulated device's ground truth, fault injection) stays outside it:
// observers of its records and decorators of its device.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "tactus/core/clock.hpp"
#include "tactus/core/device.hpp"
#include "tactus/core/snapshot.hpp"
#include "tactus/core/spsc_ring.hpp"
#include "tactus/core/stats.hpp"
#include "tactus/core/triple_buffer.hpp"
#include "tactus/haptics/effects.hpp"
#include "tactus/haptics/world.hpp"
#include "tactus/runtime/body_coupling.hpp"
#include "tactus/runtime/finger_forces.hpp"
#include "tactus/runtime/grasp.hpp"
#include "tactus/runtime/limited_output.hpp"
#include "tactus/runtime/session.hpp"

namespace tactus::runtime {

struct HapticPipelineConfig {
  double dt_s = 1e-3;                    // the tick period
  std::int64_t watchdog_ns = 5'000'000;  // a tick that has run longer than this sends zero force
  DeviceMapping mapping;                 // device frame → world frame
};

/// Sees every tick record before it is kept or streamed, on the haptic thread, once the force is
/// out and the snapshots are published, and may complete it (TickRecord::true_device_m). It keeps
/// the tick's rules: no allocation, lock, logging, exception or unbounded loop.
class TickRecordObserver {
 public:
  virtual ~TickRecordObserver() = default;
  virtual void on_record(TickRecord& record) noexcept = 0;
};

/// What a TickHook sees of a tick once its force is out and its snapshots are published.
struct TickOutcome {
  std::uint64_t index = 0;
  std::int64_t wake_ns = 0;
  std::int64_t t_sample_ns = 0;
  Vec3 device_m;  // world frame
  Vec3 proxy_m;
  Vec3 force_n;  // the command sent (after the limiter)
  std::uint32_t contacts = 0;
  DeviceState state = DeviceState::ok;
  bool usable = false;               // a valid sample from a device in state ok: the world ticked
  std::uint32_t device_buttons = 0;  // the force device's newest sample
  const HandPose* hand = nullptr;    // the glove's newest pose; nullptr without a glove
  bool glove_ok = false;
  const haptics::HapticWorld* world = nullptr;
  /// The rigid body the glove's hand holds (index into Scene::objects), -1 when none.
  std::int32_t held_object = -1;
  /// The fingertips' worlds (thumb..pinky) with a glove's finger servos, else nullptr.
  const std::array<haptics::HapticWorld, HandPose::kFingers>* fingers = nullptr;
};

/// An application stage attached to the loop (tactus::app): it changes the worlds at the start of
/// every tick and sees every tick's outcome at its end, on the haptic thread under the tick's rules
/// (no allocation, lock, logging, exception or unbounded loop; bounded work per tick).
class TickHook {
 public:
  virtual ~TickHook() = default;
  /// Before the world moves: `fingers` are the fingertips' worlds (nullptr without finger servos),
  /// `effects` the pipeline's haptic effects.
  virtual void before_tick(haptics::HapticWorld& world, std::array<haptics::HapticWorld, HandPose::kFingers>* fingers,
                           haptics::HapticEffects& effects) noexcept = 0;
  virtual void after_tick(const TickOutcome& tick) noexcept = 0;
};

/// What the pipeline measured (the haptic thread's: read it once the thread stopped).
struct HapticPipelineStats {
  Histogram input_to_force_ns;  // sample timestamp → force written, once per new sample
  std::uint64_t watchdog_trips = 0;
  std::uint64_t lost_ticks = 0;      // ticks without a usable sample
  std::uint64_t stream_refused = 0;  // records a full stream ring refused
  double max_force_n = 0.0;
  std::array<float, HandPose::kFingers> max_finger_force01{};
};

class HapticPipeline {
 public:
  HapticPipeline(haptics::HapticWorld world, LimitedForceOutput force, Clock& clock, const HapticPipelineConfig& config,
                 TripleBuffer<Snapshot>& to_render, TripleBuffer<Snapshot>& to_supervisor) noexcept;

  /// Keeps each tick's record in `records` while it has room (reserved by the caller: it never
  /// grows inside a tick); nullptr keeps none.
  void record_to(std::vector<TickRecord>* records) noexcept { records_ = records; }
  /// Pushes each tick's record into `ring` (a streamed trace, drained by another thread); a full
  /// ring refuses the record and it is counted.
  void stream_to(SpscRing<TickRecord>* ring) noexcept { stream_ = ring; }
  void observe_records(TickRecordObserver* observer) noexcept { record_observer_ = observer; }
  /// An application stage's hook, called at the start and the end of every tick; nullptr (the
  /// default) calls nothing.
  void attach_hook(TickHook* hook) noexcept { hook_ = hook; }
  /// The glove: this thread is its single consumer (the pose goes to the render loop in the
  /// snapshot).
  void attach_glove(HandPoseSource* glove) noexcept { glove_ = glove; }
  /// With the glove's finger servos, the fingertip proxies drive them every tick.
  void attach_finger_servos(FingerForces fingers, LimitedFingerOutput servos);
  /// Publishes the moving objects' poses every tick (the render loop is the buffer's one reader).
  /// Only a world with moving objects has any; a static scene's tick never touches the buffer.
  void publish_poses_to(TripleBuffer<ObjectPoses>* poses) noexcept { poses_ = poses; }
  /// The rigid bodies: every tick places them where the physics thread last put them (in the
  /// fingertips' worlds too) and pushes the ones the proxy and the fingertips touch; with finger
  /// servos the glove's hand grasps graspable ones (Grasp). nullptr: a scene without them.
  void attach_bodies(BodyCoupling* bodies) noexcept { bodies_ = bodies; }
  /// The scene's haptic effects: their force is added to the world's before the limiter.
  void set_effects(haptics::HapticEffects effects) noexcept { effects_ = std::move(effects); }
  [[nodiscard]] const haptics::HapticEffects& effects() const noexcept { return effects_; }

  /// One tick: woken at `wake_ns` for the period ending at `deadline_ns` (0 when not known).
  void tick(std::int64_t wake_ns, std::uint64_t index, std::int64_t deadline_ns = 0) noexcept;

  [[nodiscard]] const haptics::HapticWorld& world() const noexcept { return world_; }
  [[nodiscard]] LimitedForceOutput& force_output() noexcept { return force_; }
  [[nodiscard]] const LimitedForceOutput& force_output() const noexcept { return force_; }
  [[nodiscard]] const HapticPipelineStats& stats() const noexcept { return stats_; }
  [[nodiscard]] bool has_glove() const noexcept { return glove_ != nullptr; }
  [[nodiscard]] bool drives_finger_servos() const noexcept { return fingers_.has_value(); }
  [[nodiscard]] const Grasp& grasp() const noexcept { return grasp_; }

 private:
  /// The device's side of a tick: its sample in the world and what the world made of it.
  struct Sensed {
    bool fresh = false;   // a new sample was read
    bool usable = false;  // a valid sample from a device in state ok
    DeviceState state = DeviceState::ok;
    Vec3 device_world_m;
    haptics::TickOutput out{};
  };
  struct GloveRead {
    bool ok = false;
    std::array<float, HandPose::kFingers> finger_force01{};
  };

  Sensed sense(std::int64_t wake_ns) noexcept;
  void guard_deadline(std::int64_t wake_ns) noexcept;
  GloveRead read_glove(const Sensed& sensed) noexcept;
  void publish(std::uint64_t index, std::int64_t t_force_ns, const Sensed& sensed, const GloveRead& glove) noexcept;
  /// The proxies' pushes on the bodies, the grasp, and the totals handed to the physics thread.
  void push_bodies(const Sensed& sensed, const GloveRead& glove) noexcept;
  /// The moving objects' time of this tick: seconds from the first tick's deadline (a skipped
  /// period still passes), from the tick index where the deadline is not known.
  [[nodiscard]] double motion_time(std::uint64_t index, std::int64_t deadline_ns) noexcept;
  void record(std::int64_t wake_ns, std::int64_t t_force_ns, std::int64_t deadline_ns, const Sensed& sensed) noexcept;
  void tell_hook(std::uint64_t index, std::int64_t wake_ns, const Sensed& sensed, const GloveRead& glove) noexcept;

  haptics::HapticWorld world_;
  haptics::HapticEffects effects_;
  std::int64_t first_wake_ns_ = -1;  // the first tick's (the effects' time origin)
  LimitedForceOutput force_;
  Clock& clock_;
  HapticPipelineConfig config_;
  TripleBuffer<Snapshot>& to_render_;
  TripleBuffer<Snapshot>& to_supervisor_;
  std::vector<TickRecord>* records_ = nullptr;
  SpscRing<TickRecord>* stream_ = nullptr;
  TickRecordObserver* record_observer_ = nullptr;
  TickHook* hook_ = nullptr;
  HandPoseSource* glove_ = nullptr;
  std::optional<FingerForces> fingers_;
  std::optional<LimitedFingerOutput> finger_servos_;
  HandPose hand_;
  DeviceSample sample_;
  std::uint64_t last_sample_seq_ = ~std::uint64_t{0};
  bool moving_ = false;  // the world has moving objects
  std::int64_t first_deadline_ns_ = -1;
  TripleBuffer<ObjectPoses>* poses_ = nullptr;
  BodyCoupling* bodies_ = nullptr;
  Grasp grasp_;
  bool was_ok_ = false;
  HapticPipelineStats stats_;
};

}  // namespace tactus::runtime
