#include "tactus/haptics/torus_path.hpp"

#include <cmath>
#include <numbers>

namespace tactus::haptics {

double TorusPath::depth(double t) noexcept {
  const double d_start = 0.005 - 0.02;  // d(0.5)
  if (t < 0.5) return -0.1 + (d_start + 0.1) * (t / 0.5);
  return 0.005 - 0.02 * std::cos(2.0 * std::numbers::pi * 0.3 * (t - 0.5));
}

namespace {
double depth_rate(double t) noexcept {
  if (t < 0.5) return (0.005 - 0.02 + 0.1) / 0.5;
  const double w = 2.0 * std::numbers::pi * 0.3;
  return 0.02 * w * std::sin(w * (t - 0.5));
}
}  // namespace

Vec3 TorusPath::position(double t) const noexcept {
  const double th = 0.5 * t, s = 1.3 * t;
  const Vec3 u{-std::sin(th), std::cos(th), 0.0};
  const Vec3 z{0.0, 0.0, 1.0};
  const Vec3 c = u * ring_radius_m;
  return c + (u * std::cos(s) + z * std::sin(s)) * (tube_radius_m - depth(t));
}

Vec3 TorusPath::velocity(double t) const noexcept {
  const double th = 0.5 * t, s = 1.3 * t;
  const Vec3 u{-std::sin(th), std::cos(th), 0.0};
  const Vec3 du{-std::cos(th) * 0.5, -std::sin(th) * 0.5, 0.0};
  const Vec3 z{0.0, 0.0, 1.0};
  const double rho = tube_radius_m - depth(t);
  const Vec3 dir = u * std::cos(s) + z * std::sin(s);
  const Vec3 ddir = du * std::cos(s) - u * (1.3 * std::sin(s)) + z * (1.3 * std::cos(s));
  return du * ring_radius_m + ddir * rho - dir * depth_rate(t);
}

Scene torus_bench_scene(int ring_segments, int tube_segments) {
  Scene scene;
  scene.haptics.proxy_radius_m = 0.01;
  SceneObject o;
  o.name = "torus";
  BuiltinShape shape;
  shape.kind = "torus";
  shape.ring_radius_m = 0.5;
  shape.tube_radius_m = 0.15;
  shape.ring_segments = ring_segments;
  shape.tube_segments = tube_segments;
  o.mesh_source.builtin = shape;
  o.mesh = make_torus(0.5, 0.15, ring_segments, tube_segments);
  HapticMaterial m;
  m.stiffness_n_per_m = 100.0;
  m.damping_n_s_per_m = 0.0;
  m.static_friction = 0.2;
  m.dynamic_friction = 0.1;
  m.force_shading = false;
  o.haptic = m;
  scene.objects.push_back(std::move(o));
  return scene;
}

}  // namespace tactus::haptics
