#include "x11_helpers.hpp"

#include <GLFW/glfw3.h>
#define GLFW_EXPOSE_NATIVE_X11
#include <GLFW/glfw3native.h>
#include <X11/Xlib.h>
#include <X11/Xutil.h>
#include <X11/keysym.h>

#include <memory>

namespace tactus::render::test::x11 {

namespace {

struct DisplayCloser {
  void operator()(Display* d) const noexcept {
    if (d != nullptr) XCloseDisplay(d);
  }
};
using DisplayPtr = std::unique_ptr<Display, DisplayCloser>;

DisplayPtr open() { return DisplayPtr(XOpenDisplay(nullptr)); }

::Window xid(void* glfw_window) { return glfwGetX11Window(static_cast<GLFWwindow*>(glfw_window)); }

bool send(Display* d, ::Window w, long mask, XEvent& ev) {
  const int ok = XSendEvent(d, w, False, mask, &ev);
  XSync(d, False);
  return ok != 0;
}

}  // namespace

Image window_pixels(void* glfw_window) {
  Image img;
  auto d = open();
  if (!d) return img;
  const ::Window w = xid(glfw_window);
  XWindowAttributes attr{};
  if (XGetWindowAttributes(d.get(), w, &attr) == 0) return img;
  XImage* xi = XGetImage(d.get(), w, 0, 0, static_cast<unsigned>(attr.width), static_cast<unsigned>(attr.height),
                         AllPlanes, ZPixmap);
  if (xi == nullptr) return img;
  img.width = attr.width;
  img.height = attr.height;
  img.rgba.resize(static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) * 4);
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      const unsigned long p = XGetPixel(xi, x, y);
      std::uint8_t* o = img.at(x, y);
      o[0] = static_cast<std::uint8_t>((p & xi->red_mask) >> __builtin_ctzl(xi->red_mask));
      o[1] = static_cast<std::uint8_t>((p & xi->green_mask) >> __builtin_ctzl(xi->green_mask));
      o[2] = static_cast<std::uint8_t>((p & xi->blue_mask) >> __builtin_ctzl(xi->blue_mask));
      o[3] = 255;
    }
  }
  XDestroyImage(xi);
  return img;
}

int top_level_windows() {
  auto d = open();
  if (!d) return -1;
  ::Window root_return = 0, parent = 0;
  ::Window* children = nullptr;
  unsigned int n = 0;
  if (XQueryTree(d.get(), DefaultRootWindow(d.get()), &root_return, &parent, &children, &n) == 0) return -1;
  if (children != nullptr) XFree(children);
  return static_cast<int>(n);
}

bool send_key(void* glfw_window, unsigned long keysym) {
  auto d = open();
  if (!d) return false;
  const ::Window w = xid(glfw_window);
  XEvent ev{};
  ev.xkey.type = KeyPress;
  ev.xkey.display = d.get();
  ev.xkey.window = w;
  ev.xkey.root = DefaultRootWindow(d.get());
  ev.xkey.subwindow = None;
  ev.xkey.time = CurrentTime;
  ev.xkey.same_screen = True;
  ev.xkey.keycode = XKeysymToKeycode(d.get(), static_cast<KeySym>(keysym));
  if (ev.xkey.keycode == 0) return false;
  if (!send(d.get(), w, KeyPressMask, ev)) return false;
  ev.xkey.type = KeyRelease;
  return send(d.get(), w, KeyReleaseMask, ev);
}

bool send_button(void* glfw_window, unsigned int button, bool press, int x, int y) {
  auto d = open();
  if (!d) return false;
  const ::Window w = xid(glfw_window);
  XEvent ev{};
  ev.xbutton.type = press ? ButtonPress : ButtonRelease;
  ev.xbutton.display = d.get();
  ev.xbutton.window = w;
  ev.xbutton.root = DefaultRootWindow(d.get());
  ev.xbutton.time = CurrentTime;
  ev.xbutton.x = x;
  ev.xbutton.y = y;
  ev.xbutton.button = button;
  ev.xbutton.same_screen = True;
  return send(d.get(), w, press ? ButtonPressMask : ButtonReleaseMask, ev);
}

bool send_motion(void* glfw_window, int x, int y, unsigned int buttons_held) {
  auto d = open();
  if (!d) return false;
  const ::Window w = xid(glfw_window);
  XEvent ev{};
  ev.xmotion.type = MotionNotify;
  ev.xmotion.display = d.get();
  ev.xmotion.window = w;
  ev.xmotion.root = DefaultRootWindow(d.get());
  ev.xmotion.time = CurrentTime;
  ev.xmotion.x = x;
  ev.xmotion.y = y;
  ev.xmotion.state = buttons_held;
  ev.xmotion.same_screen = True;
  return send(d.get(), w, PointerMotionMask, ev);
}

bool send_close_request(void* glfw_window) {
  auto d = open();
  if (!d) return false;
  const ::Window w = xid(glfw_window);
  XEvent ev{};
  ev.xclient.type = ClientMessage;
  ev.xclient.window = w;
  ev.xclient.message_type = XInternAtom(d.get(), "WM_PROTOCOLS", False);
  ev.xclient.format = 32;
  ev.xclient.data.l[0] = static_cast<long>(XInternAtom(d.get(), "WM_DELETE_WINDOW", False));
  ev.xclient.data.l[1] = CurrentTime;
  return send(d.get(), w, NoEventMask, ev);
}

unsigned int button1_mask() { return Button1Mask; }

}  // namespace tactus::render::test::x11
