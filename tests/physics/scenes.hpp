// Scenes of the physics tests, as a user writes them (JSON through parse_scene).
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "tactus/core/scene.hpp"

namespace tactus::test {

/// A 1 m × 1 m floor plate whose top is at y = 0 (touchable: a static collider), then `objects`
/// (JSON object texts joined by commas).
inline std::string floor_and(const std::string& objects, const std::string& gravity = "[0, -9.81, 0]") {
  return R"({"haptics": {"proxy_radius": 0.002}, "gravity": )" + gravity +
         R"(, "objects": [
    {"name": "floor", "mesh": {"builtin": "plate", "size": [1, 1], "thickness": 0.02},
     "transform": {"translate": [0, -0.01, 0]}, "haptic": {"stiffness": 800}})" +
         (objects.empty() ? std::string() : ", " + objects) + "]}";
}

/// A `size` m cube body named `name` at (x, y, z), mass and friction as given.
inline std::string cube(const std::string& name, double size, double x, double y, double z, double mass_kg,
                        double friction = 0.5, const std::string& haptic = R"({"stiffness": 800})") {
  const std::string s = std::to_string(size);
  return R"({"name": ")" + name + R"(", "mesh": {"builtin": "box", "size": [)" + s + ", " + s + ", " + s +
         R"(]}, "transform": {"translate": [)" + std::to_string(x) + ", " + std::to_string(y) + ", " +
         std::to_string(z) + R"(]}, "dynamics": {"mass_kg": )" + std::to_string(mass_kg) + R"(, "friction": )" +
         std::to_string(friction) + R"(, "shape": "box"}, "haptic": )" + haptic + "}";
}

inline Scene scene_or_die(const std::string& json) {
  auto s = parse_scene(json, ".");
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return s.ok() ? std::move(s).value() : Scene{};
}

}  // namespace tactus::test
