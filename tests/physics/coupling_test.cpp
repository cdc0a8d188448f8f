// The proxy coupled to the rigid bodies: the haptic world ticks against the bodies' newest poses
// and pushes the one it touches with the reaction of the force the user feels; the physics world
// steps with those pushes. Both stepped in turn on this thread through the same BodyLink and
// BodyCoupling the session's two threads use, so every run is the same.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <vector>

#include "scenes.hpp"
#include "tactus/haptics/replay.hpp"
#include "tactus/haptics/world.hpp"
#include "tactus/physics/physics_world.hpp"
#include "tactus/runtime/body_coupling.hpp"

namespace tactus::runtime {
namespace {

using physics::BodyLink;
using physics::PhysicsWorld;
using test::cube;
using test::floor_and;
using test::scene_or_die;

struct Coupled {
  explicit Coupled(const std::string& json) : scene(scene_or_die(json)) {
    auto p = PhysicsWorld::build(scene);
    EXPECT_TRUE(p.ok()) << (p.ok() ? "" : p.error().message);
    physics.emplace(std::move(p).value());
    haptics::WorldOptions wo;
    wo.rigid_bodies = true;
    auto w = haptics::HapticWorld::build(scene, wo);
    EXPECT_TRUE(w.ok()) << (w.ok() ? "" : w.error().message);
    world.emplace(std::move(w).value());
    coupling.emplace(scene, *physics, *link);
  }

  /// One physics step, then one haptic tick with the device at `device` moving at `vel`.
  haptics::TickOutput tick(const Vec3& device, const Vec3& vel) {
    physics->step_linked(*link, t);
    if (coupling->acquire()) coupling->place(*world);
    if (first) {
      world->reset(device);
      first = false;
    }
    const haptics::TickOutput out = world->tick(device, vel, dt);
    const double k =
        out.object >= 0 ? world->objects()[static_cast<std::size_t>(out.object)].material.stiffness_n_per_m : 0.0;
    coupling->push(out, out.force_n, vel, k, world->proxy_radius_m(), dt);
    coupling->publish();
    t += dt;
    return out;
  }

