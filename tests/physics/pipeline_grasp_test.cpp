// Grasping through the whole haptic pipeline: a glove with finger servos closes its thumb and index
// around a graspable ball; the fingertip proxies touch it where the physics thread put it, the
// pinch takes it, the ball follows the moving hand, the servos resist the fingers on it, and when
// the hand opens the ball falls to the floor. Physics steps between the ticks on this thread.
#include <gtest/gtest.h>

#include <array>
#include <memory>
#include <optional>

#include "tactus/core/clock.hpp"
#include "tactus/core/hand_model.hpp"
#include "tactus/core/mesh.hpp"
#include "tactus/physics/physics_world.hpp"
#include "tactus/runtime/haptic_pipeline.hpp"

namespace tactus::runtime {
namespace {

/// A force device whose grip is where the test puts it.
class HeldDevice final : public ForceDevice {
 public:
  explicit HeldDevice(Clock& clock) : clock_(clock) {
    info_.max_force_n = 10.0;
    info_.max_force_rate_n_per_s = 1000.0;
    info_.max_stiffness_n_per_m = 5000.0;
  }
  bool read(DeviceSample& out) noexcept override {
    out.t_ns = clock_.now_ns();
    out.position_m = position_m;
    out.velocity_m_per_s = {};
    out.seq = ++seq_;
    out.valid = true;
    return true;
  }
  [[nodiscard]] DeviceState state() const noexcept override { return DeviceState::ok; }
  [[nodiscard]] const DeviceInfo& info() const noexcept override { return info_; }
  bool write_force(const Vec3&) noexcept override { return true; }
  Vec3 position_m;

