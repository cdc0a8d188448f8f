// The LOD chain: simplified with meshoptimizer, chosen per object by projected screen-space error.
#include <gtest/gtest.h>

#include "gl_fixture.hpp"

namespace tactus::render::test {
namespace {

class LodGLTest : public GlTest {};

Scene torus_scene(double distance_m) {
  Scene s = lit_sphere_scene();
  s.camera.position = {0.0, 0.0, distance_m};
  s.camera.far_m = 100.0;
  s.objects[0].mesh = make_torus(0.6, 0.25, 120, 40);  // 9,600 triangles
  s.objects[0].transform.rotate_deg = {-50.0, 0.0, 0.0};
  return s;
}

TEST_F(LodGLTest, ChainHalvesTrianglesWithGrowingError) {
  ASSERT_TRUE(ctx().resize(64, 64).ok());
  auto r = SceneRenderer::create(torus_scene(3.0), {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto chain = r->lod_chain(0);
  ASSERT_GE(chain.size(), 4u);
  EXPECT_EQ(chain[0].triangles, 9600u);
  EXPECT_EQ(chain[0].error_m, 0.0);
  for (std::size_t i = 1; i < chain.size(); ++i) {
    EXPECT_LT(chain[i].triangles, chain[i - 1].triangles * 6 / 10) << "level " << i;
    EXPECT_GE(chain[i].error_m, chain[i - 1].error_m) << "level " << i;
    EXPECT_GT(chain[i].triangles, 0u);
  }
}

TEST_F(LodGLTest, FartherObjectsGetCoarserLevelsWithinTheErrorBudget) {
  const int w = 96, h = 96;
  ASSERT_TRUE(ctx().resize(w, h).ok());
  RendererOptions opts;
  opts.lod_error_px = 0.5;
  int previous = -1;
  for (double d : {2.5, 8.0, 30.0}) {
    const Scene s = torus_scene(d);
    auto r = SceneRenderer::create(s, opts);
    ASSERT_TRUE(r.ok());
    r->draw(s.camera, w, h);
    const auto& st = r->last_stats();
    ASSERT_EQ(st.lod_chosen.size(), 1u);
    EXPECT_GE(st.lod_chosen[0], previous) << "at " << d << " m";
    EXPECT_LE(st.max_projected_error_px, 0.5);
    previous = st.lod_chosen[0];
  }
  EXPECT_GE(previous, 2) << "a torus 30 m away covers a few pixels and needs few triangles";
}

TEST_F(LodGLTest, SubPixelBudgetKeepsTheImageCloseToFullDetail) {
  const int w = 128, h = 96;
  const Scene s = torus_scene(6.0);
  ASSERT_TRUE(ctx().resize(w, h).ok());
  RendererOptions full;
  full.lod = false;
  auto rf = SceneRenderer::create(s, full);
  ASSERT_TRUE(rf.ok());
  rf->draw(s.camera, w, h);
  const Image reference_image = read_framebuffer(w, h);
  RendererOptions lod;
  lod.lod_error_px = 0.5;
  auto rl = SceneRenderer::create(s, lod);
  ASSERT_TRUE(rl.ok());
  rl->draw(s.camera, w, h);
  const Image lod_image = read_framebuffer(w, h);
  EXPECT_LT(rl->last_stats().triangles_drawn, 9600u / 2) << "LOD should have cut the triangle count";
  const auto e = compare_images(reference_image, lod_image);
  EXPECT_GE(e.psnr_db, 40.0) << "max " << e.max_abs;
  // A forced coarse level is visibly worse: the measure can tell.
  rl->force_lod_level(100);
  rl->draw(s.camera, w, h);
  EXPECT_LT(compare_images(reference_image, read_framebuffer(w, h)).psnr_db, e.psnr_db);
}

TEST_F(LodGLTest, ReducedResolutionIsBlittedToTheOutputSize) {
  const Scene s = floor_scene();  // fills the bottom of the view: a flip or shift would show
  auto small = RenderTarget::create(32, 32);
  ASSERT_TRUE(small.ok());
  RendererOptions opts;
  opts.lod = false;
  auto r = SceneRenderer::create(s, opts);
  ASSERT_TRUE(r.ok());
  r->draw(s.camera, 32, 32);
  ASSERT_TRUE(ctx().resize(64, 64).ok());
  small->blit_to(ctx().target().framebuffer(), 64, 64);
  const Image up = read_framebuffer(64, 64);
  const auto ref = reference::render(s, s.camera, 64, 64, {});
  // Upscaled, the image is blurrier but in place: the object covers the same pixels, but for the
  // silhouette, where a 32-pixel-wide image is a 2-pixel blur wide at 64.
  std::size_t agree = 0, total = 0;
  for (std::size_t i = 0; i < ref.object.size(); ++i) {
    if (!ref.interior(static_cast<int>(i % 64), static_cast<int>(i / 64), false)) continue;
    ++total;
    if ((ref.object[i] >= 0) == (up.rgba[i * 4] > 0)) ++agree;
  }
  EXPECT_GT(total, 1000u);
  EXPECT_GE(static_cast<double>(agree), 0.97 * static_cast<double>(total));
}

TEST_F(LodGLTest, CoarseLevelsOfSeamedAndFacetedSpheresShowNoCracks) {
  // A UV sphere (a seam and split poles) and the same sphere faceted (per-corner normals): both get a
  // full chain, and at every level the disc is solid: no background pixel shows through a seam.
  const int w = 128, h = 128;
  ASSERT_TRUE(ctx().resize(w, h).ok());
  Scene s = lit_sphere_scene();
  s.ambient = {0.3, 0.3, 0.3};  // every surface pixel is visibly lit
  Mesh faceted;
  const Mesh uv = make_sphere(1.0, 64, 32);
  for (std::size_t t = 0; t < uv.indices.size(); t += 3) {
    const Vec3 a = uv.positions[uv.indices[t]], b = uv.positions[uv.indices[t + 1]],
               c = uv.positions[uv.indices[t + 2]];
    const Vec3 n = normalized(cross(b - a, c - a));
    for (const Vec3& p : {a, b, c}) {
      faceted.indices.push_back(static_cast<std::uint32_t>(faceted.positions.size()));
      faceted.positions.push_back(p);
      faceted.normals.push_back(n);
    }
  }
  for (const Mesh& m : {uv, faceted}) {
    s.objects[0].mesh = m;
    s.objects[0].transform.rotate_deg = {20.0, 90.0, 0.0};  // the seam and a pole face the camera
    auto r = SceneRenderer::create(s, {.shading = Shading::phong, .max_lod_levels = 5});
    ASSERT_TRUE(r.ok());
    const auto chain = r->lod_chain(0);
    ASSERT_EQ(chain.size(), 5u) << (&m == &uv ? "uv" : "faceted");
    EXPECT_LE(chain[4].triangles * 14, chain[0].triangles) << "four halvings";
    for (int level = 0; level < 5; ++level) {
      r->force_lod_level(level);
      r->draw(s.camera, w, h);
      const Image img = read_framebuffer(w, h);
      // The sphere's silhouette is a disc of radius ≈ 0.85 × h/2 about the centre; well inside it,
      // every pixel is surface.
      std::size_t holes = 0, inside = 0;
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
          const double dx = x + 0.5 - w / 2.0, dy = y + 0.5 - h / 2.0;
          if (std::hypot(dx, dy) > 0.75 * 0.85 * h / 2.0) continue;
          ++inside;
          const auto* p = img.at(x, y);
          if (p[0] + p[1] + p[2] < 30) ++holes;
        }
      EXPECT_GT(inside, 3000u);
      EXPECT_EQ(holes, 0u) << (&m == &uv ? "uv" : "faceted") << " sphere, level " << level;
    }
  }
}

}  // namespace
}  // namespace tactus::render::test
