// Grasping: a graspable body pinched between the thumb and a finger is carried with the palm and,
// when the hand opens, let go to fall and land. The fingertips' contacts are given directly (what
// FingerForces' proxies report), the body's motion is the physics world's, through the same
// BodyCoupling the haptic pipeline uses.
#include <gtest/gtest.h>

#include <array>
#include <memory>

#include "scenes.hpp"
#include "tactus/physics/physics_world.hpp"
#include "tactus/runtime/body_coupling.hpp"
#include "tactus/runtime/grasp.hpp"

namespace tactus::runtime {
namespace {

using physics::PhysicsWorld;
using test::floor_and;
using test::scene_or_die;

constexpr double kDt = 1e-3;

/// A 4 cm, 0.1 kg cube on the floor, a quarter metre left of its centre (touchable object 1: the
/// floor is 0), graspable or not.
std::string cube_scene(bool graspable) {
  return floor_and(R"({"name": "cube", "mesh": {"builtin": "box", "size": [0.04, 0.04, 0.04]},
      "transform": {"translate": [-0.25, 0.02, 0]}, "haptic": {"stiffness": 800},
      "dynamics": {"mass_kg": 0.1, "friction": 0.5, "shape": "box"}, "graspable": )" +
                   std::string(graspable ? "true" : "false") + "}");
}

struct Rig {
  explicit Rig(bool graspable = true) : scene(scene_or_die(cube_scene(graspable))) {
    auto p = PhysicsWorld::build(scene);
    EXPECT_TRUE(p.ok());
    physics.emplace(std::move(p).value());
    coupling.emplace(scene, *physics, *link);
  }
  /// One physics step, then the haptic thread's grasp tick with `contacts` and the palm at `palm`.
  void tick(const std::array<FingerContact, HandPose::kFingers>& contacts, const Vec3& palm) {
    physics->step_linked(*link, t);
    coupling->acquire();
    grasp.tick(contacts, palm, kDt, *coupling);
    coupling->publish();
    t += kDt;
  }
  Scene scene;
  std::unique_ptr<physics::BodyLink> link = std::make_unique<physics::BodyLink>();
  std::optional<PhysicsWorld> physics;
  std::optional<BodyCoupling> coupling;
  Grasp grasp;
  double t = 0.0;
};

/// Thumb on the cube's −x face, index on its +x face, each pressed with `n` newtons.
std::array<FingerContact, HandPose::kFingers> pinch(double n, bool opposed = true) {
  std::array<FingerContact, HandPose::kFingers> c{};
  c[0] = {1, {-n, 0, 0}};
  c[1] = {1, {opposed ? n : -n, 0, 0}};
  return c;
}

TEST(Grasp, APinchedCubeIsCarriedHalfAMetreAndWhenReleasedFallsAndLands) {
  Rig r;
  const Vec3 palm0{-0.25, 0.07, 0};
  for (int i = 0; i < 200; ++i) r.tick({}, palm0);  // resting
  const Vec3 rest = r.physics->centre_of_mass_m(0);
  r.tick(pinch(1.0), palm0);
  ASSERT_EQ(r.grasp.held(), 0) << "the pinch took the cube";
  // Up 10 cm in 0.5 s, then 0.5 m along x in 1 s, the pinch held.
  Vec3 palm = palm0;
  for (int i = 1; i <= 1500; ++i) {
    palm = i <= 500 ? palm0 + Vec3{0, 0.1 * i / 500.0, 0} : palm0 + Vec3{0.5 * (i - 500) / 1000.0, 0.1, 0};
    r.tick(pinch(1.0), palm);
    ASSERT_TRUE(r.physics->held(0));
  }
  for (int i = 0; i < 5; ++i) r.tick(pinch(1.0), palm);  // still a moment: the poses catch up
  const Vec3 carried = r.physics->centre_of_mass_m(0);
  EXPECT_NEAR(carried.x, rest.x + 0.5, 1e-6);
  EXPECT_NEAR(carried.y, rest.y + 0.1, 1e-6);
  EXPECT_NEAR(carried.z, rest.z, 1e-6);
  // The hand opens: after release_ticks without the pinch it lets go, and the cube falls 10 cm.
  for (int i = 0; i < GraspOptions{}.release_ticks - 1; ++i) r.tick({}, palm);
  EXPECT_EQ(r.grasp.held(), 0) << "held through a short loss of the pinch";
  r.tick({}, palm);
  EXPECT_EQ(r.grasp.held(), -1);
  EXPECT_EQ(r.grasp.releases(), 1u);
  double lowest = 1.0;
  for (int i = 0; i < 1500; ++i) {
    r.tick({}, palm);
    lowest = std::min(lowest, r.physics->centre_of_mass_m(0).y);
  }
  EXPECT_FALSE(r.physics->held(0));
  const Vec3 landed = r.physics->centre_of_mass_m(0);
  EXPECT_NEAR(landed.y, 0.02, 1e-3) << "it lies on the floor";
  EXPECT_GT(lowest, 0.017) << "through the floor";
  // Landing flat at 1.4 m/s, Bullet's push out of the floor (Baumgarte, below its split-impulse
  // depth) bounces it a little and it tips onto its side: it lies within a few centimetres of
  // where the hand let go (2.5 cm here).
  EXPECT_NEAR(landed.x, rest.x + 0.5, 0.05) << "it fell where the hand let go";
  EXPECT_LT(norm(r.physics->velocity_m_per_s(0)), 1e-2);
}

TEST(Grasp, OnlyAnOpposedPinchOfAGraspableBodyGrasps) {
  {
    Rig r;
    for (int i = 0; i < 50; ++i) r.tick(pinch(1.0, false), {0, 0.07, 0});  // both push from one side
    EXPECT_EQ(r.grasp.held(), -1);
    for (int i = 0; i < 50; ++i) r.tick(pinch(0.1), {0, 0.07, 0});  // too light a pinch
    EXPECT_EQ(r.grasp.held(), -1);
    std::array<FingerContact, HandPose::kFingers> thumb_only{};
    thumb_only[0] = {1, {-1, 0, 0}};
    for (int i = 0; i < 50; ++i) r.tick(thumb_only, {0, 0.07, 0});
    EXPECT_EQ(r.grasp.held(), -1);
    std::array<FingerContact, HandPose::kFingers> on_floor{};  // the floor is no body
    on_floor[0] = {0, {-1, 0, 0}};
    on_floor[1] = {0, {1, 0, 0}};
    for (int i = 0; i < 50; ++i) r.tick(on_floor, {0, 0.07, 0});
    EXPECT_EQ(r.grasp.held(), -1);
    EXPECT_EQ(r.grasp.grasps(), 0u);
  }
  {
    Rig r(false);
    for (int i = 0; i < 50; ++i) r.tick(pinch(1.0), {0, 0.07, 0});
    EXPECT_EQ(r.grasp.held(), -1) << "a body the scene does not mark graspable";
  }
}

TEST(Grasp, PushesOnAHeldBodyDoNotMoveIt) {
  Rig r;
  for (int i = 0; i < 100; ++i) r.tick({}, {0, 0.07, 0});
  r.tick(pinch(1.0), {0, 0.07, 0});
  ASSERT_EQ(r.grasp.held(), 0);
  for (int i = 0; i < 10; ++i) r.tick(pinch(1.0), {0, 0.07, 0});
  const Vec3 before = r.physics->centre_of_mass_m(0);
  for (int i = 0; i < 100; ++i) {
    r.physics->push(0, {5, 0, 0}, r.physics->centre_of_mass_m(0));
    r.tick(pinch(1.0), {0, 0.07, 0});
  }
  EXPECT_NEAR(norm(r.physics->centre_of_mass_m(0) - before), 0.0, 1e-9);
}

}  // namespace
}  // namespace tactus::runtime
