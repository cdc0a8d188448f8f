// Move-only RAII owners of GL objects, and an offscreen render target (FBO with colour + depth).
// All of these need a current GL context when created and destroyed.
#pragma once

#include <cstdint>

#include "tactus/core/result.hpp"

namespace tactus::render {

/// One GL object name with its deleter; 0 means "none".
class GlName {
 public:
  using Deleter = void (*)(std::uint32_t) noexcept;
  GlName() noexcept = default;
  GlName(std::uint32_t name, Deleter deleter) noexcept : name_(name), deleter_(deleter) {}
  GlName(GlName&& o) noexcept : name_(o.name_), deleter_(o.deleter_) { o.name_ = 0; }
  GlName& operator=(GlName&& o) noexcept {
    if (this != &o) {
      reset();
      name_ = o.name_;
      deleter_ = o.deleter_;
      o.name_ = 0;
    }
    return *this;
  }
  GlName(const GlName&) = delete;
  GlName& operator=(const GlName&) = delete;
  ~GlName() { reset(); }

  [[nodiscard]] std::uint32_t get() const noexcept { return name_; }
  explicit operator bool() const noexcept { return name_ != 0; }
  /// Gives up ownership without deleting.
  std::uint32_t release() noexcept {
    const auto n = name_;
    name_ = 0;
    return n;
  }
  void reset() noexcept {
    if (name_ != 0 && deleter_ != nullptr) deleter_(name_);
    name_ = 0;
  }

 private:
  std::uint32_t name_ = 0;
  Deleter deleter_ = nullptr;
};

GlName make_buffer();
GlName make_vertex_array();
GlName make_framebuffer();
GlName make_renderbuffer();
GlName make_texture();
GlName make_query();

/// glFinish on the calling thread's current context: after a buffer swap, the point a frame counts
/// as presented (and a motion-to-photon stamp is taken).
void finish_gl() noexcept;

/// An FBO of width × height with an RGBA8 colour and a DEPTH24 renderbuffer.
class RenderTarget {
 public:
  [[nodiscard]] static Result<RenderTarget> create(int width, int height);
  RenderTarget() noexcept = default;

  /// Binds the FBO for drawing and reading and sets the viewport to all of it.
  void bind() noexcept;
  [[nodiscard]] int width() const noexcept { return width_; }
  [[nodiscard]] int height() const noexcept { return height_; }
  [[nodiscard]] std::uint32_t framebuffer() const noexcept { return fbo_.get(); }
  /// Copies (and scales, linear filter) the colour into framebuffer `dst_fbo` (0: the window)
  /// covering dst_width × dst_height: how a frame rendered at a reduced resolution is presented.
  void blit_to(std::uint32_t dst_fbo, int dst_width, int dst_height) const noexcept;

 private:
  GlName fbo_, colour_, depth_;
  int width_ = 0, height_ = 0;
};

}  // namespace tactus::render
