// GLFW window with a GL 3.3 core context and an orbit camera.
#include <epoxy/gl.h>
// GLFW after epoxy: epoxy provides the GL declarations.
#include <GLFW/glfw3.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <numbers>

#include "tactus/render/context.hpp"

namespace tactus::render {

namespace {

// glfwInit/glfwTerminate are process-wide: count the windows that need them.
std::mutex g_glfw_mutex;
int g_glfw_users = 0;

bool glfw_acquire() {
  std::lock_guard lock(g_glfw_mutex);
  if (g_glfw_users == 0 && glfwInit() != GLFW_TRUE) return false;
  ++g_glfw_users;
  return true;
}

void glfw_release() {
  std::lock_guard lock(g_glfw_mutex);
  if (g_glfw_users > 0 && --g_glfw_users == 0) glfwTerminate();
}

}  // namespace

struct Window::Impl {
  GLFWwindow* window = nullptr;
  double drag_dx = 0.0, drag_dy = 0.0, pan_dx = 0.0, pan_dy = 0.0, wheel = 0.0;
  double last_x = 0.0, last_y = 0.0;
  bool have_last = false;
  std::optional<Shading> shading;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    if (window != nullptr) {
      glfwDestroyWindow(window);
      glfw_release();
    }
  }
};

namespace {

Window::Impl* impl_of(GLFWwindow* w) { return static_cast<Window::Impl*>(glfwGetWindowUserPointer(w)); }

void on_cursor(GLFWwindow* w, double x, double y) {
  auto* s = impl_of(w);
  if (s == nullptr) return;
  if (s->have_last) {
    const double dx = x - s->last_x, dy = y - s->last_y;
    if (glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_LEFT) == GLFW_PRESS) {
      s->drag_dx += dx;
      s->drag_dy += dy;
    }
    if (glfwGetMouseButton(w, GLFW_MOUSE_BUTTON_RIGHT) == GLFW_PRESS) {
      s->pan_dx += dx;
      s->pan_dy += dy;
    }
  }
  s->last_x = x;
  s->last_y = y;
  s->have_last = true;
}

void on_scroll(GLFWwindow* w, double /*x*/, double y) {
  if (auto* s = impl_of(w)) s->wheel += y;
}

void on_key(GLFWwindow* w, int key, int /*scancode*/, int action, int /*mods*/) {
  auto* s = impl_of(w);
  if (s == nullptr || action != GLFW_PRESS) return;
  switch (key) {
    case GLFW_KEY_ESCAPE: glfwSetWindowShouldClose(w, GLFW_TRUE); break;
    case GLFW_KEY_1: s->shading = Shading::wireframe; break;
    case GLFW_KEY_2: s->shading = Shading::flat; break;
    case GLFW_KEY_3: s->shading = Shading::gouraud; break;
    case GLFW_KEY_4: s->shading = Shading::phong; break;
    default: break;
  }
}

}  // namespace

bool Window::display_available() {
  const char* x = std::getenv("DISPLAY");
  const char* wl = std::getenv("WAYLAND_DISPLAY");
  if ((x == nullptr || *x == '\0') && (wl == nullptr || *wl == '\0')) return false;
  if (!glfw_acquire()) return false;
  glfw_release();
  return true;
}

Window::Window(std::unique_ptr<Impl> impl) noexcept : impl_(std::move(impl)) {}
Window::Window(Window&&) noexcept = default;
Window& Window::operator=(Window&&) noexcept = default;
Window::~Window() = default;

Result<Window> Window::create(int width, int height, const std::string& title, bool vsync) {
  if (width <= 0 || height <= 0) return Error{"window: size must be positive"};
  if (!glfw_acquire()) {
    const char* desc = nullptr;
    glfwGetError(&desc);
    return Error{std::string("window: cannot initialise GLFW (") + (desc != nullptr ? desc : "no display") + ")"};
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_DOUBLEBUFFER, GLFW_TRUE);
  glfwWindowHint(GLFW_DEPTH_BITS, 24);
  GLFWwindow* w = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (w == nullptr) {
    const char* desc = nullptr;
    glfwGetError(&desc);
    glfw_release();
    return Error{std::string("window: cannot create an OpenGL 3.3 core window (") +
                 (desc != nullptr ? desc : "unknown reason") + ")"};
  }
  auto impl = std::make_unique<Impl>();
  impl->window = w;
  glfwSetWindowUserPointer(w, impl.get());
  glfwSetCursorPosCallback(w, on_cursor);
  glfwSetScrollCallback(w, on_scroll);
  glfwSetKeyCallback(w, on_key);
  glfwMakeContextCurrent(w);
  glfwSwapInterval(vsync ? 1 : 0);
  return Window(std::move(impl));
}