  Scene scene;
  std::unique_ptr<BodyLink> link = std::make_unique<BodyLink>();
  std::optional<PhysicsWorld> physics;
  std::optional<haptics::HapticWorld> world;
  std::optional<BodyCoupling> coupling;
  double t = 0.0;
  double dt = 1e-3;
  bool first = true;
};

/// The device moves along +x at `speed` from x0 at height y for `seconds`; returns the largest
/// force magnitude felt and checks every tick's force points back (−x) or is zero.
struct PushResult {
  double max_force_n = 0.0;
  double max_body_speed = 0.0;
  bool finite = true;
  bool force_points_back = true;
};

/// The device held at `at` while the bodies settle on the floor.
void settle(Coupled& c, const Vec3& at) {
  for (int i = 0; i < 300; ++i) c.tick(at, {});
}

PushResult push_along_x(Coupled& c, double x0, double y, double speed, double seconds, std::size_t body = 0) {
  PushResult r;
  const int n = static_cast<int>(seconds / c.dt);
  for (int i = 0; i < n; ++i) {
    const haptics::TickOutput out = c.tick({x0 + speed * i * c.dt, y, 0}, {speed, 0, 0});
    r.finite = r.finite && is_finite(out.force_n) && is_finite(c.physics->centre_of_mass_m(body));
    r.max_force_n = std::max(r.max_force_n, norm(out.force_n));
    r.max_body_speed = std::max(r.max_body_speed, norm(c.physics->velocity_m_per_s(body)));
    if (out.force_n.x > 1e-9) r.force_points_back = false;
  }
  return r;
}

TEST(BodyCoupling, TheProxyPushesABoxAlongTheFloorAndFeelsItsReaction) {
  // A 0.2 kg, 4 cm box (μ 0.5: 0.98 N to slide it) pushed at mid-height by a device moving
  // 5 cm/s for 2 s from 3 cm behind its face.
  Coupled c(floor_and(cube("box", 0.04, 0, 0.02, 0, 0.2, 0.5)));
  settle(c, {-0.05, 0.02, 0});
  const Vec3 start = c.physics->centre_of_mass_m(0);
  const PushResult r = push_along_x(c, -0.05, 0.02, 0.05, 2.0);
  ASSERT_TRUE(r.finite);
  EXPECT_TRUE(r.force_points_back) << "the hand was pulled into the box";
  const Vec3 end = c.physics->centre_of_mass_m(0);
  // The device went 10 cm: 3 cm to the face (less the proxy's radius), the rest pushing.
  EXPECT_GT(end.x - start.x, 0.05);
  EXPECT_LT(end.x - start.x, 0.075);
  EXPECT_NEAR(end.y, 0.02, 1e-3) << "the box left the floor";
  // Sliding it takes about the friction force: felt as that, never many times more.
  EXPECT_GT(r.max_force_n, 0.8);
  EXPECT_LT(r.max_force_n, 3.0);
  // The reaction went to the body: the totals pushed it along +x.
  EXPECT_GT(c.coupling->totals().impulse_n_s[0].x, 0.5);
}

TEST(BodyCoupling, AHeavyBodyAndALightOnePushedByTheSameProxyStayStable) {
  // 100 kg: 490 N of friction, far above what the hand pushes with: it stays, felt as a wall.
  {
    Coupled c(floor_and(cube("heavy", 0.04, 0, 0.02, 0, 100.0, 0.5)));
    settle(c, {-0.03, 0.02, 0});
    const Vec3 start = c.physics->centre_of_mass_m(0);
    const PushResult r = push_along_x(c, -0.03, 0.02, 0.02, 0.5);
    ASSERT_TRUE(r.finite);
    EXPECT_TRUE(r.force_points_back);
    EXPECT_LT(norm(c.physics->centre_of_mass_m(0) - start), 1e-4);
    // The device ends at the face (x −0.02), the proxy a radius short of it: k·radius, as a wall.
    const double face = c.physics->centre_of_mass_m(0).x - 0.02;
    const double device = -0.03 + 0.02 * 0.499;  // the last tick's
    EXPECT_NEAR(r.max_force_n, 800.0 * (device - (face - c.world->proxy_radius_m())), 0.02);
  }
  // 10 g: a tenth of a newton moves it; pushed, it never runs away from the hand or shakes.
  {
    Coupled c(floor_and(cube("light", 0.04, 0, 0.02, 0, 0.01, 0.5)));
    settle(c, {-0.05, 0.02, 0});
    const Vec3 start = c.physics->centre_of_mass_m(0);
    const PushResult r = push_along_x(c, -0.05, 0.02, 0.05, 2.0);
    ASSERT_TRUE(r.finite);
    EXPECT_TRUE(r.force_points_back);
    EXPECT_GT(c.physics->centre_of_mass_m(0).x - start.x, 0.05);
    EXPECT_LT(r.max_force_n, 0.5);
    EXPECT_LT(r.max_body_speed, 0.5) << "the light body was kicked far faster than the hand moves";
    EXPECT_NEAR(c.physics->centre_of_mass_m(0).y, 0.02, 1e-3);
  }
}

TEST(BodyCoupling, ABodySqueezedBetweenTheProxyAndTheFloorGainsNoEnergy) {
  // The device held 5 mm into the top of a box on the floor for 3 s: 4 N, steady.
  Coupled c(floor_and(cube("box", 0.04, 0, 0.02, 0, 0.2, 0.5)));
  const Vec3 above{0, 0.06, 0};
  for (int i = 0; i < 300; ++i) c.tick(above, {});
  const double top = 0.04 + c.world->proxy_radius_m();
  const Vec3 pressed{0, top - 0.005, 0};
  // Down at 5 cm/s (0.46 s), then held 0.2 s before the 3 s measured.
  for (int i = 0; i < 660; ++i) {
    const double y = std::max(pressed.y, above.y - 0.05 * i * 1e-3);
    c.tick({0, y, 0}, {0, y > pressed.y ? -0.05 : 0.0, 0});
  }
  double max_f = 0.0, max_e = 0.0, lowest = 1.0;
  for (int i = 0; i < 3000; ++i) {
    const haptics::TickOutput out = c.tick(pressed, {});
    ASSERT_TRUE(is_finite(out.force_n));
    max_f = std::max(max_f, norm(out.force_n));
    max_e = std::max(max_e, c.physics->kinetic_energy_j());
    lowest = std::min(lowest, c.physics->centre_of_mass_m(0).y);
  }
  EXPECT_NEAR(max_f, 800.0 * 0.005, 0.25);
  // Still: no energy grows in the squeeze (2 µJ is a 0.2 kg box at 4.5 mm/s).
  EXPECT_LT(max_e, 2e-6);
  EXPECT_GT(lowest, 0.019) << "pushed through the floor";
}

TEST(BodyCoupling, ANonFiniteDeviceSampleNeverReachesABody) {
  Coupled c(floor_and(cube("box", 0.04, 0, 0.02, 0, 0.2, 0.5)));
  for (int i = 0; i < 300; ++i) c.tick({-0.03, 0.02, 0}, {});
  for (int i = 0; i < 50; ++i) c.tick({-0.03 + 0.0002 * i, 0.02, 0}, {0.2, 0, 0});  // in contact
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Vec3 before = c.coupling->totals().impulse_n_s[0];
  const haptics::TickOutput out = c.tick({nan, 0.02, 0}, {nan, 0, 0});
  EXPECT_EQ(norm(out.force_n), 0.0);
  EXPECT_EQ(c.coupling->totals().impulse_n_s[0].x, before.x);
  for (int i = 0; i < 10; ++i) c.tick({1e300, -1e300, 0}, {1e300, 0, 0});
  EXPECT_TRUE(is_finite(c.coupling->totals().impulse_n_s[0]));
  EXPECT_TRUE(is_finite(c.physics->centre_of_mass_m(0)));
  EXPECT_LE(norm(c.physics->velocity_m_per_s(0)), physics::PhysicsOptions{}.max_speed_m_per_s);
  EXPECT_EQ(c.physics->stats().pushes_dropped, 0u);  // nothing non-finite was even offered
}

TEST(BodyCoupling, TheHapticWorldRefusesBodiesWithoutTheOption) {
  const Scene s = scene_or_die(floor_and(cube("box", 0.04, 0, 0.02, 0, 0.2)));
  const auto refused = haptics::HapticWorld::build(s);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.error().code, ErrorCode::unimplemented);
  haptics::WorldOptions wo;
  wo.rigid_bodies = true;
  const auto w = haptics::HapticWorld::build(s, wo);
  ASSERT_TRUE(w.ok());
  EXPECT_EQ(w->moving_object_count(), 1u);
}

/// Replays `path` over the pushed-box scene; returns the trace without its tick_ns column and
/// where the box ended.
std::pair<std::string, Vec3> replay_push(const std::vector<haptics::PathPoint>& path) {
  const Scene s = scene_or_die(floor_and(cube("box", 0.04, 0, 0.02, 0, 0.2, 0.5)));
  auto bodies = ReplayBodies::make(s, 1000.0);
  EXPECT_TRUE(bodies.ok());
  EXPECT_NE(*bodies, nullptr);
  haptics::WorldOptions wo;
  wo.rigid_bodies = true;
  auto world = haptics::HapticWorld::build(s, wo);
  EXPECT_TRUE(world.ok());
  haptics::ReplayOptions ro;
  (*bodies)->attach(ro);
  std::ostringstream trace;
  const haptics::ReplaySummary sum = haptics::replay(*world, path, 1000.0, trace, ro);
  EXPECT_GT(sum.contact_ticks, 500u);
  std::istringstream in(trace.str());
  std::string line, out;
  while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return {out, (*bodies)->physics().centre_of_mass_m(0)};
}

TEST(ReplayBodies, AReplayOfAPushedBodyIsTheSameEveryTimeAndMovesIt) {
  const std::vector<haptics::PathPoint> path = {
      {0.0, {-0.05, 0.02, 0}}, {0.3, {-0.05, 0.02, 0}}, {2.3, {0.05, 0.02, 0}}};
  const auto [a, box_a] = replay_push(path);
  const auto [b, box_b] = replay_push(path);
  EXPECT_EQ(a, b);
  EXPECT_EQ(box_a.x, box_b.x);
  EXPECT_GT(box_a.x, 0.05) << "the replayed hand pushed the box along";
  // A scene without bodies steps nothing.
  auto none = ReplayBodies::make(scene_or_die(floor_and("")), 1000.0);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(*none, nullptr);
}

}  // namespace
}  // namespace tactus::runtime
