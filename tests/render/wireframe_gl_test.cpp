// Wireframe draws the visible edges only: edges hidden behind a surface are removed.
#include <gtest/gtest.h>

#include <cmath>

#include "gl_fixture.hpp"

namespace tactus::render::test {
namespace {

class WireframeGLTest : public GlTest {};

struct Sample {
  double x, y;
  bool visible;
  bool ambiguous;  // within a few mm of a surface: may or may not be drawn
};

// Samples every triangle edge of every drawn object; classifies each sample as visible or hidden
// against the reference depth buffer (ambiguous ones, within a few mm of a surface, are dropped).
std::vector<Sample> edge_samples(const Scene& s, int w, int h, const reference::Frame& ref) {
  std::vector<Sample> out;
  for (const auto& o : s.objects) {
    for (std::size_t t = 0; t < o.mesh.indices.size(); t += 3) {
      for (int k = 0; k < 3; ++k) {
        const Vec3 a = o.transform.apply_point(o.mesh.positions[o.mesh.indices[t + static_cast<std::size_t>(k)]]);
        const Vec3 b =
            o.transform.apply_point(o.mesh.positions[o.mesh.indices[t + static_cast<std::size_t>((k + 1) % 3)]]);
        for (int i = 1; i < 200; ++i) {
          const Vec3 p = a + (b - a) * (i / 200.0);
          const auto pr = reference::project(s.camera, w, h, p);
          if (!pr) continue;
          const int px = static_cast<int>(std::floor(pr->x)), py = static_cast<int>(std::floor(pr->y));
          if (px < 1 || py < 1 || px >= w - 1 || py >= h - 1) continue;
          double nearest = std::numeric_limits<double>::infinity();
          double farthest = 0.0;
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const double d = ref.depth_m[static_cast<std::size_t>((py + dy) * w + px + dx)];
              nearest = std::min(nearest, d);
              farthest = std::max(farthest, d);
            }
          if (farthest < pr->depth_m - 0.05)
            out.push_back({pr->x, pr->y, false, false});  // behind a surface
          else if (nearest > pr->depth_m - 0.005)
            out.push_back({pr->x, pr->y, true, false});
          else
            out.push_back({pr->x, pr->y, false, true});
        }
      }
    }
  }
  return out;
}

TEST_F(WireframeGLTest, HiddenEdgesAreRemovedAndVisibleEdgesDrawn) {
  Scene s;
  s.camera.position = {1.4, 1.1, 2.0};
  s.camera.target = {0.0, 0.0, 0.0};
  s.camera.fov_y_deg = 50.0;
  s.camera.near_m = 0.1;
  s.ambient = {1.0, 1.0, 1.0};
  SceneObject box;
  box.mesh = make_box(1.0, 1.0, 1.0);
  box.material = Material{{1.0, 1.0, 1.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, 1.0};
  s.objects.push_back(box);
  const int w = 96, h = 96;
  const Image gl = render_gl(s, Shading::wireframe, w, h);
  const auto ref = reference::render(s, s.camera, w, h, {});
  const auto samples = edge_samples(s, w, h, ref);
  auto lit = [&](int x, int y) { return gl.at(x, y)[0] > 0; };

  std::size_t visible = 0, hidden = 0;
  for (const auto& smp : samples) {
    if (!smp.visible) continue;
    ++visible;
    const int px = static_cast<int>(smp.x), py = static_cast<int>(smp.y);
    bool any = false;
    for (int dy = -1; dy <= 1 && !any; ++dy)
      for (int dx = -1; dx <= 1 && !any; ++dx) any = lit(px + dx, py + dy);
    ASSERT_TRUE(any) << "visible edge missing near (" << smp.x << ", " << smp.y << ")";
  }
  for (const auto& smp : samples) {
    if (smp.visible || smp.ambiguous) continue;
    // Only where no edge that may be drawn passes within 2.5 px.
    bool near_visible = false;
    for (const auto& v : samples)
      if ((v.visible || v.ambiguous) && std::hypot(v.x - smp.x, v.y - smp.y) < 2.5) {
        near_visible = true;
        break;
      }
    if (near_visible) continue;
    ++hidden;
    ASSERT_FALSE(lit(static_cast<int>(smp.x), static_cast<int>(smp.y)))
        << "hidden edge drawn at (" << smp.x << ", " << smp.y << ")";
  }
  EXPECT_GT(visible, 200u);
  EXPECT_GT(hidden, 100u) << "the test scene must have hidden edges to check";
  // Faces are not filled: the middle of a visible face away from its edges is background.
  std::size_t lit_pixels = 0, object_pixels = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (ref.object[static_cast<std::size_t>(y * w + x)] >= 0) ++object_pixels;
      if (lit(x, y)) ++lit_pixels;
    }
  EXPECT_LT(lit_pixels * 3, object_pixels);
}

TEST_F(WireframeGLTest, AnObjectInFrontHidesTheEdgesOfOneBehind) {
  Scene s;
  s.camera.position = {0.0, 0.0, 3.0};
  s.camera.fov_y_deg = 40.0;
  s.ambient = {1.0, 1.0, 1.0};
  SceneObject back;
  back.mesh = make_sphere(0.8, 24, 12);
  back.transform.translate_m = {0.0, 0.0, -1.0};
  back.material = Material{{0.0, 1.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, 1.0};
  SceneObject front;
  front.mesh = make_box(0.8, 0.8, 0.2);
  front.transform.translate_m = {0.0, 0.0, 0.5};
  front.material = Material{{1.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, 1.0};
  s.objects = {back, front};
  const Image gl = render_gl(s, Shading::wireframe, 96, 96);
  // Inside the box's front face (but off its edges and diagonal) nothing of the sphere shows.
  const auto tl = reference::project(s.camera, 96, 96, {-0.4, 0.4, 0.6});
  const auto br = reference::project(s.camera, 96, 96, {0.4, -0.4, 0.6});
  ASSERT_TRUE(tl && br);
  std::size_t green_outside = 0, checked = 0;
  for (int y = static_cast<int>(tl->y) + 3; y < static_cast<int>(br->y) - 3; ++y)
    for (int x = static_cast<int>(tl->x) + 3; x < static_cast<int>(br->x) - 3; ++x) {
      ++checked;
      EXPECT_EQ(gl.at(x, y)[1], 0) << "sphere edge shows through the box at " << x << "," << y;
    }
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x)
      if (gl.at(x, y)[1] > 0) ++green_outside;
  EXPECT_GT(checked, 400u);
  EXPECT_GT(green_outside, 100u) << "the sphere's visible edges should be drawn around the box";
}

TEST_F(WireframeGLTest, EdgeColoursAreTheReferencesGouraudLighting) {
  // Edges are lit per vertex like Gouraud, and Gouraud colour is continuous across an edge: an edge
  // pixel shows the reference's Gouraud colour at that pixel, up to the colour change over the half
  // pixel a line may sit off the true edge (measured: at most 2/255 on this sphere).
  const int w = 128, h = 128;
  Scene s = lit_sphere_scene();
  s.objects[0].mesh = make_sphere(1.0, 24, 12);
  const Image gl = render_gl(s, Shading::wireframe, w, h);
  reference::Options ro;
  ro.shading = Shading::gouraud;
  const auto ref = reference::render(s, s.camera, w, h, ro);
  std::size_t edge_px = 0;
  int worst = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const auto* p = gl.at(x, y);
      if (p[0] + p[1] + p[2] == 0) continue;     // not an edge pixel (background or empty face)
      if (!ref.interior(x, y, false)) continue;  // near the silhouette the surface may not be there
      ++edge_px;
      int d = 0;
      for (int ch = 0; ch < 3; ++ch) d = std::max(d, std::abs(int{p[ch]} - int{ref.image.at(x, y)[ch]}));
      worst = std::max(worst, d);
    }
  EXPECT_GT(edge_px, 500u);
  EXPECT_LE(worst, 3) << "edge pixels lit unlike the surface they lie on";
}

}  // namespace
}  // namespace tactus::render::test