 private:
  Clock& clock_;
  DeviceInfo info_;
  std::uint64_t seq_ = 0;
};

struct Glove final : HandPoseSource {
  HandPose pose;
  bool read(HandPose& out) noexcept override {
    out = pose;
    return true;
  }
  [[nodiscard]] DeviceState state() const noexcept override { return DeviceState::ok; }
  /// Thumb and index flexed by `thumb` and `index` at every joint, the other fingers straight.
  void pinch(float thumb, float index) {
    pose.valid = true;
    for (auto& f : pose.flexion) f = {0.0f, 0.0f, 0.0f};
    pose.flexion[0] = {thumb, thumb, thumb};
    pose.flexion[1] = {index, index, index};
  }
};

struct Servos final : FingerForceActuator {
  FingerServoInfo info;
  std::array<float, HandPose::kFingers> last{};
  [[nodiscard]] const FingerServoInfo& finger_info() const noexcept override { return info; }
  void write_finger_forces(const std::array<float, HandPose::kFingers>& f) noexcept override { last = f; }
};

// The hand model's thumb and index close on different arcs (tactus/core/hand_model.hpp): closed
// to these flexions from 0.4 (open) their tips end on opposite sides of the ball, 2 mm into it,
// and neither passes closer to its centre on the way.
constexpr float kOpen = 0.4f;
constexpr float kThumbClosed = 0.52f;
constexpr float kIndexClosed = 0.60f;

HandPose closed_pose() {
  HandPose p;
  for (auto& f : p.flexion) f = {0.0f, 0.0f, 0.0f};
  p.flexion[0] = {kThumbClosed, kThumbClosed, kThumbClosed};
  p.flexion[1] = {kIndexClosed, kIndexClosed, kIndexClosed};
  return p;
}

/// Between the closed thumb and index tips (the device at the origin): the ball's centre.
Vec3 pinch_point() {
  const auto tips = fingertips_m(closed_pose(), kHandAboveDevice);
  return (tips[0] + tips[1]) * 0.5;
}

/// 2 mm less than reaches both closed tips (radius 8 mm).
double ball_radius() {
  const auto tips = fingertips_m(closed_pose(), kHandAboveDevice);
  return 0.5 * norm(tips[0] - tips[1]) + 0.002 - FingerForceOptions{}.fingertip_radius_m;
}

/// A graspable ball on a thin post (a physics collider only: no finger touches it) at the
/// pinch point, a floor 10 cm below (a collider too).
Scene ball_scene() {
  Scene s;
  const Vec3 c = pinch_point();
  SceneObject ball;
  ball.name = "ball";
  const double r = ball_radius();
  ball.mesh = make_sphere(r, 24, 12);
  ball.transform.translate_m = c;
  HapticMaterial h;
  h.stiffness_n_per_m = 800.0;
  ball.haptic = h;
  ball.dynamics = Dynamics{0.1, 0.0, 0.8, BodyShape::sphere};
  ball.graspable = true;
  s.objects.push_back(std::move(ball));
  SceneObject post;
  post.name = "post";
  post.mesh = make_box(0.004, 0.05, 0.004);
  post.transform.translate_m = c - Vec3{0.0, r + 0.025, 0.0};
  post.dynamics = Dynamics{0.0, 0.0, 1.0, BodyShape::mesh};
  s.objects.push_back(std::move(post));
  SceneObject floor;
  floor.name = "floor";
  floor.mesh = make_plate(1.0, 1.0, 0.02);
  floor.transform.translate_m = c - Vec3{0.0, 0.1 + 0.01, 0.0};
  floor.dynamics = Dynamics{0.0, 0.0, 1.0, BodyShape::mesh};
  s.objects.push_back(std::move(floor));
  return s;
}

TEST(PipelineGrasp, TheGloveTakesABallCarriesItAndLetsItFall) {
  ManualClock clock{1'000'000'000};
  HeldDevice device(clock);
  Glove glove;
  Servos servos;
  const Scene scene = ball_scene();
  haptics::WorldOptions wo;
  wo.device = device.info();
  wo.rigid_bodies = true;
  auto world = haptics::HapticWorld::build(scene, wo);
  ASSERT_TRUE(world.ok()) << world.error().message;
  auto fingers = FingerForces::build(scene, wo);
  ASSERT_TRUE(fingers.ok()) << fingers.error().message;
  auto physics = physics::PhysicsWorld::build(scene);
  ASSERT_TRUE(physics.ok()) << physics.error().message;
  physics::BodyLink link;
  BodyCoupling coupling(scene, *physics, link);
  TripleBuffer<Snapshot> a, b;
  HapticPipeline pipe(std::move(world).value(), LimitedForceOutput(device), clock, HapticPipelineConfig{}, a, b);
  pipe.attach_glove(&glove);
  pipe.attach_finger_servos(std::move(fingers).value(), LimitedFingerOutput(servos));
  pipe.attach_bodies(&coupling);
  std::uint64_t i = 0;
  auto tick = [&] {
    physics->step_linked(link, static_cast<double>(i) * 1e-3);
    clock.advance_ns(1'000'000);
    pipe.tick(clock.now_ns(), i++, clock.now_ns());
  };
  const Vec3 start = physics->centre_of_mass_m(0);
  // Open, then the thumb and index close over 0.3 s and hold.
  glove.pinch(kOpen, kOpen);
  for (int k = 0; k < 100; ++k) tick();
  for (int k = 0; k <= 300; ++k) {
    const float u = static_cast<float>(k) / 300.0f;
    glove.pinch(kOpen + (kThumbClosed - kOpen) * u, kOpen + (kIndexClosed - kOpen) * u);
    tick();
  }
  for (int k = 0; k < 100; ++k) tick();
  ASSERT_EQ(pipe.grasp().held(), 0) << "the pinch took the ball";
  EXPECT_TRUE(physics->held(0));
  EXPECT_LT(norm(physics->centre_of_mass_m(0) - start), 0.005) << "taken where it was, not knocked away";
  EXPECT_GT(servos.last[0], 0.0f) << "the thumb's servo resists on the ball";
  EXPECT_GT(servos.last[1], 0.0f) << "the index's servo resists on the ball";
  const Vec3 taken = physics->centre_of_mass_m(0);
  // The hand moves 6 cm along x in 0.6 s: the ball goes with it, off its post.
  for (int k = 1; k <= 600; ++k) {
    device.position_m = {0.06 * k / 600.0, 0.0, 0.0};
    tick();
  }
  for (int k = 0; k < 10; ++k) tick();
  const Vec3 carried = physics->centre_of_mass_m(0);
  EXPECT_NEAR(carried.x - taken.x, 0.06, 1e-4);
  EXPECT_NEAR(carried.y, taken.y, 1e-4);
  EXPECT_NEAR(carried.z, taken.z, 1e-4);
  // The hand opens: the pinch is lost, the ball is let go and falls 10 cm to the floor.
  glove.pinch(0.0f, 0.0f);
  for (int k = 0; k < 1500; ++k) tick();
  EXPECT_EQ(pipe.grasp().held(), -1);
  EXPECT_EQ(pipe.grasp().releases(), 1u);
  EXPECT_FALSE(physics->held(0));
  const Vec3 landed = physics->centre_of_mass_m(0);
  EXPECT_NEAR(landed.y, start.y - 0.1 + ball_radius(), 0.002) << "it lies on the floor (its top 10 cm below the ball)";
  EXPECT_NEAR(landed.x, carried.x, 0.03) << "below where the hand let go";
}

}  // namespace
}  // namespace tactus::runtime
