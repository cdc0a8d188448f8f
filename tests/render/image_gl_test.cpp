// Reading the framebuffer and writing PNGs: row 0 is the top, bytes survive the round trip.
#include <gtest/gtest.h>
#include <stb_image.h>

#include <filesystem>

#include "gl_fixture.hpp"
#include "tactus/render/stereo.hpp"

namespace tactus::render::test {
namespace {

class ImageGLTest : public GlTest {};

TEST_F(ImageGLTest, RowZeroIsTheTopOfTheImage) {
  // The floor seen from above at an angle fills the bottom of the view, not the top.
  const Image gl = render_gl(floor_scene(), Shading::phong, 40, 40);
  EXPECT_EQ(gl.at(20, 0)[0], 0);
  EXPECT_GT(gl.at(20, 39)[0], 0);
}

TEST_F(ImageGLTest, PngRoundTrip) {
  const Image gl = render_gl(lit_sphere_scene(), Shading::phong, 48, 32);
  const auto path = std::filesystem::temp_directory_path() / "tactus_render_png_test.png";
  ASSERT_TRUE(write_png(path, gl).ok());
  int w = 0, h = 0, n = 0;
  unsigned char* data = stbi_load(path.string().c_str(), &w, &h, &n, 4);
  ASSERT_NE(data, nullptr);
  EXPECT_EQ(w, 48);
  EXPECT_EQ(h, 32);
  EXPECT_TRUE(std::equal(gl.rgba.begin(), gl.rgba.end(), data));
  stbi_image_free(data);
  std::filesystem::remove(path);
}

TEST_F(ImageGLTest, PngErrorNamesThePath) {
  const Image gl = render_gl(lit_sphere_scene(), Shading::phong, 8, 8);
  const auto st = write_png("/nonexistent-dir/x.png", gl);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("/nonexistent-dir/x.png"), std::string::npos);
  EXPECT_FALSE(write_png("/tmp/empty.png", Image{}).ok());
}

class StereoGLTest : public GlTest {};

TEST_F(StereoGLTest, EyesAreIpdApartAndSeeShiftedImages) {
  const Camera c = lit_sphere_scene().camera;
  const Camera l = eye_camera(c, Eye::left, 0.064), r = eye_camera(c, Eye::right, 0.064);
  EXPECT_NEAR(norm(r.position - l.position), 0.064, 1e-12);
  EXPECT_NEAR(norm((r.target - r.position) - (c.target - c.position)), 0.0, 1e-12);  // parallel views
  EXPECT_LT(l.position.x, r.position.x);  // camera looks down −Z: right is +X
}

TEST_F(StereoGLTest, SideBySideMatchesTwoSingleEyeRenders) {
  Scene s = lit_sphere_scene();
  const double ipd = 0.3;  // exaggerated so the shift is several pixels at 64 px
  const int w = 128, h = 64;
  ASSERT_TRUE(ctx().resize(w, h).ok());
  RendererOptions opts;
  opts.lod = false;
  auto r = SceneRenderer::create(s, opts);
  ASSERT_TRUE(r.ok());
  draw_stereo_side_by_side(*r, s.camera, ipd, w, h);
  const Image left = read_framebuffer_region(0, 0, w / 2, h);
  const Image right = read_framebuffer_region(w / 2, 0, w / 2, h);
  // Each half equals the reference of that eye (aspect of a half).
  for (auto [img, eye] : {std::pair{&left, Eye::left}, std::pair{&right, Eye::right}}) {
    const auto ref = reference::render(s, eye_camera(s.camera, eye, ipd), w / 2, h, {});
    const auto c = compare(*img, ref, false);
    EXPECT_LE(c.max_diff, 2) << c.worst;
    EXPECT_GT(c.lit_interior, 300u);
  }
  // The sphere sits further right in the left eye's view than in the right eye's.
  auto centroid_x = [](const Image& im) {
    double sx = 0, n = 0;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x)
        if (im.at(x, y)[0] > 0) {
          sx += x;
          n += 1;
        }
    return sx / n;
  };
  EXPECT_GT(centroid_x(left) - centroid_x(right), 2.0);
}

TEST_F(StereoGLTest, TwoTargetsHoldOneEyeEach) {
  Scene s = lit_sphere_scene();
  auto left = RenderTarget::create(48, 48);
  auto right = RenderTarget::create(48, 48);
  ASSERT_TRUE(left.ok() && right.ok());
  RendererOptions opts;
  opts.lod = false;
  auto r = SceneRenderer::create(s, opts);
  ASSERT_TRUE(r.ok());
  draw_stereo_targets(*r, s.camera, 0.3, *left, *right);
  const Image ri = read_framebuffer(48, 48);
  left->bind();
  const Image li = read_framebuffer(48, 48);
  for (auto [img, eye] : {std::pair{&li, Eye::left}, std::pair{&ri, Eye::right}}) {
    const auto ref = reference::render(s, eye_camera(s.camera, eye, 0.3), 48, 48, {});
    EXPECT_LE(compare(*img, ref, false).max_diff, 2);
  }
  EXPECT_GT(compare_images(li, ri).max_abs, 50);
}

}  // namespace
}  // namespace tactus::render::test
