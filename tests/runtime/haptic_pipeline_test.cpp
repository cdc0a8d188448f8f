#include "tactus/runtime/haptic_pipeline.hpp"

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "tactus/runtime/devices.hpp"
#include "tactus/sim/falcon_twin.hpp"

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

  explicit Rig(std::size_t record_capacity = 0) {
    DeviceChoice choice;
    choice.glove = "none";  // a glove's I/O thread allocates on its own; count the haptic tick alone
    auto d = open_devices(choice, clock);
    EXPECT_TRUE(d.ok()) << d.error().message;
    dev = std::move(d).value();
    if (dev.on_start) dev.on_start();
    haptics::WorldOptions wo;
    wo.device = dev.force->info();
    auto w = haptics::HapticWorld::build(scene, wo);
    EXPECT_TRUE(w.ok()) << w.error().message;
    records.reserve(record_capacity);
    pipe = std::make_unique<HapticPipeline>(std::move(w).value(), dev.force.get(), dev.mapping, clock, 1e-3,
                                            5'000'000, a, b, record_capacity ? &records : nullptr);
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
  std::array<float, HandPose::kFingers> last{};
  std::uint64_t writes = 0;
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
  rig.pipe->fingers.emplace(std::move(ff).value());
  rig.pipe->glove = &glove;
  rig.pipe->finger_servos = &servos;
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

TEST(HapticPipeline, TicksMakeNoHeapAllocation) {
  Rig rig(4000);
  // Warm up: first contact, first reset, first records.
  for (std::uint64_t i = 0; i < 200; ++i) rig.pipe->tick(rig.clock.now_ns(), i);
  const std::uint64_t before = heap_allocations();
  for (std::uint64_t i = 200; i < 3200; ++i) {
    rig.pipe->tick(rig.clock.now_ns(), i);
    rig.clock.sleep_until_ns(rig.clock.now_ns() + 200'000);  // let the simulated hand move
  }
  EXPECT_EQ(heap_allocations() - before, 0u) << "a haptic tick allocated";
  EXPECT_EQ(rig.records.size(), 3200u);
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

}  // namespace
}  // namespace tactus::runtime
