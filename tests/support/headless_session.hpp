// Options for a short headless session in tests: a small frame, and no memory locking (the test
// executables share the machine with each other).
#pragma once

#include "tactus/runtime/session.hpp"

namespace tactus::runtime::test_support {

inline SessionOptions headless_options(double duration_s, int width = 32, int height = 32) {
  SessionOptions o;
  o.duration_s = duration_s;
  o.display = DisplayMode::headless;
  o.width = width;
  o.height = height;
  o.realtime.lock_memory = false;
  return o;
}

}  // namespace tactus::runtime::test_support
