#include "tactus/runtime/haptic_pipeline.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "alloc_counter.hpp"
#include "tactus/runtime/devices.hpp"
#include "tactus/sim/falcon/twin.hpp"

// Heap allocations are counted by the replaced operator new of tests/support/alloc_counter.cpp.
using tactus::test::heap_allocations;

namespace tactus::runtime {
namespace {

struct Rig {
  Clock& clock = MonotonicClock::instance();
  Scene scene = demo_scene();
  OpenedDevices dev;
  TripleBuffer<Snapshot> a, b;
  std::vector<TickRecord> records;
  std::unique_ptr<HapticPipeline> pipe;

  explicit Rig(std::size_t record_capacity = 0, Scene with = demo_scene(), bool rigid_bodies = false)
      : scene(std::move(with)) {
    DeviceChoice choice;
    choice.glove = "none";  // a glove's I/O thread allocates on its own; count the haptic tick alone
    auto d = open_devices(choice, clock);
    EXPECT_TRUE(d.ok()) << d.error().message;
    dev = std::move(d).value();
    if (dev.on_start) dev.on_start();
    haptics::WorldOptions wo;
    wo.device = dev.force->info();
    wo.rigid_bodies = rigid_bodies;
    auto w = haptics::HapticWorld::build(scene, wo);
    EXPECT_TRUE(w.ok()) << w.error().message;
    records.reserve(record_capacity);
    pipe = std::make_unique<HapticPipeline>(
        std::move(w).value(), LimitedForceOutput(*dev.force), clock,
        HapticPipelineConfig{.dt_s = 1e-3, .watchdog_ns = 5'000'000, .mapping = dev.mapping}, a, b);
    pipe->record_to(record_capacity ? &records : nullptr);
    auto fx = haptics::HapticEffects::build(scene, pipe->world());
    EXPECT_TRUE(fx.ok()) << fx.error().message;
    if (fx.ok()) pipe->set_effects(std::move(fx).value());
  }
};

struct FixedGlove final : HandPoseSource {
  HandPose pose;
  bool read(HandPose& out) noexcept override {
    out = pose;
    return true;
  }
  [[nodiscard]] DeviceState state() const noexcept override { return DeviceState::ok; }
};
struct ServoRecorder final : FingerForceActuator {
  FingerServoInfo info;
  std::array<float, HandPose::kFingers> last{};
  std::uint64_t writes = 0;
  [[nodiscard]] const FingerServoInfo& finger_info() const noexcept override { return info; }
  void write_finger_forces(const std::array<float, HandPose::kFingers>& f) noexcept override {
    last = f;
    ++writes;
  }
};

// With a glove that has finger servos the tick also runs the five fingertip proxies, reads the glove
// and passes the pose on in the snapshot, still without a heap allocation.
TEST(HapticPipeline, FingertipProxiesAndGloveMakeNoHeapAllocation) {
  Rig rig;
  FixedGlove glove;
  glove.pose.valid = true;
  for (auto& f : glove.pose.flexion) f = {0.5f, 0.5f, 0.5f};
  ServoRecorder servos;
  haptics::WorldOptions wo;
  wo.device = rig.dev.force->info();
  auto ff = FingerForces::build(rig.scene, wo);
  ASSERT_TRUE(ff.ok()) << ff.error().message;
  rig.pipe->attach_glove(&glove);
  rig.pipe->attach_finger_servos(std::move(ff).value(), LimitedFingerOutput(servos));
  for (std::uint64_t i = 0; i < 200; ++i) rig.pipe->tick(rig.clock.now_ns(), i);
  const std::uint64_t before = heap_allocations();
  for (std::uint64_t i = 200; i < 3200; ++i) {
    rig.pipe->tick(rig.clock.now_ns(), i);
    rig.clock.sleep_until_ns(rig.clock.now_ns() + 200'000);
  }
  EXPECT_EQ(heap_allocations() - before, 0u) << "a haptic tick with fingertips allocated";
  EXPECT_GE(servos.writes, 3000u) << "the servos get a command every tick";
  const Snapshot& snap = rig.a.read();
  EXPECT_TRUE(snap.glove_ok);
  EXPECT_EQ(snap.hand.flexion[1][0], 0.5f) << "the pose reaches the render loop in the snapshot";
}

// The moving objects' poses go to the render loop in their own triple buffer, at the time of each
// tick's deadline from the first one (a skipped period still passes); a static scene publishes none.
TEST(HapticPipeline, PublishesMovingObjectPosesAtTheDeadlinesTimeWithoutAllocating) {
  Scene scene = demo_scene();
  Motion osc;
  osc.type = MotionType::oscillate;
  osc.axis = {1, 0, 0};
  osc.amplitude_m = 0.05;
  osc.hz = 1.0;
  scene.objects[1].motion = osc;  // the sphere
  Rig rig(0, scene);
  TripleBuffer<ObjectPoses> poses;
  rig.pipe->publish_poses_to(&poses);
  const std::int64_t t0 = 5'000'000'000;
  for (std::uint64_t i = 0; i < 100; ++i)
    rig.pipe->tick(rig.clock.now_ns(), i, t0 + static_cast<std::int64_t>(i) * 1'000'000);
  const std::uint64_t before = heap_allocations();
  // Tick 100 comes 151 periods after the first: 50 were skipped.
  for (std::uint64_t i = 100; i < 1100; ++i)
    rig.pipe->tick(rig.clock.now_ns(), i, t0 + static_cast<std::int64_t>(i + 50) * 1'000'000);
  EXPECT_EQ(heap_allocations() - before, 0u) << "a tick of a moving scene allocated";
  const ObjectPoses& p = poses.read();
  EXPECT_EQ(p.seq, 1100u);
  ASSERT_EQ(p.count, 1u);
  EXPECT_EQ(p.poses[0].object, 1u);
  const double t = 1.149;  // tick 1099's deadline
  EXPECT_NEAR(p.t_s, t, 1e-12);
  const RigidPose want = motion_pose(osc, scene.objects[1].base_pose(), t);
  EXPECT_NEAR(p.poses[0].pose.translation_m.x, want.translation_m.x, 1e-12);
  EXPECT_NE(want.translation_m.x, scene.objects[1].transform.translate_m.x) << "the sphere has moved";

  Rig still;
  TripleBuffer<ObjectPoses> none;
  still.pipe->publish_poses_to(&none);
  for (std::uint64_t i = 0; i < 10; ++i)
    still.pipe->tick(still.clock.now_ns(), i, t0 + static_cast<std::int64_t>(i) * 1'000'000);
  EXPECT_EQ(none.read().seq, 0u) << "a static scene publishes no poses";
}

// The demo's sphere as a rigid body, resting on the floor: every tick places it where the physics
// world last put it and pushes it where the simulated hand comes down on it, without a heap allocation
// (the physics steps between the ticks, outside what is counted, as on its own thread).
TEST(HapticPipeline, TicksWithRigidBodiesMakeNoHeapAllocationAndPushTheTouchedBody) {
  Scene scene = demo_scene();
  scene.objects[1].dynamics = Dynamics{0.5, 0.0, 0.5, BodyShape::sphere};
  Rig rig(0, scene, true);
  auto pw = physics::PhysicsWorld::build(scene);
  ASSERT_TRUE(pw.ok()) << pw.error().message;
  physics::PhysicsWorld& physics = *pw;
  physics::BodyLink link;
  BodyCoupling coupling(scene, physics, link);
  rig.pipe->attach_bodies(&coupling);
  std::uint64_t allocated = 0;
  for (std::uint64_t i = 0; i < 3200; ++i) {
    physics.step_linked(link, static_cast<double>(i) * 1e-3);
    const std::uint64_t before = heap_allocations();
    rig.pipe->tick(rig.clock.now_ns(), i);
    if (i >= 200) allocated += heap_allocations() - before;
    rig.clock.sleep_until_ns(rig.clock.now_ns() + 200'000);
  }
  EXPECT_EQ(allocated, 0u) << "a haptic tick with rigid bodies allocated";
  EXPECT_LT(coupling.totals().impulse_n_s[0].y, -1e-3) << "the hand pressed down on the body";
  EXPECT_LE(rig.pipe->stats().max_force_n, rig.dev.force->info().max_force_n);
}

TEST(HapticPipeline, TicksMakeNoHeapAllocation) {
  Rig rig(4000);
  SpscRing<TickRecord> stream(12);  // a streamed trace too (4096 ticks: none refused here)
  rig.pipe->stream_to(&stream);
  // Warm up: first contact, first reset, first records.
  for (std::uint64_t i = 0; i < 200; ++i) rig.pipe->tick(rig.clock.now_ns(), i);
  const std::uint64_t before = heap_allocations();
  for (std::uint64_t i = 200; i < 3200; ++i) {
    rig.pipe->tick(rig.clock.now_ns(), i);
    rig.clock.sleep_until_ns(rig.clock.now_ns() + 200'000);  // let the simulated hand move
  }
  EXPECT_EQ(heap_allocations() - before, 0u) << "a haptic tick allocated";
  EXPECT_EQ(rig.records.size(), 3200u);
  EXPECT_EQ(rig.pipe->stats().stream_refused, 0u);
  TickRecord rec{};
  std::uint64_t streamed = 0;
  while (stream.pop(rec)) ++streamed;
  EXPECT_EQ(streamed, 3200u);
  // The counter itself works: an allocation is seen.
  const std::uint64_t one_before = heap_allocations();
  auto* volatile p = new int(3);
  const std::uint64_t one_after = heap_allocations();
  delete p;
  EXPECT_GE(one_after - one_before, 1u);
}

TEST(HapticPipeline, PublishesSnapshotsWithIncreasingSequenceAndLimitedForce) {
  Rig rig;
  std::uint64_t last_seq = 0;
  double max_force = 0.0;
  std::uint32_t max_contacts = 0;
  for (std::uint64_t i = 0; i < 2500; ++i) {
    rig.pipe->tick(rig.clock.now_ns(), i);
    rig.clock.sleep_until_ns(rig.clock.now_ns() + 1'000'000);
    ASSERT_TRUE(rig.a.acquire());
    const Snapshot& s = rig.a.front();
    EXPECT_GT(s.seq, last_seq);
    last_seq = s.seq;
    EXPECT_LE(s.t_sample_ns, s.t_force_ns);
    EXPECT_LE(s.t_force_ns, s.t_publish_ns);
    max_force = std::max(max_force, norm(s.force_n));
    max_contacts = std::max(max_contacts, s.contacts);
    EXPECT_LE(norm(s.force_n), rig.dev.force->info().max_force_n + 1e-9);
  }
  // The scripted hand presses into the demo sphere after ~1 s: contact and a push-back force.
  EXPECT_GE(max_contacts, 1u);
  EXPECT_GT(max_force, 0.2);
}

// A scene-level constant effect far stronger than the device reaches it only through the limiter:
// clamped to the device's maximum, ramped in, never changing faster than its rate limit.
TEST(HapticPipeline, EffectsReachTheDeviceOnlyThroughTheLimiter) {
  Scene scene = demo_scene();
  HapticEffect push;
  push.type = EffectType::constant;
  push.force_n = {0.0, 100.0, 0.0};
  scene.effects.push_back(push);
  Rig rig(0, scene);
  ASSERT_EQ(rig.pipe->effects().size(), 1u);
  const DeviceInfo& info = rig.dev.force->info();
  ASSERT_LT(info.max_force_n, 100.0);
  double max_up = 0.0;
  Vec3 last{};
  std::int64_t last_t = 0;
  for (std::uint64_t i = 0; i < 1500; ++i) {
    rig.pipe->tick(rig.clock.now_ns(), i);
    rig.clock.sleep_until_ns(rig.clock.now_ns() + 1'000'000);
    ASSERT_TRUE(rig.a.acquire());
    const Snapshot& s = rig.a.front();
    ASSERT_LE(norm(s.force_n), info.max_force_n + 1e-9) << "tick " << i;
    if (i > 0 && info.max_force_rate_n_per_s > 0.0) {
      const double dt = static_cast<double>(s.t_force_ns - last_t) * 1e-9;
      EXPECT_LE(norm(s.force_n - last), info.max_force_rate_n_per_s * dt + 1e-6) << "tick " << i;
    }
    last = s.force_n;
    last_t = s.t_force_ns;
    max_up = std::max(max_up, s.force_n.y);
  }
  EXPECT_GT(max_up, 0.9 * info.max_force_n) << "the effect's push reached the device, clamped";
}

TEST(HapticPipeline, UnpluggedDeviceGetsNoForceAndTheProxyFollowsTheLastSample) {
  Rig rig;
  for (std::uint64_t i = 0; i < 1500; ++i) {
    rig.pipe->tick(rig.clock.now_ns(), i);
    rig.clock.sleep_until_ns(rig.clock.now_ns() + 1'000'000);
  }
  ASSERT_NE(rig.dev.twin, nullptr);
  rig.dev.twin->unplug();
  rig.pipe->tick(rig.clock.now_ns(), 1500);
  rig.pipe->tick(rig.clock.now_ns(), 1501);
  ASSERT_TRUE(rig.a.acquire());
  EXPECT_NE(rig.a.front().device_state, DeviceState::ok) << "an unplug is seen within a tick or two";
  EXPECT_EQ(rig.a.front().force_n, (Vec3{}));
}

// A device that stops answering (replies 1 s late: stale after 5 ms) while it is pushing into the
// sphere is commanded zero force: the resends that solicit its next reply carry no force either.
TEST(HapticPipeline, AStaleDeviceIsCommandedZeroForce) {
  Rig rig;
  ASSERT_NE(rig.dev.twin, nullptr);
  double pushing = 0.0;
  std::uint64_t i = 0;
  for (; i < 2500; ++i) {
    rig.pipe->tick(rig.clock.now_ns(), i);
    rig.clock.sleep_until_ns(rig.clock.now_ns() + 1'000'000);
    if (i > 1500) pushing = std::max(pushing, norm(rig.dev.twin->motor_force_n()));
  }
  ASSERT_GT(pushing, 0.5) << "the scripted hand presses into the sphere";
  // Pushing right now: a tick this thread was descheduled for more than the device's 5 ms went
  // stale and ramps back in from zero, so tick on until the motors push again (a few seconds at most).
  for (const std::uint64_t until = i + 5000; i < until && norm(rig.dev.twin->motor_force_n()) <= 0.1; ++i) {
    rig.pipe->tick(rig.clock.now_ns(), i);
    rig.clock.sleep_until_ns(rig.clock.now_ns() + 1'000'000);
  }
  ASSERT_GT(norm(rig.dev.twin->motor_force_n()), 0.1);
  rig.dev.twin->set_added_latency_ns(1'000'000'000);
  bool went_stale = false;
  for (const std::uint64_t until = i + 30; i < until; ++i) {
    rig.pipe->tick(rig.clock.now_ns(), i);
    rig.clock.sleep_until_ns(rig.clock.now_ns() + 1'000'000);
    went_stale = went_stale || rig.dev.force->state() == DeviceState::stale;
  }
  ASSERT_TRUE(went_stale);
  ASSERT_EQ(rig.dev.force->state(), DeviceState::stale);
  const auto cmd = rig.dev.twin->last_command();
  EXPECT_EQ(cmd.motor[0], 0);
  EXPECT_EQ(cmd.motor[1], 0);
  EXPECT_EQ(cmd.motor[2], 0);
  EXPECT_LT(norm(rig.dev.twin->motor_force_n()), 1e-9) << "the motors render nothing";
  ASSERT_TRUE(rig.a.acquire());
  EXPECT_EQ(rig.a.front().force_n, (Vec3{}));
}

/// A force device whose state the test sets, with samples that always look fresh (so the limiter's
/// own staleness check does not see a thing): what reaches it depends on the state alone.
struct ScriptedDevice final : ForceDevice {
  DeviceInfo inf;
  Vec3 position;
  DeviceState st = DeviceState::ok;
  Clock* clock = nullptr;
  std::uint64_t seq = 0;
  std::uint64_t writes = 0;
  Vec3 last_force{};
  ScriptedDevice() {
    inf.name = "scripted";
    inf.max_force_n = 8.0;
    inf.max_stiffness_n_per_m = 2000.0;
    inf.max_damping_n_s_per_m = 5.0;
  }
  bool read(DeviceSample& out) noexcept override {
    out.t_ns = clock->now_ns();
    out.position_m = position;
    out.velocity_m_per_s = {};
    out.seq = ++seq;
    out.valid = true;
    return true;
  }
  [[nodiscard]] DeviceState state() const noexcept override { return st; }
  [[nodiscard]] const DeviceInfo& info() const noexcept override { return inf; }
  bool write_force(const Vec3& f) noexcept override {
    last_force = f;
    ++writes;
    return true;
  }
};

// A device that says it is stale is sent zero force at once (it may still be listening: a Falcon
// whose replies are late keeps applying its last command), not left with the last force.
TEST(HapticPipeline, ADeviceThatGoesStaleIsSentZeroForceAtOnce) {
  Clock& clock = MonotonicClock::instance();
  ScriptedDevice dev;
  dev.clock = &clock;
  Scene scene = demo_scene();
  haptics::WorldOptions wo;
  wo.device = dev.info();
  auto w = haptics::HapticWorld::build(scene, wo);
  ASSERT_TRUE(w.ok()) << w.error().message;
  TripleBuffer<Snapshot> a, b;
  DeviceMapping mapping;  // device frame = world frame
  HapticPipeline pipe(std::move(w).value(), LimitedForceOutput(dev), clock,
                      {.dt_s = 1e-3, .watchdog_ns = 5'000'000, .mapping = mapping}, a, b);
  // Start above the demo sphere's top, then press 5 mm into it for a second.
  const Vec3 top{0.0, 0.05, 0.0};  // the demo sphere's top, world frame
  dev.position = top + Vec3{0, 0.02, 0};
  for (std::uint64_t i = 0; i < 50; ++i) pipe.tick(clock.now_ns(), i);
  dev.position = top - Vec3{0, 0.005, 0};
  for (std::uint64_t i = 50; i < 1050; ++i) {
    pipe.tick(clock.now_ns(), i);
    clock.sleep_until_ns(clock.now_ns() + 1'000'000);
  }
  ASSERT_GT(norm(dev.last_force), 0.5) << "pressing into the sphere";
  dev.st = DeviceState::stale;
  const std::uint64_t writes = dev.writes;
  pipe.tick(clock.now_ns(), 1050);
  EXPECT_GT(dev.writes, writes) << "a stale device is written to";
  EXPECT_EQ(dev.last_force, (Vec3{})) << "and what it gets is zero";
  dev.st = DeviceState::lost;
  const std::uint64_t lost_writes = dev.writes;
  pipe.tick(clock.now_ns(), 1051);
  EXPECT_EQ(dev.writes, lost_writes) << "nothing is written to a lost device";
}

}  // namespace
}  // namespace tactus::runtime
