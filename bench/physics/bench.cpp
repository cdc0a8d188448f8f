// The engine of `tactus bench physics` (tactus/bench/physics.hpp).
#include "tactus/bench/physics.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "tactus/core/mesh.hpp"
#include "tactus/core/scene.hpp"
#include "tactus/haptics/torus_path.hpp"
#include "tactus/haptics/world.hpp"
#include "tactus/physics/physics_world.hpp"
#include "tactus/runtime/body_coupling.hpp"

namespace tactus::physics {

double Times::q(double p) const {
  if (us.empty()) return 0.0;
  std::vector<double> s = us;
  std::sort(s.begin(), s.end());
  return s[static_cast<std::size_t>(std::ceil(p * static_cast<double>(s.size()))) - 1];
}

namespace {

double us_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

/// A 2 cm box body at (x, y, z): mass 0.1 kg, friction 0.5, touchable.
SceneObject box_body(const std::string& name, const Vec3& at) {
  SceneObject o;
  o.name = name;
  o.mesh = make_box(0.02, 0.02, 0.02);
  o.transform.translate_m = at;
  o.haptic = HapticMaterial{};
  o.haptic->stiffness_n_per_m = 800.0;
  o.dynamics = Dynamics{0.1, 0.0, 0.5, BodyShape::box};
  return o;
}

/// A floor plate (top at y) of side `size` centred at (x, y, z), touchable: a static collider.
SceneObject floor_at(const Vec3& top_centre, double size) {
  SceneObject o;
  o.name = "floor";
  o.mesh = make_plate(size, size, 0.02);
  o.transform.translate_m = top_centre - Vec3{0.0, 0.01, 0.0};
  o.haptic = HapticMaterial{};
  return o;
}

/// `n` boxes in layers of a 10 × 10 grid, 3 cm apart, resting on a floor.
Scene boxes_on_a_floor(int n, const Vec3& origin) {
  Scene s;
  s.objects.push_back(floor_at(origin, 1.0));
  for (int i = 0; i < n; ++i) {
    const int layer = i / 100, row = (i % 100) / 10, col = i % 10;
    s.objects.push_back(box_body("box" + std::to_string(i),
                                 origin + Vec3{0.03 * (col - 4.5), 0.0101 + 0.0205 * layer, 0.03 * (row - 4.5)}));
  }
  return s;
}

}  // namespace

Result<StepRow> bench_step(int bodies, int steps, const std::atomic<bool>& stop) {
  PhysicsOptions po;
  po.max_bodies = 1000;  // stepped alone, never through a link
  auto w = PhysicsWorld::build(boxes_on_a_floor(bodies, {}), po);
  if (!w) return w.error();
  StepRow r{bodies, {}};
  for (int i = 0; i < 500; ++i) w->step(i * 1e-3);  // settle onto the floor
  r.step.us.reserve(static_cast<std::size_t>(steps));
  for (int i = 0; i < steps; ++i) {
    if ((i & 63) == 0 && stop.load(std::memory_order_relaxed)) return Error{"stopped", ErrorCode::cancelled};
    const auto t0 = std::chrono::steady_clock::now();
    w->step(0.5 + i * 1e-3);
    r.step.us.push_back(us_since(t0));
  }
  return r;
}

/// The torus path's ticks on the 134,754-triangle bench torus, with `bodies` rigid bodies on a
/// floor 2 m away (out of the path's reach).
Result<TickRow> bench_tick(int bodies, double duration_s, const std::atomic<bool>& stop) {
  Scene s = haptics::torus_bench_scene(607, 111);
  if (bodies > 0) {
    Scene b = boxes_on_a_floor(bodies, {2.0, -1.0, 0.0});
    for (auto& o : b.objects) s.objects.push_back(std::move(o));
  }
  haptics::WorldOptions wo;
  wo.rigid_bodies = bodies > 0;
  auto world = haptics::HapticWorld::build(s, wo);
  if (!world) return world.error();
  std::optional<PhysicsWorld> pw;
  auto link = std::make_unique<BodyLink>();
  std::optional<runtime::BodyCoupling> coupling;
  if (bodies > 0) {
    auto p = PhysicsWorld::build(s);
    if (!p) return p.error();
    pw.emplace(std::move(p).value());
    coupling.emplace(s, *pw, *link);
  }
  const haptics::TorusPath path;
  world->reset(path.position(0.0));
  const auto n = static_cast<int>(duration_s * 1000.0);
  TickRow r;
  r.bodies = bodies;
  r.triangles = world->objects()[0].bvh.triangles;
  r.tick.us.reserve(static_cast<std::size_t>(n));
  r.total.us.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    if ((i & 63) == 0 && stop.load(std::memory_order_relaxed)) return Error{"stopped", ErrorCode::cancelled};
    const double t = i * 1e-3;
    if (pw) pw->step_linked(*link, t);  // the physics thread's step: not timed
    const auto t0 = std::chrono::steady_clock::now();
    if (coupling && coupling->acquire()) coupling->place(*world);
    const haptics::TickOutput out = world->tick(path.position(t), path.velocity(t), 1e-3);
    if (coupling) {
      const double k =
          out.object >= 0 ? world->objects()[static_cast<std::size_t>(out.object)].material.stiffness_n_per_m : 0.0;
      coupling->push(out, out.force_n, path.velocity(t), k, world->proxy_radius_m(), 1e-3);
      coupling->publish();
    }
    const double tick_us = us_since(t0);
    world->prepare_next_tick();
    r.total.us.push_back(us_since(t0));
    r.tick.us.push_back(tick_us);
    r.contact_ticks += out.contacts > 0 ? 1 : 0;
  }
  return r;
}

}  // namespace tactus::physics
