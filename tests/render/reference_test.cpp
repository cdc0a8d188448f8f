// The CPU reference's lighting equation against values worked out by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "tactus/render/reference.hpp"

namespace tactus::render::reference {
namespace {

Scene one_light(const Light& l, Rgb ambient = {0.0, 0.0, 0.0}) {
  Scene s;
  s.ambient = ambient;
  s.lights = {l};
  return s;
}

Light point_at(Vec3 p, std::array<double, 3> att = {1.0, 0.0, 0.0}) {
  Light l;
  l.type = LightType::point;
  l.position = p;
  l.attenuation = att;
  return l;
}

constexpr Material kMatte{{1.0, 1.0, 1.0}, {0.5, 0.4, 0.3}, {0.0, 0.0, 0.0}, 32.0};

TEST(ReferenceLighting, AmbientOnlyWithoutLights) {
  Scene s;
  s.ambient = {0.2, 0.3, 0.4};
  const Material m{{0.5, 1.0, 2.0}, {1, 1, 1}, {1, 1, 1}, 10};
  const Rgb I = shade(s, m, {0, 0, 0}, {0, 1, 0}, {0, 1, 1});
  EXPECT_DOUBLE_EQ(I.r, 0.1);
  EXPECT_DOUBLE_EQ(I.g, 0.3);
  EXPECT_DOUBLE_EQ(I.b, 0.8);
}

TEST(ReferenceLighting, LambertDiffuseIsKdTimesCosine) {
  // Light at 60° from the normal: L·N = 0.5.
  const Scene s = one_light(point_at({std::sqrt(3.0), 1.0, 0.0}));
  const Rgb I = shade(s, kMatte, {0, 0, 0}, {0, 1, 0}, {0, 5, 0});
  EXPECT_NEAR(I.r, 0.25, 1e-12);
  EXPECT_NEAR(I.g, 0.20, 1e-12);
  EXPECT_NEAR(I.b, 0.15, 1e-12);
}

TEST(ReferenceLighting, AttenuationFollowsTheFormulaAndNeverExceedsOne) {
  EXPECT_DOUBLE_EQ(attenuation({1, 0, 0}, 5.0), 1.0);
  EXPECT_DOUBLE_EQ(attenuation({0, 0, 1}, 2.0), 0.25);
  EXPECT_DOUBLE_EQ(attenuation({1, 1, 1}, 1.0), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(attenuation({0, 0, 1}, 0.5), 1.0);  // 1/0.25 = 4 → clamped to 1
  EXPECT_DOUBLE_EQ(attenuation({0, 1, 0}, 0.0), 1.0);  // denominator 0
  const Scene s = one_light(point_at({0, 2, 0}, {0, 0, 1}));
  const Rgb I = shade(s, kMatte, {0, 0, 0}, {0, 1, 0}, {0, 5, 0});
  EXPECT_NEAR(I.r, 0.5 * 0.25, 1e-12);
}

TEST(ReferenceLighting, DirectionalLightShinesAlongItsDirectionUnattenuated) {
  Light d;
  d.type = LightType::directional;
  d.direction = {0, -1, 0};  // travels down: lights an upward face
  d.intensity = {1, 1, 1};
  d.attenuation = {0, 0, 100};  // ignored for directional lights
  const Scene s = one_light(d);
  EXPECT_NEAR(shade(s, kMatte, {0, 0, 0}, {0, 1, 0}, {0, 5, 0}).r, 0.5, 1e-12);
  EXPECT_NEAR(shade(s, kMatte, {0, 0, 0}, {0, -1, 0}, {0, -5, 0}).r, 0.0, 1e-12);
}

TEST(ReferenceLighting, LightBehindTheSurfaceAddsNothing) {
  const Material shiny{{1, 1, 1}, {0.5, 0.5, 0.5}, {1, 1, 1}, 1.0};
  const Scene s = one_light(point_at({0, -1, 0}), {0.1, 0.1, 0.1});
  const Rgb I = shade(s, shiny, {0, 0, 0}, {0, 1, 0}, {0, -1, 1});  // eye placed where R would hit it
  EXPECT_DOUBLE_EQ(I.r, 0.1);
}

TEST(ReferenceLighting, GrazingLightAddsNothingAtZeroAndAlmostNothingJustAbove) {
  Light d;
  d.type = LightType::directional;
  d.direction = {-1, 0, 0};  // L = +x exactly: L·N = 0
  const Scene s = one_light(d);
  EXPECT_DOUBLE_EQ(shade(s, kMatte, {0, 0, 0}, {0, 1, 0}, {0, 1, 1}).r, 0.0);
  d.direction = normalized(Vec3{-1, -1e-3, 0});
  const Scene s2 = one_light(d);
  EXPECT_NEAR(shade(s2, kMatte, {0, 0, 0}, {0, 1, 0}, {0, 1, 1}).r, 0.5 * 1e-3, 1e-6);
}

TEST(ReferenceLighting, PhongSpecularPeaksOnTheMirrorDirection) {
  const Material spec{{0, 0, 0}, {0, 0, 0}, {1, 1, 1}, 10.0};
  const Scene s = one_light(point_at({-1, 1, 0}));
  // Mirror of L = (-1,1,0)/√2 about +Y is (1,1,0)/√2: an eye along it sees (V·R)^n = 1.
  EXPECT_NEAR(shade(s, spec, {0, 0, 0}, {0, 1, 0}, {3, 3, 0}).r, 1.0, 1e-12);
  // Eye straight up: V·R = cos 45°.
  EXPECT_NEAR(shade(s, spec, {0, 0, 0}, {0, 1, 0}, {0, 3, 0}).r, std::pow(std::sqrt(0.5), 10.0), 1e-12);
  // Eye on the light's side below the mirror lobe: V·R < 0 counts as 0.
  EXPECT_NEAR(shade(s, spec, {0, 0, 0}, {0, 1, 0}, {-3, 0.1, 0}).r, 0.0, 1e-12);
}

TEST(ReferenceLighting, BlinnUsesTheHalfVector) {
  const Material spec{{0, 0, 0}, {0, 0, 0}, {1, 1, 1}, 4.0};
  const Scene s = one_light(point_at({-1, 1, 0}));
  // Eye straight up: H = normalize(L + V), N·H = cos 22.5°.
  const double c = std::cos(std::acos(-1.0) / 8.0);
  EXPECT_NEAR(shade(s, spec, {0, 0, 0}, {0, 1, 0}, {0, 3, 0}, true).r, std::pow(c, 4.0), 1e-12);
}

TEST(ReferenceLighting, ExtremeShininess) {
  const Scene s = one_light(point_at({-1, 1, 0}));
  const Material n1{{0, 0, 0}, {0, 0, 0}, {1, 1, 1}, 1.0};
  EXPECT_NEAR(shade(s, n1, {0, 0, 0}, {0, 1, 0}, {0, 3, 0}).r, std::sqrt(0.5), 1e-12);
  const Material n10k{{0, 0, 0}, {0, 0, 0}, {1, 1, 1}, 10000.0};
  EXPECT_NEAR(shade(s, n10k, {0, 0, 0}, {0, 1, 0}, {0, 3, 0}).r, 0.0, 1e-12);
  EXPECT_NEAR(shade(s, n10k, {0, 0, 0}, {0, 1, 0}, {3, 3, 0}).r, 1.0, 1e-9);
  const Material n0{{0, 0, 0}, {0, 0, 0}, {1, 1, 1}, 0.0};
  EXPECT_NEAR(shade(s, n0, {0, 0, 0}, {0, 1, 0}, {-3, 0.1, 0}).r, 1.0, 1e-12);  // x^0 = 1
}

TEST(ReferenceLighting, LightExactlyAtThePointAddsNothingAndLightJustAboveIsFull) {
  const Scene at = one_light(point_at({0, 0, 0}, {0, 0, 1}));
  const Rgb I0 = shade(at, kMatte, {0, 0, 0}, {0, 1, 0}, {0, 1, 0});
  EXPECT_TRUE(std::isfinite(I0.r));
  EXPECT_DOUBLE_EQ(I0.r, 0.0);
  const Scene above = one_light(point_at({0, 1e-4, 0}, {0, 0, 1}));
  EXPECT_NEAR(shade(above, kMatte, {0, 0, 0}, {0, 1, 0}, {0, 1, 0}).r, 0.5, 1e-12);
}

TEST(ReferenceFog, LinearInDistanceAndStepWhenStartEqualsEnd) {
  const std::optional<Fog> fog = Fog{{1.0, 0.0, 0.5}, 2.0, 4.0};
  const Rgb I{0.2, 0.4, 0.6};
  EXPECT_EQ(apply_fog(fog, I, 1.0), I);
  const Rgb mid = apply_fog(fog, I, 3.0);
  EXPECT_NEAR(mid.r, 0.6, 1e-12);
  EXPECT_NEAR(mid.g, 0.2, 1e-12);
  EXPECT_NEAR(mid.b, 0.55, 1e-12);
  EXPECT_EQ(apply_fog(fog, I, 9.0), fog->color);
  const std::optional<Fog> step = Fog{{1.0, 1.0, 1.0}, 3.0, 3.0};
  EXPECT_EQ(apply_fog(step, I, 2.999), I);
  EXPECT_EQ(apply_fog(step, I, 3.0), I);
  EXPECT_EQ(apply_fog(step, I, 3.001), step->color);
  EXPECT_EQ(apply_fog(std::nullopt, I, 100.0), I);
}

TEST(ReferencePixels, RoundAndClampWithoutGamma) {
  EXPECT_EQ(to_byte(0.0), 0);
  EXPECT_EQ(to_byte(-1.0), 0);
  EXPECT_EQ(to_byte(std::nan("")), 0);
  EXPECT_EQ(to_byte(0.5), 128);  // 127.5 rounds up
  EXPECT_EQ(to_byte(0.1), 26);   // 25.5 → 26
  EXPECT_EQ(to_byte(1.0), 255);
  EXPECT_EQ(to_byte(7.0), 255);
}

TEST(ReferenceRaster, ProjectsTheTargetToTheImageCentre) {
  Camera c;
  c.position = {0, 0, 2};
  c.target = {0, 0, 0};
  const auto p = project(c, 64, 32, {0, 0, 0});
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->x, 32.0, 1e-9);
  EXPECT_NEAR(p->y, 16.0, 1e-9);
  EXPECT_NEAR(p->depth_m, 2.0, 1e-12);
  const auto up = project(c, 64, 32, {0, 0.1, 0});
  EXPECT_LT(up->y, 16.0);  // row 0 is the top
  EXPECT_FALSE(project(c, 64, 32, {0, 0, 3}).has_value());
}

TEST(ReferenceRaster, NoLightsGivesExactlyAmbientTimesKa) {
  Scene s;
  s.camera.position = {0, 0, 3};
  s.ambient = {0.3, 0.5, 0.7};
  SceneObject o;
  o.mesh = make_sphere(1.0, 16, 8);
  o.material = Material{{0.5, 0.5, 1.0}, {1, 1, 1}, {1, 1, 1}, 8};
  s.objects.push_back(o);
  const auto f = render(s, s.camera, 32, 32, {});
  EXPECT_EQ(f.image.at(16, 16)[0], to_byte(0.15));
  EXPECT_EQ(f.image.at(16, 16)[1], to_byte(0.25));
  EXPECT_EQ(f.image.at(16, 16)[2], to_byte(0.7));
  EXPECT_EQ(f.object[0], -1);
  EXPECT_EQ(f.object[16 * 32 + 16], 0);
}

TEST(ReferenceRaster, TiledRaysSeeExactlyWhatEveryTriangleAgainstEveryRaySees) {
  // The hard cases for binning by projected bounds: a floor running behind the eye (corners with no
  // projection), objects overlapping in depth, one partly off screen, one smaller than a pixel, and an
  // image size that is no multiple of the tile.
  Scene s;
  s.camera.position = {0.0, 0.6, 1.5};
  s.camera.target = {0.0, 0.2, 0.0};
  s.camera.fov_y_deg = 70.0;
  s.camera.near_m = 0.05;
  s.camera.far_m = 30.0;
  s.ambient = {0.2, 0.2, 0.2};
  s.lights = {point_at({1.0, 2.0, 1.0})};
  s.lights[0].intensity = {0.8, 0.8, 0.8};
  const Material m{{1.0, 1.0, 1.0}, {0.6, 0.5, 0.4}, {0.5, 0.5, 0.5}, 16.0};
  SceneObject floor;
  floor.mesh = make_plane(20.0, 20.0);  // from 10 m in front to 10 m behind the eye
  floor.material = m;
  s.objects.push_back(floor);
  for (const auto& [pos, r] : {std::pair{Vec3{0.0, 0.3, 0.0}, 0.3},
                               {Vec3{0.15, 0.35, 0.2}, 0.2},
                               {Vec3{-1.4, 0.4, -0.5}, 0.5},
                               {Vec3{0.4, 0.05, 0.6}, 0.004}}) {
    SceneObject o;
    o.mesh = make_sphere(1.0, 24, 12);
    o.transform.translate_m = pos;
    o.transform.scale = {r, r, r};
    o.material = m;
    s.objects.push_back(o);
  }
  for (const Shading sh : {Shading::phong, Shading::flat}) {
    Options tiled;
    tiled.shading = sh;
    Options brute = tiled;
    brute.tiled = false;
    const int w = 97, h = 61;
    const auto a = render(s, s.camera, w, h, tiled);
    const auto b = render(s, s.camera, w, h, brute);
    EXPECT_EQ(a.image.rgba, b.image.rgba) << to_string(sh);
    EXPECT_EQ(a.object, b.object);
    EXPECT_EQ(a.triangle, b.triangle);
    EXPECT_EQ(a.depth_m, b.depth_m);
    std::size_t floor_px = 0, objects_seen = 0;
    std::vector<bool> seen(s.objects.size(), false);
    for (const auto o : a.object) {
      if (o == 0) ++floor_px;
      if (o >= 0) seen[static_cast<std::size_t>(o)] = true;
    }
    for (const bool v : seen) objects_seen += v ? 1 : 0;
    EXPECT_GT(floor_px, 1000u) << "the floor fills the lower image";
    EXPECT_GE(objects_seen, 4u) << "floor and at least three spheres are visible";
  }
}

}  // namespace
}  // namespace tactus::render::reference
