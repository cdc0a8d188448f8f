// The physics world alone: which scenes build one, the pose convention, the issue's hard cases
// that need no proxy (a 10-box stack, a box pushed along the floor with friction), and the guards
// that keep bad pushes from a body.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "scenes.hpp"
#include "tactus/physics/physics_world.hpp"

namespace tactus::physics {
namespace {

using test::cube;
using test::floor_and;
using test::scene_or_die;

PhysicsWorld build_or_die(const Scene& s) {
  auto w = PhysicsWorld::build(s);
  EXPECT_TRUE(w.ok()) << (w.ok() ? "" : w.error().message);
  return std::move(w).value();
}

TEST(PhysicsWorld, OnlyAScenesWithRigidBodiesNeedIt) {
  EXPECT_FALSE(PhysicsWorld::needed(scene_or_die(floor_and(""))));
  const std::string spinning =
      R"({"name": "t", "mesh": {"builtin": "box", "size": [0.1, 0.1, 0.1]},
          "motion": {"type": "spin", "axis": [0, 1, 0], "deg_per_s": 30}, "haptic": {}})";
  EXPECT_FALSE(PhysicsWorld::needed(scene_or_die(floor_and(spinning))));
  const std::string collider =
      R"({"name": "table", "mesh": {"builtin": "box", "size": [0.1, 0.1, 0.1]}, "dynamics": {"shape": "mesh"}})";
  EXPECT_FALSE(PhysicsWorld::needed(scene_or_die(floor_and(collider))));
  EXPECT_TRUE(PhysicsWorld::needed(scene_or_die(floor_and(cube("c", 0.04, 0, 0.02, 0, 0.2)))));
}

