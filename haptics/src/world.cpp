// HapticWorld's setup (the scene's touchable objects checked and turned into world-frame meshes
// and collision hierarchies) and its accessors. The real-time tick is in world_tick.cpp.
#include "tactus/haptics/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "world_impl.hpp"

namespace tactus::haptics {
namespace {

std::string fmt_vec(const Vec3& v) {
  std::ostringstream os;
  os << "(" << v.x << ", " << v.y << ", " << v.z << ")";
  return os.str();
}

/// Rejects non-finite or negative parameters; a dynamic friction above the static one is
/// lowered to it, with a warning.
Status check_material(const std::string& where, HapticMaterial& mat, std::vector<std::string>& warnings) {
  auto bad = [&](const char* key, double value, const char* need) {
    std::ostringstream os;
    os << where << ": haptic." << key << " = " << value << " " << need;
    return Status{Error{os.str(), ErrorCode::invalid_argument}};
  };
  if (!std::isfinite(mat.stiffness_n_per_m) || mat.stiffness_n_per_m < 0)
    return bad("stiffness", mat.stiffness_n_per_m, "must be finite and >= 0");
  if (!std::isfinite(mat.damping_n_s_per_m)) return bad("damping", mat.damping_n_s_per_m, "must be finite");
  if (!std::isfinite(mat.static_friction) || mat.static_friction < 0)
    return bad("static_friction", mat.static_friction, "must be finite and >= 0");
  if (!std::isfinite(mat.dynamic_friction) || mat.dynamic_friction < 0)
    return bad("dynamic_friction", mat.dynamic_friction, "must be finite and >= 0");
  if (mat.dynamic_friction > mat.static_friction) {
    warnings.push_back(where + ": dynamic_friction exceeds static_friction; using static_friction for both");
    mat.dynamic_friction = mat.static_friction;
  }
  return Ok{};
}

Status check_indices(const std::string& where, const Mesh& mesh, std::vector<std::string>& warnings) {
  if (mesh.indices.size() % 3 != 0)
    return Status{Error{where + ": mesh index count is not a multiple of 3", ErrorCode::invalid_argument}};
  for (std::size_t k = 0; k < mesh.indices.size(); ++k) {
    if (mesh.indices[k] >= mesh.positions.size()) {
      return Status{Error{where + ": mesh index " + std::to_string(k) + " refers to vertex " +
                              std::to_string(mesh.indices[k]) + " of " + std::to_string(mesh.positions.size()),
                          ErrorCode::invalid_argument}};
    }
  }
  if (mesh.triangle_count() == 0) {
    warnings.push_back(where + ": has a haptic block but no triangles; nothing to touch");
  }
  return Ok{};
}

/// The sampled-wall stability check of the options' policy: a warning for a material that is not
/// passive at the device and rate, its stiffness clamped when the policy says so.
void apply_stability_policy(const std::string& where, const WorldOptions& opts, HapticMaterial& mat,
                            std::vector<std::string>& warnings) {
  if (opts.stability == StabilityPolicy::off) return;
  const StabilityCheck c = check_stability(mat, opts.device, opts.rate_hz);
  if (c.passive) return;
  std::string line = where + ": " + describe(c, mat, opts.device, opts.rate_hz);
  if (opts.stability == StabilityPolicy::clamp) {
    mat = clamp_to_stable(mat, opts.device, opts.rate_hz);
    std::ostringstream os;
    os << "; stiffness clamped to " << mat.stiffness_n_per_m << " N/m";
    line += os.str();
  }
  warnings.push_back(line);
}

/// The object's mesh in world coordinates: vertices transformed (all finite), normals from the
/// mesh transformed or else area-weighted from the faces, origin at the centre of the bounds
/// when `rebase_origin`.
Status world_mesh(const std::string& where, const SceneObject& so, bool rebase_origin, ObjectMesh& out) {
  const Mesh& mesh = so.mesh;
  out.positions.reserve(mesh.positions.size());
  Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::infinity()};
  Vec3 hi = -lo;
  for (const Vec3& p : mesh.positions) {
    const Vec3 wp = so.transform.apply_point(p);
    if (!is_finite(wp))
      return Status{Error{where + ": mesh vertex " + fmt_vec(p) + " is not finite after the transform",
                          ErrorCode::invalid_argument}};
    out.positions.push_back(wp);
    lo = {std::min(lo.x, wp.x), std::min(lo.y, wp.y), std::min(lo.z, wp.z)};
    hi = {std::max(hi.x, wp.x), std::max(hi.y, wp.y), std::max(hi.z, wp.z)};
  }
  out.indices = mesh.indices;
  if (mesh.normals.size() == mesh.positions.size()) {
    out.normals.reserve(mesh.normals.size());
    for (const Vec3& n : mesh.normals) out.normals.push_back(normalized(so.transform.apply_normal(n)));
  } else {
    Mesh tmp;
    tmp.positions = out.positions;
    tmp.indices = out.indices;
    compute_vertex_normals(tmp);
    out.normals = std::move(tmp.normals);
  }
  out.origin = (rebase_origin && !out.positions.empty()) ? (lo + hi) * 0.5 : Vec3{};
  return Ok{};
}

template <class T>
TriangleBvh<T> build_hierarchy(const ObjectMesh& mesh) {
  std::vector<Vec3> local;
  local.reserve(mesh.positions.size());
  for (const Vec3& p : mesh.positions) local.push_back(p - mesh.origin);
  return TriangleBvh<T>::build(local, mesh.indices);
}

template <class T>
Status add_objects(const Scene& scene, HapticWorld::Impl& w, std::vector<CollisionObject<T>>& out) {
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& so = scene.objects[i];
    if (!so.haptic) continue;
    const std::string where = "objects[" + std::to_string(i) + "] '" + so.name + "'";
    HapticMaterial mat = *so.haptic;
    if (Status st = check_material(where, mat, w.warnings); !st.ok()) return st;
    if (Status st = check_indices(where, so.mesh, w.warnings); !st.ok()) return st;
    apply_stability_policy(where, w.opts, mat, w.warnings);
    ObjectMesh mesh;
    if (Status st = world_mesh(where, so, w.opts.rebase_origin, mesh); !st.ok()) return st;
    CollisionObject<T> o;
    o.bvh = build_hierarchy<T>(mesh);
    if (o.bvh.stats().dropped_degenerate > 0) {
      w.warnings.push_back(where + ": " + std::to_string(o.bvh.stats().dropped_degenerate) +
                           " zero-area triangle(s) left out of the haptic mesh");
    }
    w.skin_m = std::max(w.skin_m, 2.0 * static_cast<double>(o.bvh.tolerance()));
    ObjectInfo oi;
    oi.name = so.name;
    oi.material = mat;
    oi.bvh = o.bvh.stats();
    w.info.push_back(std::move(oi));
    w.meshes.push_back(std::move(mesh));
    out.push_back(std::move(o));
  }
  return Ok{};
}