bool Window::should_close() const noexcept { return glfwWindowShouldClose(impl_->window) == GLFW_TRUE; }
void Window::request_close() noexcept { glfwSetWindowShouldClose(impl_->window, GLFW_TRUE); }
void Window::poll_events() { glfwPollEvents(); }
void Window::swap_buffers() noexcept { glfwSwapBuffers(impl_->window); }

int Window::width() const noexcept {
  int w = 0, h = 0;
  glfwGetFramebufferSize(impl_->window, &w, &h);
  return w;
}
int Window::height() const noexcept {
  int w = 0, h = 0;
  glfwGetFramebufferSize(impl_->window, &w, &h);
  return h;
}

void Window::bind() noexcept {
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glViewport(0, 0, width(), height());
}

std::optional<Shading> Window::shading_override() const noexcept { return impl_->shading; }

void Window::update_camera(Camera& cam, double dt_s) {
  auto& s = *impl_;
  GLFWwindow* w = s.window;
  const double key_rate = 1.5;  // radians per second
  double yaw = -s.drag_dx * 0.005, pitch = -s.drag_dy * 0.005;
  auto held = [w](int k) { return glfwGetKey(w, k) == GLFW_PRESS; };
  if (held(GLFW_KEY_LEFT) || held(GLFW_KEY_A)) yaw += key_rate * dt_s;
  if (held(GLFW_KEY_RIGHT) || held(GLFW_KEY_D)) yaw -= key_rate * dt_s;
  if (held(GLFW_KEY_UP) || held(GLFW_KEY_W)) pitch += key_rate * dt_s;
  if (held(GLFW_KEY_DOWN) || held(GLFW_KEY_S)) pitch -= key_rate * dt_s;
  double zoom = std::pow(0.9, s.wheel);
  if (held(GLFW_KEY_Q)) zoom *= std::exp(-1.0 * dt_s);
  if (held(GLFW_KEY_E)) zoom *= std::exp(1.0 * dt_s);

  const Vec3 up = normalized(cam.up);
  Vec3 offset = cam.position - cam.target;
  double r = norm(offset);
  if (r <= 0.0) r = 1.0;
  // Spherical coordinates about `up`.
  Vec3 fwd = normalized(-offset);
  Vec3 right = normalized(cross(fwd, up));
  const Vec3 fwd_h = normalized(cross(up, right));
  double elev = std::asin(std::clamp(dot(normalized(offset), up), -1.0, 1.0));
  double azim = 0.0;
  elev = std::clamp(elev + pitch, -1.5, 1.5);
  azim += yaw;
  // Rebuild the offset from the horizontal frame (−fwd_h, right) rotated by azim.
  const Vec3 back_h = -fwd_h;
  const Vec3 h = back_h * std::cos(azim) + right * std::sin(azim);
  r = std::clamp(r * zoom, cam.near_m * 2.0, cam.far_m * 0.9);
  offset = (h * std::cos(elev) + up * std::sin(elev)) * r;
  // Pan: move the target in the view plane, proportional to distance.
  const Vec3 new_right = normalized(cross(normalized(-offset), up));
  const Vec3 new_up = normalized(cross(new_right, normalized(-offset)));
  const double pan_scale = r * 0.0015;
  cam.target += new_right * (-s.pan_dx * pan_scale) + new_up * (s.pan_dy * pan_scale);
  cam.position = cam.target + offset;
  s.drag_dx = s.drag_dy = s.pan_dx = s.pan_dy = s.wheel = 0.0;
}

}  // namespace tactus::render