TEST(PhysicsWorld, ABodyStartsAtItsTransformInTheObjectsConvention) {
  // Rotated and off the origin: the pose is the transform's rotation and translation.
  const Scene s = scene_or_die(floor_and(
      R"({"name": "b", "mesh": {"builtin": "box", "size": [0.04, 0.02, 0.06]},
          "transform": {"translate": [0.1, 0.3, -0.05], "rotate_deg": [10, 20, 30]},
          "dynamics": {"mass_kg": 0.3, "shape": "box"}})"));
  const PhysicsWorld w = build_or_die(s);
  ASSERT_EQ(w.body_count(), 1u);
  EXPECT_EQ(w.body_object(0), 1u);
  EXPECT_EQ(w.body_of(1), 0);
  EXPECT_EQ(w.body_of(0), -1);
  const RigidPose p = w.pose(0);
  const RigidPose base = s.objects[1].base_pose();
  EXPECT_NEAR(p.translation_m.x, base.translation_m.x, 1e-12);
  EXPECT_NEAR(p.translation_m.y, base.translation_m.y, 1e-12);
  EXPECT_NEAR(p.translation_m.z, base.translation_m.z, 1e-12);
  const double dq = std::abs(p.rotation.w * base.rotation.w + p.rotation.x * base.rotation.x +
                             p.rotation.y * base.rotation.y + p.rotation.z * base.rotation.z);
  EXPECT_NEAR(dq, 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(w.mass_kg(0), 0.3);
}

TEST(PhysicsWorld, ABodyFallsOntoTheFloorAndRests) {
  PhysicsWorld w = build_or_die(scene_or_die(floor_and(cube("c", 0.04, 0, 0.2, 0, 0.2, 0.5))));
  double lowest = 1.0;
  for (int i = 0; i < 1500; ++i) {
    w.step(i * 1e-3);
    lowest = std::min(lowest, w.centre_of_mass_m(0).y);
  }
  // It fell 0.18 m and lies on the floor (its centre 2 cm up) within a millimetre. Landing at
  // 1.9 m/s it dips into the floor by about one step's fall (1.9 mm) before Bullet pushes it out:
  // never through the 2 cm floor.
  EXPECT_NEAR(w.centre_of_mass_m(0).y, 0.02, 1e-3);
  EXPECT_GT(lowest, 0.017);
  EXPECT_LT(norm(w.velocity_m_per_s(0)), 1e-3);
}

TEST(PhysicsWorld, AStackOfTenBoxesStandsTenSeconds) {
  std::string boxes;
  for (int i = 0; i < 10; ++i) {
    if (i > 0) boxes += ", ";
    boxes += cube("b" + std::to_string(i), 0.04, 0, 0.02 + 0.04 * i, 0, 0.1);
  }
  PhysicsWorld w = build_or_die(scene_or_die(floor_and(boxes)));
  for (int i = 0; i < 10000; ++i) w.step(i * 1e-3);
  const Vec3 top = w.centre_of_mass_m(9);
  EXPECT_LT(std::hypot(top.x, top.z), 0.005) << "the top drifted sideways";
  EXPECT_NEAR(top.y, 0.02 + 0.04 * 9, 0.003) << "the stack sank or fell";
  for (std::size_t k = 1; k < 10; ++k) {
    const Vec3 lo = w.centre_of_mass_m(k - 1), hi = w.centre_of_mass_m(k);
    EXPECT_NEAR(hi.y - lo.y, 0.04, 0.001) << "box " << k << " is not on the one below";
    EXPECT_LT(std::hypot(hi.x - lo.x, hi.z - lo.z), 0.004) << "box " << k;
  }
}

/// How far a 1 kg box with friction 0.5 on the floor (the pair's coefficient: the floor carries 1)
/// moves in 1 s under a steady sideways push of `force_n`.
double slide_m(double force_n) {
  PhysicsWorld w = build_or_die(scene_or_die(floor_and(cube("box", 0.1, 0, 0.05, 0, 1.0, 0.5))));
  for (int i = 0; i < 300; ++i) w.step(i * 1e-3);  // settle
  const Vec3 start = w.centre_of_mass_m(0);
  for (int i = 0; i < 1000; ++i) {
    w.push(0, {force_n, 0, 0}, w.centre_of_mass_m(0));
    w.step(0.3 + i * 1e-3);
  }
  return w.centre_of_mass_m(0).x - start.x;
}

TEST(PhysicsWorld, ABoxOnTheFloorSlidesOnlyAboveTheFrictionForce) {
  // μ·m·g = 0.5 · 1 · 9.81 = 4.905 N.
  EXPECT_LT(std::abs(slide_m(4.0)), 0.5e-3) << "moved under a push below the friction force";
  // Above it, (6 − 4.905) N / 1 kg for 1 s would slide 0.5476 m; Bullet's box stops short of that
  // (docs/physics.md: about −17 %), so the test holds "slides, most of the way".
  const double d = slide_m(6.0);
  EXPECT_GT(d, 0.35);
  EXPECT_LT(d, 0.56);
}

TEST(PhysicsWorld, NonFinitePushesNeverReachABodyAndHugeOnesAreClamped) {
  // Floating clear of the floor, without gravity: only the pushes move it.
  PhysicsWorld w = build_or_die(scene_or_die(floor_and(cube("c", 0.04, 0, 0.5, 0, 0.2), "[0, 0, 0]")));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  w.push(0, {nan, 0, 0}, w.centre_of_mass_m(0));
  w.push(0, {1, 0, 0}, {0, nan, 0});
  w.push(0, {std::numeric_limits<double>::infinity(), 0, 0}, w.centre_of_mass_m(0));
  w.step(0.0);
  EXPECT_EQ(w.stats().pushes_dropped, 3u);
  EXPECT_EQ(norm(w.velocity_m_per_s(0)), 0.0);
  // 1e9 N for one step: the push is cut to max_push_n (50 N: 0.25 m/s on 0.2 kg in 1 ms).
  w.push(0, {1e9, 0, 0}, w.centre_of_mass_m(0));
  w.step(1e-3);
  EXPECT_EQ(w.stats().pushes_clamped, 1u);
  EXPECT_NEAR(w.velocity_m_per_s(0).x, 50.0 / 0.2 * 1e-3, 1e-6);
  // Many of them: the speed never passes max_speed_m_per_s.
  for (int i = 0; i < 1000; ++i) {
    w.push(0, {1e9, 0, 0}, w.centre_of_mass_m(0));
    w.step(2e-3 + i * 1e-3);
    ASSERT_LE(norm(w.velocity_m_per_s(0)), PhysicsOptions{}.max_speed_m_per_s + 1e-9);
  }
  EXPECT_GT(w.stats().speeds_clamped, 0u);
}

TEST(PhysicsWorld, LinkedPushesAreTotalsSoAMissedPublicationLosesNothing) {
  PhysicsWorld w = build_or_die(scene_or_die(floor_and(cube("c", 0.04, 0, 0.5, 0, 0.2), "[0, 0, 0]")));
  BodyLink link;
  // Two haptic ticks' worth of 1 N·ms each published before the physics thread looks: it applies
  // the sum once.
  BodyPushes& p = link.pushes.back();
  p.seq = 2;
  p.count = 1;
  p.impulse_n_s[0] = {2e-3, 0, 0};
  p.moment_n_m_s[0] = cross(w.centre_of_mass_m(0), Vec3{2e-3, 0, 0});
  link.pushes.publish();
  w.step_linked(link, 0.0);
  EXPECT_NEAR(w.velocity_m_per_s(0).x, 2e-3 / 0.2, 1e-9);
  EXPECT_NEAR(norm(w.angular_velocity_rad_per_s(0)), 0.0, 1e-9);  // through the centre: no spin
  // The same totals again add nothing.
  w.step_linked(link, 1e-3);
  EXPECT_NEAR(w.velocity_m_per_s(0).x, 2e-3 / 0.2, 1e-9);
  // The pose came back through the link.
  link.poses.acquire();
  EXPECT_EQ(link.poses.front().count, 1u);
  EXPECT_EQ(link.poses.front().poses[0].object, 1u);
  EXPECT_EQ(link.poses.front().seq, 2u);
}

TEST(PhysicsWorld, APushOffTheCentreSpinsTheBody) {
  PhysicsWorld w = build_or_die(scene_or_die(floor_and(cube("c", 0.04, 0, 0.5, 0, 0.2), "[0, 0, 0]")));
  const Vec3 c = w.centre_of_mass_m(0);
  w.push(0, {1, 0, 0}, c + Vec3{0, 0.02, 0});  // along +x at the top face: spins about −z
  w.step(0.0);
  EXPECT_LT(w.angular_velocity_rad_per_s(0).z, 0.0);
  // τ = 0.02 m · 1 N over 1 ms into I = m·s²/6 = 0.2·0.0016/6.
  EXPECT_NEAR(w.angular_velocity_rad_per_s(0).z, -0.02 * 1e-3 / (0.2 * 0.0016 / 6.0), 1e-3);
}

}  // namespace
}  // namespace tactus::physics
