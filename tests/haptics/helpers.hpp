// Scenes and small utilities shared by the haptics tests.
#pragma once

#include <string>
#include <utility>

#include "tactus/core/mesh.hpp"
#include "tactus/core/scene.hpp"
#include "tactus/haptics/world.hpp"

namespace tactus::haptics::test {

inline HapticMaterial material(double k, double mu_s = 0.0, double mu_d = 0.0, bool shading = false) {
  HapticMaterial m;
  m.stiffness_n_per_m = k;
  m.damping_n_s_per_m = 0.0;
  m.static_friction = mu_s;
  m.dynamic_friction = mu_d;
  m.force_shading = shading;
  return m;
}

inline SceneObject object(std::string name, Mesh mesh, const HapticMaterial& m, const Vec3& translate = {}) {
  SceneObject o;
  o.name = std::move(name);
  o.mesh = std::move(mesh);
  o.transform.translate_m = translate;
  o.haptic = m;
  return o;
}

inline Scene scene_with(SceneObject o, double radius_m) {
  Scene s;
  s.haptics.proxy_radius_m = radius_m;
  s.objects.push_back(std::move(o));
  return s;
}

inline HapticWorld world_or_die(const Scene& s, const WorldOptions& o = {}) {
  auto r = HapticWorld::build(s, o);
  if (!r.ok()) throw std::runtime_error(r.error().message);
  return std::move(r).value();
}

}  // namespace tactus::haptics::test
