// What `tactus render` does: a scene file rendered headless, matching the reference.
#include <gtest/gtest.h>

#include "gl_fixture.hpp"
#include "tactus/render/offscreen.hpp"

namespace tactus::render::test {
namespace {

class OffscreenGLTest : public GlTest {};

TEST_F(OffscreenGLTest, SceneFileMatchesTheReference) {
  auto scene = load_scene(TACTUS_TEST_DATA_DIR "/render/ring.json");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  OffscreenJob job;
  job.width = 80;
  job.height = 60;
  job.lod_error_px = 0.0;
  auto r = render_offscreen(*scene, job);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->triangles_drawn, 2402u);
  const auto ref = reference::render(*scene, scene->camera, 80, 60, {});
  const auto c = compare(r->image, ref, false);
  EXPECT_LE(c.max_diff, 2) << c.worst;
  EXPECT_GT(c.lit_interior, 500u);
  // --shading overrides the scene's.
  job.shading = Shading::flat;
  auto flat = render_offscreen(*scene, job);
  ASSERT_TRUE(flat.ok());
  reference::Options ro;
  ro.shading = Shading::flat;
  EXPECT_LE(compare(flat->image, reference::render(*scene, scene->camera, 80, 60, ro), true).max_diff, 2);
}

TEST_F(OffscreenGLTest, BadJobsAreClearErrors) {
  const Scene s = lit_sphere_scene();
  OffscreenJob job;
  job.width = 0;
  auto r = render_offscreen(s, job);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("0x480"), std::string::npos) << r.error().message;
  job.width = 20000;
  EXPECT_FALSE(render_offscreen(s, job).ok());
  job.width = 64;
  job.ipd_m = -1.0;
  EXPECT_FALSE(render_offscreen(s, job).ok());
}

}  // namespace
}  // namespace tactus::render::test
