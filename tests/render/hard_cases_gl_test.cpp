// The hard cases of the lighting equation, in GL against the CPU reference and against what a
// user must see (no NaN speckle, no light leaking through a surface).
#include <gtest/gtest.h>

#include "gl_fixture.hpp"

namespace tactus::render::test {
namespace {

class HardCasesGLTest : public GlTest {};

const std::string kData = TACTUS_TEST_DATA_DIR "/render/";

// Every pixel on an object equals `value` in every channel.
void expect_object_pixels(const Image& gl, const reference::Frame& ref, std::uint8_t value, std::size_t min_count) {
  std::size_t n = 0;
  for (int y = 0; y < gl.height; ++y)
    for (int x = 0; x < gl.width; ++x) {
      if (!ref.interior(x, y, false) || ref.object[static_cast<std::size_t>(y * gl.width + x)] < 0) continue;
      ++n;
      for (int c = 0; c < 3; ++c) ASSERT_EQ(gl.at(x, y)[c], value) << "pixel " << x << "," << y;
    }
  EXPECT_GE(n, min_count);
}

const std::array<Shading, 3> kFilled = {Shading::flat, Shading::gouraud, Shading::phong};

TEST_F(HardCasesGLTest, PointLightExactlyAtTheSurfaceAddsNothingAndMakesNoNaN) {
  // The light sits on the floor plane (on a vertex): L·N = 0 everywhere, d = 0 at the vertex.
  Scene s = floor_scene();
  Light l;
  l.position = {0.0, 0.0, 0.0};
  l.attenuation = {0.0, 0.0, 1.0};
  s.lights = {l};
  for (Shading sh : kFilled) {
    SCOPED_TRACE(to_string(sh));
    expect_matches_reference(s, sh, 64, 48);
    const Image gl = render_gl(s, sh, 64, 48);
    expect_object_pixels(gl, reference::render(s, s.camera, 64, 48, {}), 51, 300);  // 0.2 · 255
  }
}

TEST_F(HardCasesGLTest, PointLightJustAboveTheSurface) {
  // d → 0: a 1 mm high light with f = min(1, 1/d²) makes a small full-strength spot.
  Scene s = floor_scene();
  // Straight down on the light, odd image size: the centre pixel's ray hits the point below it.
  s.camera.position = {0.0, 1.5, 0.0};
  s.camera.up = {0.0, 0.0, -1.0};
  Light l;
  l.position = {0.0, 0.001, 0.0};
  l.attenuation = {0.0, 0.0, 1.0};
  s.lights = {l};
  s.objects[0].material->ks = {0.0, 0.0, 0.0};
  expect_matches_reference(s, Shading::phong, 63, 63);
  expect_matches_reference(s, Shading::gouraud, 63, 63);
  const Image gl = render_gl(s, Shading::phong, 63, 63);
  EXPECT_EQ(gl.at(31, 31)[0], 255) << "the spot under the light is missing (0.2 + 0.8 = 1)";
  EXPECT_LT(gl.at(20, 31)[0], 60) << "only the point under the light is lit";
}

TEST_F(HardCasesGLTest, GrazingLight) {
  Scene s = floor_scene();
  Light d;
  d.type = LightType::directional;
  d.direction = {-1.0, 0.0, 0.0};  // exactly along the floor: L·N = 0
  s.lights = {d};
  for (Shading sh : kFilled) {
    SCOPED_TRACE(to_string(sh));
    const Image gl = render_gl(s, sh, 48, 48);
    expect_object_pixels(gl, reference::render(s, s.camera, 48, 48, {}), 51, 300);
  }
  // Barely above and barely below the horizon: a sliver of light, then none.
  for (double y : {-0.02, 0.02}) {
    s.lights[0].direction = {-1.0, y, 0.3};
    for (Shading sh : kFilled) {
      SCOPED_TRACE(to_string(sh) + std::string(" y=") + std::to_string(y));
      expect_matches_reference(s, sh, 48, 48);
    }
  }
}

TEST_F(HardCasesGLTest, LightBehindTheSurfaceAddsNothing) {
  Scene s = floor_scene();
  Light l;
  l.position = {0.1, -0.5, 0.2};
  l.intensity = {5.0, 5.0, 5.0};
  Light d;
  d.type = LightType::directional;
  d.direction = {0.0, 1.0, 0.0};  // shining upward from below
  s.lights = {l, d};
  for (Shading sh : kFilled) {
    SCOPED_TRACE(to_string(sh));
    const Image gl = render_gl(s, sh, 48, 48);
    expect_object_pixels(gl, reference::render(s, s.camera, 48, 48, {}), 51, 300);
  }
}

TEST_F(HardCasesGLTest, ShininessOneAndTenThousand) {
  for (double n : {1.0, 10000.0}) {
    SCOPED_TRACE(n);
    const Scene s = lit_sphere_scene(n);
    expect_matches_reference(s, Shading::phong, 80, 80);
    expect_matches_reference(s, Shading::phong, 80, 80, /*blinn=*/true);
    expect_matches_reference(s, Shading::gouraud, 80, 80);
  }
}

Scene file_square(const std::string& file) {
  Scene s = floor_scene();
  s.camera.position = {0.0, 1.0, 0.6};
  auto m = load_obj(kData + file);
  EXPECT_TRUE(m.ok()) << (m.ok() ? "" : m.error().message);
  if (m) s.objects[0].mesh = std::move(m).value();
  Light l;
  l.position = {0.3, 0.6, 0.2};
  l.attenuation = {0.5, 0.5, 0.0};
  s.lights = {l};
  return s;
}

TEST_F(HardCasesGLTest, ZeroLengthNormalsInAFileFallBackToTheFaceNormal) {
  const Scene s = file_square("zero_normals.obj");
  for (Shading sh : kFilled) {
    SCOPED_TRACE(to_string(sh));
    expect_matches_reference(s, sh, 64, 64, false, 200, /*same_triangle=*/true);
  }
  // No NaN speckle: every object pixel is lit at least by the ambient term.
  const Image gl = render_gl(s, Shading::phong, 64, 64);
  const auto ref = reference::render(s, s.camera, 64, 64, {});
  for (std::size_t i = 0; i < ref.object.size(); ++i)
    if (ref.object[i] >= 0 && ref.interior(static_cast<int>(i % 64), static_cast<int>(i / 64), true)) {
      EXPECT_GE(gl.rgba[i * 4], 51);
    }
}

TEST_F(HardCasesGLTest, FlippedNormalsInAFileAreUsedAsGiven) {
  // Normals pointing into the surface: the light in front adds nothing, so the square shows
  // ambient only (and the specular lobe does not appear).
  const Scene s = file_square("flipped_normals.obj");
  for (Shading sh : {Shading::gouraud, Shading::phong}) {
    SCOPED_TRACE(to_string(sh));
    expect_matches_reference(s, sh, 64, 64);
    const Image gl = render_gl(s, sh, 64, 64);
    expect_object_pixels(gl, reference::render(s, s.camera, 64, 64, {}), 51, 300);
  }
  // Flat shading uses the face normal from the winding, which faces the light.
  expect_matches_reference(s, Shading::flat, 64, 64);
  const Image flat = render_gl(s, Shading::flat, 64, 64);
  EXPECT_GT(flat.at(32, 32)[0], 51);
}

TEST_F(HardCasesGLTest, DegenerateTrianglesDrawNothingInAnyModel) {
  const Scene s = file_square("degenerate.obj");
  for (Shading sh : kFilled) {
    SCOPED_TRACE(to_string(sh));
    expect_matches_reference(s, sh, 64, 64, false, 200, true);
  }
  // The same square without the degenerate triangles renders identically.
  Scene clean = s;
  clean.objects[0].mesh.indices.resize(6);
  for (Shading sh : {Shading::wireframe, Shading::flat, Shading::gouraud, Shading::phong}) {
    SCOPED_TRACE(to_string(sh));
    EXPECT_EQ(compare_images(render_gl(s, sh, 64, 64), render_gl(clean, sh, 64, 64)).max_abs, 0);
  }
}

TEST_F(HardCasesGLTest, NoLightsIsAmbientOnlyInEveryModel) {
  Scene s = lit_sphere_scene();
  s.lights.clear();
  s.ambient = {0.4, 0.4, 0.4};
  s.objects[0].material->ka = {0.5, 0.5, 0.5};  // 0.2 → 51
  for (Shading sh : kFilled) {
    SCOPED_TRACE(to_string(sh));
    const Image gl = render_gl(s, sh, 48, 48);
    expect_object_pixels(gl, reference::render(s, s.camera, 48, 48, {}), 51, 300);
  }
  const Image wire = render_gl(s, Shading::wireframe, 48, 48);
  std::size_t lines = 0;
  for (std::size_t i = 0; i < wire.rgba.size(); i += 4) {
    if (wire.rgba[i] == 0) continue;
    ++lines;
    EXPECT_EQ(wire.rgba[i], 51);
  }
  EXPECT_GT(lines, 50u);
}

TEST_F(HardCasesGLTest, FogStartEqualsEndIsAStep) {
  Scene s = floor_scene();
  s.camera.position = {0.0, 0.9, 2.0};
  s.fog = Fog{{0.0, 0.0, 1.0}, 2.2, 2.2};
  Light d;
  d.type = LightType::directional;
  d.direction = {0.0, -1.0, 0.0};
  s.lights = {d};
  const int w = 64, h = 48;
  for (Shading sh : kFilled) {
    SCOPED_TRACE(to_string(sh));
    const Image gl = render_gl(s, sh, w, h);
    reference::Options ro;
    ro.shading = sh;
    const auto ref = reference::render(s, s.camera, w, h, ro);
    // Skip the pixels whose distance sits on the step, where float and double may fall either side.
    const auto c = compare(gl, ref, sh == Shading::flat, [&](int x, int y) {
      return std::abs(ref.distance_m[static_cast<std::size_t>(y * w + x)] - 2.2) < 1e-3;
    });
    EXPECT_LE(c.max_diff, 2) << c.worst;
    EXPECT_GT(c.lit_interior, sh == Shading::flat ? 15u : 50u);
    // Both sides of the step are on screen: pure fog beyond, no fog before.
    bool fogged = false, clear = false;
    for (std::size_t i = 0; i < ref.object.size(); ++i) {
      if (ref.object[i] < 0) continue;
      if (ref.distance_m[i] > 2.25) {
        fogged = true;
        EXPECT_EQ(gl.rgba[i * 4], 0);
        EXPECT_EQ(gl.rgba[i * 4 + 2], 255);
      } else if (ref.distance_m[i] < 2.15) {
        clear = true;
      }
    }
    EXPECT_TRUE(fogged);
    EXPECT_TRUE(clear);
  }
}

}  // namespace
}  // namespace tactus::render::test
