// The text overlay (HUD) on a headless EGL context: it changes only the pixels of the box it reports,
// in the top-left corner, with glyphs in its colour on a darkened background; it leaves everything
// else bit for bit, copes with empty, very long and non-ASCII text and tiny framebuffers, puts the GL
// state back, and neither allocates nor grows its buffer for a text that does not get longer.
#include <epoxy/gl.h>

#include <string>

#include "alloc_counter.hpp"
#include "gl_fixture.hpp"
#include "tactus/render/text.hpp"

// Heap allocations are counted by the replaced operator new of tests/support/alloc_counter.cpp.

namespace tactus::render::test {
namespace {

class TextGl : public GlTest {
 protected:
  /// A w × h framebuffer cleared to a mid colour (so both darkening and brightening show).
  static Image cleared(int w, int h) {
    EXPECT_TRUE(ctx().resize(w, h).ok());
    glClearColor(0.25f, 0.5f, 0.75f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    return read_framebuffer(w, h);
  }
  static TextOverlay overlay() {
    auto t = TextOverlay::create();
    EXPECT_TRUE(t.ok()) << (t.ok() ? "" : t.error().message);
    return std::move(t).value();
  }
  static bool same_pixel(const Image& a, const Image& b, int x, int y) {
    const auto* p = a.at(x, y);
    const auto* q = b.at(x, y);
    return p[0] == q[0] && p[1] == q[1] && p[2] == q[2] && p[3] == q[3];
  }
  /// Pixels that differ outside `box` (must be 0), and text-coloured pixels inside it.
  struct Diff {
    int changed_outside = 0;
    int text_pixels = 0;
    int darkened = 0;  // inside the box, darker than before in every channel (the background)
    int changed_alpha = 0;
  };
  static Diff diff(const Image& before, const Image& after, const PixelBox& box,
                   const std::array<std::uint8_t, 4>& colour) {
    Diff d;
    for (int y = 0; y < after.height; ++y)
      for (int x = 0; x < after.width; ++x) {
        const auto* p = after.at(x, y);
        const auto* q = before.at(x, y);
        if (p[3] != q[3]) ++d.changed_alpha;
        if (!box.contains(x, y)) {
          if (!same_pixel(before, after, x, y)) ++d.changed_outside;
          continue;
        }
        if (p[0] == colour[0] && p[1] == colour[1] && p[2] == colour[2]) ++d.text_pixels;
        if (p[0] < q[0] && p[1] < q[1] && p[2] < q[2]) ++d.darkened;
      }
    return d;
  }
};

TEST_F(TextGl, DrawsOnlyInsideItsBoxInTheTopLeftWithBrightGlyphsOnADarkBox) {
  const Image before = cleared(320, 240);
  auto t = overlay();
  const TextStyle style;
  const PixelBox box = t.draw("haptic 1000.0 Hz", 320, 240, style);
  const Image after = read_framebuffer(320, 240);
  ASSERT_FALSE(box.empty());
  // Top-left corner: 4 px margin at scale 1 (below 720 pixels high), inside the left half and top fifth.
  EXPECT_EQ(box.x, 4);
  EXPECT_EQ(box.y, 4);
  EXPECT_LE(box.x + box.width, 160);
  EXPECT_LE(box.y + box.height, 48);
  EXPECT_EQ(box.height, 9 + 2 * 3) << "one line: 9 font units plus the padding";
  const Diff d = diff(before, after, box, style.colour);
  EXPECT_EQ(d.changed_outside, 0) << "every pixel outside the box is as it was";
  EXPECT_EQ(d.changed_alpha, 0) << "blending keeps the destination alpha";
  EXPECT_GE(d.text_pixels, 60) << "glyphs in the text colour";
  EXPECT_GE(d.darkened, box.width * box.height / 2) << "the box darkens what is behind it";
  // The glyphs are bright against the box: the brightest and darkest pixels inside are far apart.
  int darkest = 255, brightest = 0;
  for (int y = box.y; y < box.y + box.height; ++y)
    for (int x = box.x; x < box.x + box.width; ++x) {
      darkest = std::min(darkest, int{after.at(x, y)[0]});
      brightest = std::max(brightest, int{after.at(x, y)[0]});
    }
  EXPECT_GE(brightest - darkest, 150);
}

TEST_F(TextGl, ScalesTwiceFrom720PixelsHighAndKeepsEdgesOnPixels) {
  auto t = overlay();
  const Image small_before = cleared(640, 480);
  const PixelBox small = t.draw("render 60.0 Hz", 640, 480);
  const Image small_after = read_framebuffer(640, 480);
  const Image big_before = cleared(1280, 720);
  const PixelBox big = t.draw("render 60.0 Hz", 1280, 720);
  const Image big_after = read_framebuffer(1280, 720);
  ASSERT_FALSE(small.empty());
  ASSERT_FALSE(big.empty());
  EXPECT_EQ(big.x, 2 * small.x);
  EXPECT_EQ(big.width, 2 * small.width);
  EXPECT_EQ(big.height, 2 * small.height);
  // Each font pixel becomes a 2 × 2 block of identical pixels (no blur: integer quads).
  int mismatches = 0, text = 0;
  for (int y = 0; y < small.height; ++y)
    for (int x = 0; x < small.width; ++x) {
      const auto* s = small_after.at(small.x + x, small.y + y);
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const auto* b = big_after.at(big.x + 2 * x + dx, big.y + 2 * y + dy);
          if (b[0] != s[0] || b[1] != s[1] || b[2] != s[2]) ++mismatches;
        }
      text += s[0] == 235 ? 1 : 0;
    }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(text, 40);
  EXPECT_EQ(diff(small_before, small_after, small, TextStyle{}.colour).changed_outside, 0);
  EXPECT_EQ(diff(big_before, big_after, big, TextStyle{}.colour).changed_outside, 0);
  EXPECT_EQ(text_scale(TextStyle{}, 719), 1);
  EXPECT_EQ(text_scale(TextStyle{}, 720), 2);
  EXPECT_EQ(text_scale(TextStyle{}, 1440), 3);
  EXPECT_EQ(text_scale(TextStyle{.scale = 5}, 100), 5);
}

TEST_F(TextGl, EmptyTextDrawsNothing) {
  auto t = overlay();
  for (const char* text : {"", " ", "   \n  ", "\n\n"}) {
    const Image before = cleared(160, 120);
    const PixelBox box = t.draw(text, 160, 120);
    const Image after = read_framebuffer(160, 120);
    EXPECT_TRUE(box.empty()) << "'" << text << "'";
    EXPECT_EQ(compare_images(before, after).differing_pixels, 0u) << "'" << text << "'";
  }
  // After text, an empty string draws nothing either (no stale vertices).
  (void)cleared(160, 120);
  EXPECT_FALSE(t.draw("x", 160, 120).empty());
  const Image before = cleared(160, 120);
  EXPECT_TRUE(t.draw("", 160, 120).empty());
  EXPECT_EQ(compare_images(before, read_framebuffer(160, 120)).differing_pixels, 0u);
}

TEST_F(TextGl, VeryLongTextIsCutAtTheFramebufferEdges) {
  auto t = overlay();
  // 100,000 characters on one line, then 500 more lines: cut at the right edge, dropped below the bottom.
  std::string text(100'000, 'W');
  for (int i = 0; i < 500; ++i) text += "\nline " + std::to_string(i) + " \x01\x7f\xff\xe2\x80\x94";
  const Image before = cleared(200, 100);
  const PixelBox box = t.draw(text, 200, 100);
  const Image after = read_framebuffer(200, 100);
  ASSERT_FALSE(box.empty());
  EXPECT_LE(box.x + box.width, 200 - 4) << "the margin stays on the right too";
  EXPECT_LE(box.y + box.height, 100 - 4);
  EXPECT_GT(box.width, 150);
  EXPECT_EQ(diff(before, after, box, TextStyle{}.colour).changed_outside, 0);
  EXPECT_FALSE(text_fits(text, 200, 100));
  EXPECT_TRUE(text_fits("haptic 1000.0 Hz", 200, 100));
  EXPECT_FALSE(text_fits("haptic 1000.0 Hz | render 60.0 Hz | force 0.00 N", 200, 100));
  EXPECT_FALSE(text_fits("a\nb\nc\nd\ne\nf\ng\nh", 200, 100)) << "eight lines are taller than 100 px";
  // The buffer holds what was shown, not the 100,000 characters.
  EXPECT_LT(t.vertex_capacity(), 100'000u);
}

TEST_F(TextGl, NonAsciiBytesShowAsQuestionMarks) {
  auto t = overlay();
  (void)cleared(160, 60);
  (void)t.draw("a?b?c", 160, 60);
  const Image expected = read_framebuffer(160, 60);
  (void)cleared(160, 60);
  const std::string odd = std::string("a\xe2\x80\x94") + "b\x01" + "c";  // an em dash (3 UTF-8 bytes), a control byte
  (void)t.draw(odd, 160, 60);
  EXPECT_EQ(compare_images(expected, read_framebuffer(160, 60)).differing_pixels, 0u);
}

TEST_F(TextGl, TinyFramebufferDoesNotCrash) {
  auto t = overlay();
  for (const int size : {1, 2, 8, 16, 24}) {
    const Image before = cleared(size, size);
    const PixelBox box = t.draw("haptic 1000.0 Hz | render 60.0 Hz", size, size);
    const Image after = read_framebuffer(size, size);
    EXPECT_LE(box.x + box.width, size);
    EXPECT_LE(box.y + box.height, size);
    EXPECT_EQ(diff(before, after, box, TextStyle{}.colour).changed_outside, 0) << size << " px";
  }
  // Sizes that are not framebuffers at all.
  EXPECT_TRUE(t.draw("x", 0, 10).empty());
  EXPECT_TRUE(t.draw("x", 10, -1).empty());
}

TEST_F(TextGl, PutsBackTheStateTheSceneRendererReliesOn) {
  const Scene scene = lit_sphere_scene();
  const Image plain = render_gl(scene, Shading::phong, 96, 96);
  ASSERT_TRUE(ctx().resize(96, 96).ok());
  RendererOptions opts;
  opts.lod = false;
  auto r = SceneRenderer::create(scene, opts);
  ASSERT_TRUE(r.ok());
  auto t = overlay();
  r->draw(scene.camera, 96, 96);
  glViewport(3, 5, 40, 30);
  glEnable(GL_DEPTH_TEST);
  glEnable(GL_CULL_FACE);
  glDisable(GL_BLEND);
  EXPECT_FALSE(t.draw("haptic 1000.0 Hz", 96, 96).empty());
  EXPECT_EQ(glIsEnabled(GL_DEPTH_TEST), GL_TRUE);
  EXPECT_EQ(glIsEnabled(GL_CULL_FACE), GL_TRUE);
  EXPECT_EQ(glIsEnabled(GL_BLEND), GL_FALSE);
  EXPECT_EQ(glIsEnabled(GL_SCISSOR_TEST), GL_FALSE);
  GLint viewport[4] = {}, program = -1, vao = -1;
  glGetIntegerv(GL_VIEWPORT, viewport);
  glGetIntegerv(GL_CURRENT_PROGRAM, &program);
  glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &vao);
  EXPECT_EQ(viewport[0], 3);
  EXPECT_EQ(viewport[1], 5);
  EXPECT_EQ(viewport[2], 40);
  EXPECT_EQ(viewport[3], 30);
  EXPECT_EQ(program, 0);
  EXPECT_EQ(vao, 0);
  // The next scene frame is the same as one never preceded by text.
  r->draw(scene.camera, 96, 96);
  ctx().finish();
  EXPECT_EQ(compare_images(plain, read_framebuffer(96, 96)).differing_pixels, 0u);
  EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
}

TEST_F(TextGl, TextOfTheSameLengthNeitherAllocatesNorGrowsTheBuffer) {
  auto t = overlay();
  (void)cleared(640, 360);
  // The widest and the narrowest glyphs, and a status line whose digits change.
  (void)t.draw("haptic  999.9 Hz | render  59.4 Hz", 640, 360);
  (void)t.draw("haptic  999.9 Hz | render  59.4 Hz", 640, 360);  // llvmpipe compiles its variants
  const std::size_t capacity = t.vertex_capacity();
  ASSERT_GT(capacity, 0u);
  const std::uint64_t before = tactus::test::heap_allocations();
  const PixelBox a = t.draw("haptic 1000.1 Hz | render  60.0 Hz", 640, 360);
  const PixelBox b = t.draw("WWWWWWWWWWWWWWWWWWWWWWWWWWWWWWWWWW", 640, 360);
  const PixelBox c = t.draw("WWWWWWWWWWWWWWWWWWWWWWWWWWWWWWWWWW", 640, 360);  // unchanged: drawn as it is
  const PixelBox d = t.draw("short", 640, 360);
  EXPECT_EQ(tactus::test::heap_allocations() - before, 0u);
  EXPECT_EQ(t.vertex_capacity(), capacity);
  EXPECT_FALSE(a.empty());
  EXPECT_GT(b.width, a.width);
  EXPECT_EQ(c.width, b.width);
  EXPECT_LT(d.width, a.width);
  // A longer text grows it.
  (void)t.draw("haptic 1000.1 Hz | render  60.0 Hz | force 1.25 N | contacts 2", 640, 360);
  EXPECT_GT(t.vertex_capacity(), capacity);
}

TEST_F(TextGl, DrawsInTheColourAsked) {
  auto t = overlay();
  const Image before = cleared(200, 60);
  TextStyle red;
  red.colour = {255, 72, 64, 255};
  const PixelBox box = t.draw("device LOST", 200, 60, red);
  const Image after = read_framebuffer(200, 60);
  const Diff d = diff(before, after, box, red.colour);
  EXPECT_GE(d.text_pixels, 40);
  EXPECT_EQ(d.changed_outside, 0);
  EXPECT_EQ(diff(before, after, box, TextStyle{}.colour).text_pixels, 0) << "no white glyph pixels";
}

}  // namespace
}  // namespace tactus::render::test
