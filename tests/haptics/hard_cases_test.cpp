// The hard cases of the proxy: each one its own test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "helpers.hpp"
#include "tactus/haptics/torus_path.hpp"

namespace tactus::haptics {
namespace {

using test::material;
using test::object;
using test::scene_with;
using test::world_or_die;

constexpr double kDt = 1e-3;

Mesh quad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {  // counter-clockwise from the front
  Mesh m;
  m.positions = {a, b, c, d};
  m.indices = {0, 1, 2, 0, 2, 3};
  compute_vertex_normals(m);
  return m;
}

void append(Mesh& to, const Mesh& from) {
  const auto base = static_cast<std::uint32_t>(to.positions.size());
  to.positions.insert(to.positions.end(), from.positions.begin(), from.positions.end());
  for (auto i : from.indices) to.indices.push_back(base + i);
  compute_vertex_normals(to);
}

// --- Thin plate ---------------------------------------------------------------------------

void cross_plate(double radius, double speed_m_per_s) {
  // 1 mm plate, top face at y = +0.0005.
  auto w = world_or_die(scene_with(object("plate", make_plate(0.4, 0.4, 0.001), material(1000)), radius));
  const double step = speed_m_per_s * kDt;
  Vec3 dev{0.01, 0.05, -0.02};
  w.reset(dev);
  const double top = 0.0005 + radius;
  for (int i = 0; i < static_cast<int>(0.1 / step) + 1; ++i) {
    dev.y -= step;
    const auto out = w.tick(dev, {0, -speed_m_per_s, 0}, kDt);
    ASSERT_GE(out.proxy_m.y, top - 1e-9) << "tick " << i << " device y " << dev.y;
    if (dev.y < top) {
      ASSERT_EQ(out.contacts, 1u) << "tick " << i;
      ASSERT_NEAR(out.force_n.y, 1000 * (top - dev.y), 1e-5) << "tick " << i;
    }
  }
  EXPECT_LT(dev.y, -0.04);  // the device really went through the plate
}

TEST(HardCases, ThinPlateCrossedAt2MetresPerSecondPointProxy) { cross_plate(0.0, 2.0); }
TEST(HardCases, ThinPlateCrossedAt2MetresPerSecondSphereProxy) { cross_plate(0.002, 2.0); }
TEST(HardCases, ThinPlateCrossedAt100MetresPerSecond) { cross_plate(0.001, 100.0); }

TEST(HardCases, ThinPlateCrossedOnTheSlantAtSpeed) {
  // Fast, slanted, through the plate next to an edge: the proxy stays on top.
  auto w = world_or_die(scene_with(object("plate", make_plate(0.2, 0.2, 0.001), material(1000)), 0.001));
  const Vec3 a{-0.05, 0.03, 0.0}, b{0.095, -0.03, 0.01};
  w.reset(a);
  for (int i = 1; i <= 40; ++i) {
    const Vec3 dev = a + (b - a) * (i / 40.0);
    const auto out = w.tick(dev, (b - a) / (40 * kDt), kDt);
    ASSERT_GE(out.proxy_m.y, 0.0015 - 1e-9) << "tick " << i;
  }
}

// --- Cube edges and corners ---------------------------------------------------------------

TEST(HardCases, CubeEdgeForceIsContinuous) {
  // The device 4 mm inside the proxy's offset surface, slid along the top face, around the
  // rounded edge and down the side: the force keeps its magnitude and turns smoothly.
  const double h = 0.1, r = 0.005, k = 1000, depth = 0.004;
  auto w = world_or_die(scene_with(object("cube", make_box(2 * h, 2 * h, 2 * h), material(k)), r));
  const Vec3 edge{h, h, 0.0};
  const double off = r - depth;
  auto dev_at = [&](double u) {  // u in [0, 3]: top face, edge, side face
    if (u < 1.0) return Vec3{h - 0.03 * (1.0 - u), h + off, 0.0};
    if (u < 2.0) {
      const double phi = (std::numbers::pi / 2) * (u - 1.0);
      return edge + Vec3{std::sin(phi), std::cos(phi), 0.0} * off;
    }
    return Vec3{h + off, h - 0.03 * (u - 2.0), 0.0};
  };
  w.reset(dev_at(0) + Vec3{0, 0.02, 0});
  for (int i = 1; i <= 20; ++i) (void)w.tick(dev_at(0) + Vec3{0, 0.02 * (1.0 - i / 20.0), 0}, {}, kDt);
  Vec3 prev = w.tick(dev_at(0), {}, kDt).force_n;
  double max_jump = 0.0;
  const int n = 3000;
  for (int i = 1; i <= n; ++i) {
    const auto out = w.tick(dev_at(3.0 * i / n), {}, kDt);
    ASSERT_GT(out.contacts, 0u) << i;
    ASSERT_LE(out.contacts, 3u);
    max_jump = std::max(max_jump, norm(out.force_n - prev));
    prev = out.force_n;
    ASSERT_NEAR(norm(out.force_n), k * depth, 0.02 * k * depth) << "tick " << i;
  }
  // Over the edge the force turns by 90° in 1000 ticks: about 0.006 N per tick; the tangent-plane
  // constraint lags the round by up to a few of those. A spike would be of the order of
  // k·depth = 4 N.
  EXPECT_LT(max_jump, 0.05);
  EXPECT_NEAR(prev.x, k * depth, 1e-3);
}

TEST(HardCases, CubeCornerSettlesInOneTickWithThreeConstraints) {
  const double h = 0.1, k = 1000;
  auto w = world_or_die(scene_with(object("cube", make_box(2 * h, 2 * h, 2 * h), material(k)), 0.0));
  w.reset({0.12, 0.12, 0.12});
  // One tick from outside to 5 mm inside along the diagonal: the point proxy lands on the corner.
  const auto out = w.tick({0.095, 0.095, 0.095}, {}, kDt);
  EXPECT_EQ(out.contacts, 3u);
  EXPECT_NEAR(norm(out.proxy_m - Vec3{h, h, h}), 0.0, 1e-8);
  const Vec3 f = out.force_n;
  EXPECT_NEAR(f.x, k * 0.005, 1e-5);
  EXPECT_NEAR(f.y, k * 0.005, 1e-5);
  EXPECT_NEAR(f.z, k * 0.005, 1e-5);
  // Deeper and off-diagonal: the proxy stays on the corner vertex, force from device to corner.
  const auto out2 = w.tick({0.09, 0.093, 0.085}, {}, kDt);
  EXPECT_EQ(out2.contacts, 3u);
  EXPECT_NEAR(norm(out2.proxy_m - Vec3{h, h, h}), 0.0, 1e-8);
}

TEST(HardCases, CubeCornerWithSphereProxyIsRoundAndContinuous) {
  const double h = 0.1, r = 0.005, k = 1000;
  auto w = world_or_die(scene_with(object("cube", make_box(2 * h, 2 * h, 2 * h), material(k)), r));
  const Vec3 dir = normalized(Vec3{1, 1, 1});
  w.reset(Vec3{h, h, h} + dir * 0.02);
  Vec3 prev;
  double max_jump = 0;
  for (int i = 1; i <= 200; ++i) {
    const Vec3 dev = Vec3{h, h, h} + dir * (0.02 - 0.02 * i / 200.0);  // to the corner itself
    const auto out = w.tick(dev, {}, kDt);
    if (i > 1) max_jump = std::max(max_jump, norm(out.force_n - prev));
    prev = out.force_n;
  }
  // On the rounded vertex the force stays along the diagonal, magnitude k·r at the corner.
  EXPECT_NEAR(dot(normalized(prev), dir), 1.0, 1e-6);
  EXPECT_NEAR(norm(prev), k * r, 1e-3);
  EXPECT_LT(max_jump, 2.0 * k * (0.02 / 200.0));
}

// --- Concave V-groove ---------------------------------------------------------------------

Mesh v_groove(double opening_deg) {
  // Groove along z, apex at the origin, opening upward (+y); both walls face into the groove.
  const double a = opening_deg / 2 * std::numbers::pi / 180, L = 0.1, z = 0.1;
  const Vec3 l{-L * std::sin(a), L * std::cos(a), 0}, rr{L * std::sin(a), L * std::cos(a), 0};
  Mesh m = quad({0, 0, z}, {0, 0, -z}, l + Vec3{0, 0, -z}, l + Vec3{0, 0, z});
  append(m, quad({0, 0, -z}, {0, 0, z}, rr + Vec3{0, 0, z}, rr + Vec3{0, 0, -z}));
  return m;
}

TEST(HardCases, VGroove30DegreesProxyRestsInTheGrooveForceAlongTheBisector) {
  const Mesh m = v_groove(30.0);
  const Vec3 n_left = normalized(cross(m.positions[1] - m.positions[0], m.positions[2] - m.positions[0]));
  ASSERT_GT(n_left.x, 0.0);  // faces the inside of the groove
  for (double r : {0.0, 0.003}) {
    auto w = world_or_die(scene_with(object("groove", m, material(1000, 0.2, 0.1)), r));
    w.reset({0.0, 0.08, 0.0});
    TickOutput out;
    for (int i = 1; i <= 100; ++i) out = w.tick({0.0, 0.08 - 0.1 * i / 100.0, 0.0}, {}, kDt);
    // Settled: both walls, the proxy on the bisector at height r / sin(15°).
    EXPECT_EQ(out.contacts, 2u) << "radius " << r;
    const double rest_y = r / std::sin(15.0 * std::numbers::pi / 180);
    EXPECT_NEAR(out.proxy_m.x, 0.0, 1e-7) << "radius " << r;
    EXPECT_NEAR(out.proxy_m.y, rest_y, 1e-7) << "radius " << r;
    EXPECT_NEAR(normalized(out.force_n).y, 1.0, 1e-7) << "radius " << r;
    EXPECT_NEAR(out.force_n.y, 1000 * (rest_y + 0.02), 1e-3);
  }
}

TEST(HardCases, VGrooveSettlesWithinOneTick) {
  auto w = world_or_die(scene_with(object("groove", v_groove(30.0), material(1000)), 0.0));
  w.reset({0.003, 0.05, 0.0});
  // One tick from above the groove to below its apex, off to one side.
  const auto out = w.tick({0.002, -0.01, 0.0}, {}, kDt);
  EXPECT_EQ(out.contacts, 2u);
  EXPECT_NEAR(out.proxy_m.x, 0.0, 1e-8);
  EXPECT_NEAR(out.proxy_m.y, 0.0, 1e-8);
}

// --- Degenerate, duplicated, open and non-manifold meshes ---------------------------------

TEST(HardCases, DegenerateAndDuplicatedTrianglesChangeNothing) {
  Mesh clean = make_plane(0.4, 0.4);
  Mesh dirty = clean;
  dirty.indices.insert(dirty.indices.end(), {0, 1, 1, 2, 2, 2});  // zero-area
  dirty.positions.push_back(dirty.positions[0]);                  // a collinear sliver
  dirty.indices.insert(dirty.indices.end(), {0, 4, 1});
  dirty.indices.insert(dirty.indices.end(), clean.indices.begin(), clean.indices.end());  // duplicated
  compute_vertex_normals(dirty);
  auto a = world_or_die(scene_with(object("clean", clean, material(800, 0.3, 0.2)), 0.002));
  auto b = world_or_die(scene_with(object("dirty", dirty, material(800, 0.3, 0.2)), 0.002));
  EXPECT_FALSE(b.warnings().empty());
  a.reset({0, 0.05, 0});
  b.reset({0, 0.05, 0});
  for (int i = 1; i <= 300; ++i) {
    const double t = i * kDt;
    const Vec3 dev{0.1 * std::sin(3 * t), 0.02 - 0.1 * t, 0.05 * std::cos(5 * t)};
    const auto oa = a.tick(dev, {}, kDt), ob = b.tick(dev, {}, kDt);
    ASSERT_TRUE(is_finite(ob.force_n));
    ASSERT_NEAR(norm(oa.force_n - ob.force_n), 0.0, 1e-9) << "tick " << i;
    ASSERT_EQ(oa.contacts, ob.contacts) << "tick " << i;
  }
}

TEST(HardCases, OpenMeshIsTouchableFromItsFrontOnly) {
  // A single quad facing +y: felt from above, and a proxy coming from below passes freely.
  auto w = world_or_die(scene_with(object("sheet", make_plane(0.2, 0.2), material(1000)), 0.001));
  w.reset({0, -0.05, 0});
  TickOutput out;
  for (int i = 1; i <= 60; ++i) out = w.tick({0, -0.05 + 0.1 * i / 60.0, 0}, {}, kDt);
  EXPECT_EQ(out.force_n, Vec3{});
  EXPECT_NEAR(out.proxy_m.y, 0.05, 1e-12);
  for (int i = 1; i <= 60; ++i) out = w.tick({0, 0.05 - 0.06 * i / 60.0, 0}, {}, kDt);
  EXPECT_NEAR(out.force_n.y, 1000 * 0.011, 1e-5);
}

TEST(HardCases, NonManifoldFinIsSolidFromEverySide) {
  // Three sheets meeting on one edge (the z axis at y = 0): a floor facing up and a fin standing
  // on it, two-faced (one sheet per side).
  Mesh m = make_plane(0.4, 0.4);
  append(m, quad({0, 0, -0.1}, {0, 0, 0.1}, {0, 0.1, 0.1}, {0, 0.1, -0.1}));  // faces +x
  append(m, quad({0, 0, 0.1}, {0, 0, -0.1}, {0, 0.1, -0.1}, {0, 0.1, 0.1}));  // faces -x
  auto w = world_or_die(scene_with(object("fin", m, material(1000)), 0.002));
  for (double side : {1.0, -1.0}) {
    w.reset({0.03 * side, 0.05, 0});
    TickOutput out;
    // Push sideways through the fin: blocked 2 mm from it.
    for (int i = 1; i <= 100; ++i) out = w.tick({side * (0.03 - 0.05 * i / 100.0), 0.05, 0}, {}, kDt);
    EXPECT_NEAR(out.proxy_m.x, 0.002 * side, 1e-7) << side;
    EXPECT_NEAR(out.force_n.x, side * 1000 * 0.022, 1e-4) << side;
    // Down into the groove between fin and floor: two constraints.
    for (int i = 1; i <= 100; ++i) out = w.tick({side * -0.02, 0.05 - 0.06 * i / 100.0, 0}, {}, kDt);
    EXPECT_EQ(out.contacts, 2u);
    EXPECT_NEAR(out.proxy_m.y, 0.002, 1e-7);
  }
}

// --- Far from the origin -------------------------------------------------------------------

double offset_force_error(const Vec3& offset, bool use_float, bool rebase) {
  Scene near_scene = scene_with(object("ball", make_sphere(0.1, 48, 24), material(1000, 0.2, 0.1)), 0.002);
  Scene far_scene = near_scene;
  far_scene.objects[0].transform.translate_m = offset;
  WorldOptions ref_opts;
  WorldOptions opts;
  opts.use_float = use_float;
  opts.rebase_origin = rebase;
  auto ref = world_or_die(near_scene, ref_opts);
  auto far = world_or_die(far_scene, opts);
  ref.reset({0.0, 0.2, 0.01});
  far.reset(Vec3{0.0, 0.2, 0.01} + offset);
  double max_err = 0;
  for (int i = 1; i <= 400; ++i) {
    const double t = i * kDt;
    const Vec3 dev{0.03 * std::sin(4 * t), 0.2 - 0.3 * t, 0.01 + 0.02 * std::cos(3 * t)};
    const auto a = ref.tick(dev, {}, kDt);
    const auto b = far.tick(dev + offset, {}, kDt);
    max_err = std::max(max_err, norm(a.force_n - b.force_n));
  }
  return max_err;
}

TEST(HardCases, SceneTenKilometresFromTheOriginStillFeelsRight) {
  const Vec3 offset{10'000.0, 0.0, 10'000.0};
  const double e_double = offset_force_error(offset, false, true);
  const double e_float_rebased = offset_force_error(offset, true, true);
  const double e_float_world = offset_force_error(offset, true, false);
  const double e_double_world = offset_force_error(offset, false, false);
  std::printf(
      "force error at 10 km: double %.3g N, double world-frame %.3g N, float local-frame %.3g N, "
      "float world-frame %.3g N (peak force ~20 N)\n",
      e_double, e_double_world, e_float_rebased, e_float_world);
  EXPECT_LT(e_double, 1e-6);
  EXPECT_LT(e_double_world, 1e-5);
  EXPECT_LT(e_float_rebased, 0.05);
  // Floats in world coordinates have ~1 mm resolution at 10 km: the force is visibly wrong.
  EXPECT_GT(e_float_world, 0.3);
}

// --- Starting inside -----------------------------------------------------------------------

TEST(HardCases, ProxyStartingInsideAnObjectGivesNoKickAndLeavesFreely) {
  auto w = world_or_die(scene_with(object("ball", make_sphere(0.1, 32, 16), material(1000)), 0.002));
  w.reset({0.0, 0.0, 0.0});
  TickOutput out = w.tick({0.0, 0.0, 0.0}, {}, kDt);
  EXPECT_EQ(out.force_n, Vec3{});
  // Walk out through the surface: no force on the way.
  for (int i = 1; i <= 100; ++i) {
    out = w.tick({0.0, 0.2 * i / 100.0, 0.0}, {}, kDt);
    ASSERT_EQ(out.force_n, Vec3{}) << "tick " << i;
  }
  // And back in: now the surface is there.
  for (int i = 1; i <= 100; ++i) out = w.tick({0.0, 0.2 - 0.11 * i / 100.0, 0.0}, {}, kDt);
  EXPECT_GT(out.force_n.y, 1000 * 0.005);
  EXPECT_NEAR(out.proxy_m.y, 0.102, 2e-3);
}

TEST(HardCases, ResetWithinTheProxyRadiusPushesTheProxyOut) {
  auto w = world_or_die(scene_with(object("floor", make_plane(1, 1), material(1000)), 0.01));
  w.reset({0.1, 0.004, 0.0});
  EXPECT_NEAR(w.proxy_m().y, 0.01, 1e-8);
  const auto out = w.tick({0.1, 0.004, 0.0}, {}, kDt);
  EXPECT_NEAR(out.force_n.y, 1000 * 0.006, 1e-4);
}

}  // namespace
}  // namespace tactus::haptics