/// The scene's moving objects, with the frames of the touchable ones (the others' frames stay the
/// identity at their origin); poses at t = 0.
Status add_moving(const Scene& scene, HapticWorld::Impl& w) {
  int touchable = 0;
  std::size_t moving = 0;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& so = scene.objects[i];
    const std::string where = "objects[" + std::to_string(i) + "] '" + so.name + "'";
    const int object = so.haptic ? touchable++ : -1;
    const bool body = so.dynamics && so.dynamics->mass_kg > 0.0;
    if (body && !w.opts.rigid_bodies) {
      return Status{Error{where + ": dynamics (a rigid body) needs the physics world, which this haptic world does "
                                  "not have (docs/physics.md)",
                          ErrorCode::unimplemented}};
    }
    if (!so.motion && !body) continue;
    if (++moving > kMaxMovingObjects) {
      return Status{Error{where + ": more than " + std::to_string(kMaxMovingObjects) + " moving objects",
                          ErrorCode::out_of_range}};
    }
    MovingObject m;
    m.scene_index = static_cast<std::uint32_t>(i);
    m.object = object;
    m.base = so.base_pose();
    if (so.motion) {
      m.motion = *so.motion;
    } else {
      m.held = true;  // a rigid body: where the physics world puts it, at its transform until then
      m.held_pose = m.base;
    }
    if (object >= 0) m.origin_from_base = w.meshes[static_cast<std::size_t>(object)].origin - m.base.translation_m;
    w.moving.push_back(std::move(m));
  }
  if (w.moving.empty()) return Ok{};
  w.frames.resize(w.meshes.size());
  w.object_moves.assign(w.meshes.size(), 0);
  for (std::size_t k = 0; k < w.meshes.size(); ++k) w.frames[k].centre = w.meshes[k].origin;
  for (const MovingObject& m : w.moving) {
    if (m.object >= 0) w.object_moves[static_cast<std::size_t>(m.object)] = 1;
  }
  w.place_moving(0.0);
  w.frames_prev = w.frames;
  return Ok{};
}

