// A text overlay (HUD) drawn over whatever is in the bound framebuffer: stb_easy_font's bitmap font
// turned into quads, on a dark translucent box, in the top-left corner. Pixel-exact (integer quads,
// no texture), so it stays sharp at the output resolution and a test can tell which pixels it owns.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "tactus/core/result.hpp"
#include "tactus/render/target.hpp"

namespace tactus::render {

/// A rectangle of framebuffer pixels, origin at the top-left corner, y down (image rows).
struct PixelBox {
  int x = 0, y = 0, width = 0, height = 0;
  [[nodiscard]] bool empty() const noexcept { return width <= 0 || height <= 0; }
  [[nodiscard]] bool contains(int px, int py) const noexcept {
    return px >= x && px < x + width && py >= y && py < y + height;
  }
};

struct TextStyle {
  std::array<std::uint8_t, 4> colour{235, 235, 235, 255};  // RGBA of the glyphs
  std::array<std::uint8_t, 4> background{0, 0, 0, 176};    // RGBA of the box behind them (alpha 0: none)
  /// Framebuffer pixels per font unit (a glyph is 7 units tall, a line 12). 0: chosen from the
  /// framebuffer height, 1 below 720 pixels, 2 from 720, 3 from 1440, 4 from 2160.
  int scale = 0;
  int margin = 4;   // font units from the top-left corner of the framebuffer to the box
  int padding = 3;  // font units between the box's edge and the text
  bool operator==(const TextStyle&) const = default;
};

/// The font scale `style` gives for a framebuffer `fb_height` pixels high.
[[nodiscard]] int text_scale(const TextStyle& style, int fb_height) noexcept;

/// True when every line of `text` fits a fb_width × fb_height framebuffer whole (TextOverlay::draw
/// cuts lines that do not, and drops lines below the bottom): for callers that would rather wrap.
[[nodiscard]] bool text_fits(std::string_view text, int fb_width, int fb_height, const TextStyle& style = {});

/// Draws text with its own GL 3.3 core program, one VAO and one vertex buffer reused every frame.
/// Needs a current context to create, draw and destroy. Move-only.
class TextOverlay {
 public:
  [[nodiscard]] static Result<TextOverlay> create();

  /// Draws `text` (ASCII; '\n' starts a line; other bytes show as '?', a UTF-8 sequence as one '?')
  /// into the bound framebuffer, taken to be fb_width × fb_height, over what is there: the box first
  /// (blended), then the glyphs. Lines are cut at the last character that fits the framebuffer's
  /// width, and lines below its bottom are dropped; nothing is drawn for empty text or a framebuffer
  /// too small for one character. Returns the box drawn (empty when nothing was). Depth test, face
  /// culling and scissor are off while it draws; blending, program, VAO, buffer and viewport are put
  /// back as they were. Rebuilds and uploads the vertices only when text, style or size changed; the
  /// buffers grow only when the text needs more quads than they hold.
  PixelBox draw(std::string_view text, int fb_width, int fb_height, const TextStyle& style = {});

  /// Vertices the GL buffer holds (it grows, never shrinks): for tests of the no-regrowth rule.
  [[nodiscard]] std::size_t vertex_capacity() const noexcept { return gl_capacity_; }

 private:
  struct Vertex {
    float x, y;  // framebuffer pixels, origin top-left
    std::array<std::uint8_t, 4> rgba;
  };
  /// Lays `text` out into vertices_ (two triangles per quad, the box first); returns the box.
  PixelBox layout(std::string_view text, int fb_width, int fb_height, const TextStyle& style);
  /// Vertices enough for any `chars` characters (the box and the worst case per character).
  [[nodiscard]] static std::size_t vertices_for(std::size_t chars) noexcept;

  TextOverlay() = default;
  GlName program_, vao_, vbo_;
  int size_uniform_ = -1;
  std::size_t gl_capacity_ = 0;
  std::size_t shown_chars_ = 0;  // characters the last layout kept
  std::vector<Vertex> vertices_;
  std::vector<char> font_scratch_;  // stb_easy_font's output for one line
  std::string line_;                // one line, cleaned for the font (mutable: stb takes char*)
  // What the vertex buffer holds now, so an unchanged HUD is drawn without a rebuild.
  std::string last_text_;
  int last_w_ = -1, last_h_ = -1;
  TextStyle last_style_;
  PixelBox last_box_;
  std::size_t last_count_ = 0;
};

}  // namespace tactus::render