namespace tactus::haptics {
namespace {

/// The largest turn of the force's direction in one tick, degrees, of a proxy sliding 2 mm deep
/// on a force-shaded 32 × 16 sphere of radius 5 cm along a great circle tilted to cross facets,
/// edges and vertices obliquely, at 1 rad/s for one turn (the surface under it turns 0.0573° a
/// tick); `shading` off gives the faceted force.
double largest_force_turn_deg(bool shading) {
  const double r = 0.05;
  auto w = test::world_or_die(
      test::scene_with(test::object("ball", make_sphere(r, 32, 16), test::material(800, 0, 0, shading)), 0.002));
  // The path's plane: normal a, through the centre, spanned by u and v.
  const Vec3 a = normalized(Vec3{0.31, 0.27, 0.91});
  const Vec3 u = normalized(cross(a, Vec3{0, 1, 0}));
  const Vec3 v = cross(a, u);
  const double depth = 0.002, reach = r + 0.002 - depth;  // the proxy's centre rides at r + radius
  auto at = [&](double t) { return (u * std::cos(t) + v * std::sin(t)) * reach; };
  w.reset(at(0.0) * 1.2);
  for (int i = 0; i < 50; ++i) (void)w.tick(at(0.0) * (1.2 - 0.2 * i / 50.0), {}, 1e-3);
  Vec3 last;
  double worst = 0.0;
  for (int i = 0; i <= 6283; ++i) {
    const double t = i * 1e-3;
    const TickOutput out = w.tick(at(t), (u * -std::sin(t) + v * std::cos(t)) * reach, 1e-3);
    EXPECT_GT(out.contacts, 0u) << "tick " << i;
    const Vec3 d = normalized(out.force_n);
    if (i > 0) {
      const double turn = std::acos(std::clamp(dot(d, last), -1.0, 1.0)) * 180.0 / std::numbers::pi;
      worst = std::max(worst, turn);
    }
    last = d;
  }
  return worst;
}

// Force shading turns the force with the surface rather than in facet-sized steps. Measured here:
// shaded 0.27° at most in a tick, faceted 4.6°, the path 0.057°. The shaded force still turns
// more than four times faster than the path for a tick where the proxy leaves a triangle: it
// rests on that triangle's plane a little past its edge for a few ticks, where the normal
// interpolated at the clamped closest point turns slowly, then drops onto the next triangle's
// plane and the force catches up (docs/haptics.md).
TEST(HardCases, ForceShadedSphereTurnsTheForceFarLessThanItsFacetsDo) {
  const double path_deg_per_tick = 1e-3 * 180.0 / std::numbers::pi;  // 1 rad/s
  const double shaded = largest_force_turn_deg(true);
  const double faceted = largest_force_turn_deg(false);
  std::printf("largest turn in a tick: shaded %.4f deg, faceted %.4f deg, path %.4f deg\n", shaded, faceted,
              path_deg_per_tick);
  EXPECT_GT(faceted, 3.0) << "the faceted force jumps at the 11-degree facet edges";
  EXPECT_LT(shaded, 0.1 * faceted);
  EXPECT_GT(shaded, path_deg_per_tick * 0.99) << "the force turns at least as the surface does";
}

}  // namespace
}  // namespace tactus::haptics