Status check_options(const WorldOptions& opts, double radius_m) {
  if (!std::isfinite(radius_m) || radius_m < 0.0) {
    std::ostringstream os;
    os << "haptics.proxy_radius = " << radius_m << " must be finite and >= 0";
    return Status{Error{os.str(), ErrorCode::invalid_argument}};
  }
  if (opts.max_iterations < 1 || opts.max_iterations > 32) {
    return Status{Error{"haptic world: max_iterations = " + std::to_string(opts.max_iterations) + " must be in 1..32",
                        ErrorCode::invalid_argument}};
  }
  if (!std::isfinite(opts.query_cache_margin_m) || opts.query_cache_margin_m < 0.0) {
    return Status{Error{"haptic world: query_cache_margin_m must be finite and >= 0", ErrorCode::invalid_argument}};
  }
  constexpr std::size_t kHistory = PassivityObserver::kHistory;
  if (opts.passivity_delay_ticks < 0 || opts.passivity_delay_ticks > static_cast<int>(kHistory) - 2) {
    return Status{Error{"haptic world: passivity_delay_ticks = " + std::to_string(opts.passivity_delay_ticks) +
                            " must be in 0.." + std::to_string(kHistory - 2),
                        ErrorCode::invalid_argument}};
  }
  if (!(opts.rate_hz > 0.0) || !std::isfinite(opts.rate_hz)) {
    return Status{Error{"haptic world: rate_hz must be a positive number", ErrorCode::invalid_argument}};
  }
  return Ok{};
}

}  // namespace

HapticWorld::HapticWorld() : impl_(std::make_unique<Impl>()) {}
HapticWorld::~HapticWorld() = default;
HapticWorld::HapticWorld(HapticWorld&&) noexcept = default;
HapticWorld& HapticWorld::operator=(HapticWorld&&) noexcept = default;

Result<HapticWorld> HapticWorld::build(const Scene& scene, const WorldOptions& opts) {
  HapticWorld world;
  Impl& w = *world.impl_;
  w.opts = opts;
  const double r = opts.proxy_radius_m.value_or(scene.haptics.proxy_radius_m);
  if (Status st = check_options(opts, r); !st.ok()) return st.error();
  w.radius_m = r;
  const Status st = opts.use_float ? add_objects(scene, w, w.objects_f) : add_objects(scene, w, w.objects_d);
  if (!st.ok()) return st.error();
  if (Status mv = add_moving(scene, w); !mv.ok()) return mv.error();
  return world;
}

double HapticWorld::proxy_radius_m() const noexcept { return impl_->radius_m; }
std::size_t HapticWorld::object_count() const noexcept { return impl_->info.size(); }
const std::vector<ObjectInfo>& HapticWorld::objects() const noexcept { return impl_->info; }
const std::vector<std::string>& HapticWorld::warnings() const noexcept { return impl_->warnings; }
Vec3 HapticWorld::proxy_m() const noexcept { return impl_->proxy; }
double HapticWorld::passivity_energy_j() const noexcept { return impl_->passivity.energy_j(); }
std::uint64_t HapticWorld::bad_input_count() const noexcept { return impl_->bad_input; }
std::size_t HapticWorld::moving_object_count() const noexcept { return impl_->moving.size(); }

QueryStats HapticWorld::query_stats() const noexcept {
  QueryStats q;
  auto add = [&q](const auto& objs) {
    for (const auto& o : objs) {
      q.cache_fills += o.cache.fills;
      q.cache_overflows += o.cache.overflows;
      q.cache_served += o.cache.served;
      q.full_walks += o.cache.walks;
    }
  };
  add(impl_->objects_f);
  add(impl_->objects_d);
  return q;
}

}  // namespace tactus::haptics
