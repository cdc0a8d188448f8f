// What the X server shows and what a user does, for the window tests: reads a window's pixels as the
// server holds them, counts top-level windows, and sends input events and the window manager's close
// request to a GLFW window. Kept apart from the tests so Xlib's macros (Status, None, Bool) stay here.
#pragma once

#include <string>

#include "tactus/render/image.hpp"

namespace tactus::render::test::x11 {

/// The pixels of the GLFW window `glfw_window` (a GLFWwindow*) as the X server shows them (XGetImage),
/// row 0 at the top, alpha 255. Empty on failure.
[[nodiscard]] Image window_pixels(void* glfw_window);
/// Children of the root window of DISPLAY (every top-level window, mapped or not); −1 on failure.
[[nodiscard]] int top_level_windows();
/// Sends a KeyPress and a KeyRelease of the key with X keysym `keysym` to the window.
[[nodiscard]] bool send_key(void* glfw_window, unsigned long keysym);
/// Sends a press (or release) of X pointer button `button` (1 left, 3 right, 4/5 wheel) at (x, y).
[[nodiscard]] bool send_button(void* glfw_window, unsigned int button, bool press, int x, int y);
/// Sends a pointer motion to (x, y) with `buttons_held` (X button masks, e.g. Button1Mask).
[[nodiscard]] bool send_motion(void* glfw_window, int x, int y, unsigned int buttons_held);
/// Sends what a window manager sends when the user clicks the close button (WM_DELETE_WINDOW).
[[nodiscard]] bool send_close_request(void* glfw_window);
/// X button mask of button 1 (left).
[[nodiscard]] unsigned int button1_mask();

}  // namespace tactus::render::test::x11
