// PhysicsWorld on Bullet 3.24 (double precision): the scene's bodies, colliders and kinematic
// objects, the proxies' pushes as forces, and the poses back in the scene's object convention.
#include "tactus/physics/physics_world.hpp"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace tactus::physics {
namespace {

// Bullet's default collision margin (4 cm) is the size of a hand-held object: bodies here carry
// 0.5 mm (inside a box's faces; around a hull, which it grows by that much), colliders none.
constexpr double kMargin = 0.0005;

btVector3 bt(const Vec3& v) { return {v.x, v.y, v.z}; }
Vec3 from_bt(const btVector3& v) { return {v.x(), v.y(), v.z()}; }
btQuaternion bt(const Quat& q) { return {q.x, q.y, q.z, q.w}; }
Quat from_bt(const btQuaternion& q) { return {q.w(), q.x(), q.y(), q.z()}; }

Vec3 scaled(const Vec3& p, const Vec3& s) { return {p.x * s.x, p.y * s.y, p.z * s.z}; }

std::string where_of(std::size_t i, const SceneObject& so) {
  return "objects[" + std::to_string(i) + "] '" + so.name + "'";
}

/// The scaled mesh's bounds (object frame, before rotation and translation).
struct Bounds {
  Vec3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
          std::numeric_limits<double>::infinity()};
  Vec3 hi = -lo;
  [[nodiscard]] Vec3 centre() const { return (lo + hi) * 0.5; }
  [[nodiscard]] Vec3 half() const { return (hi - lo) * 0.5; }
};

Bounds bounds_of(const SceneObject& so) {
  Bounds b;
  for (const Vec3& p : so.mesh.positions) {
    const Vec3 q = scaled(p, so.transform.scale);
    b.lo = {std::min(b.lo.x, q.x), std::min(b.lo.y, q.y), std::min(b.lo.z, q.z)};
    b.hi = {std::max(b.hi.x, q.x), std::max(b.hi.y, q.y), std::max(b.hi.z, q.z)};
  }
  return b;
}

bool collides(const SceneObject& so) { return so.haptic.has_value() || so.dynamics.has_value(); }

}  // namespace

struct PhysicsWorld::Impl {
  struct Body {
    btRigidBody* rigid = nullptr;
    std::uint32_t scene_index = 0;
    Vec3 com_local;  // centre of mass in the scaled object frame
    double mass = 0.0;
    btVector3 inertia{0, 0, 0};  // local, at mass
    bool held = false;           // kinematic, following a grasp
  };
  struct Kinematic {
    btRigidBody* rigid = nullptr;
    Motion motion;
    RigidPose base;
  };

  PhysicsOptions opts;
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  std::vector<std::unique_ptr<btTriangleMesh>> meshes;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btDefaultMotionState>> states;
  std::vector<std::unique_ptr<btRigidBody>> rigid;
  std::vector<Body> bodies;
  std::vector<Kinematic> kinematic;
  std::vector<int> body_of_scene;
  std::vector<Vec3> applied_impulse;  // the link's totals already applied, per body
  std::vector<Vec3> applied_moment;
  std::uint64_t applied_seq = 0;
  BodyPushes contact{};  // the newest pushes taken (their contacts drive the damper)
  bool have_contact = false;
  PhysicsStats stats;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  // The world's destructor reaches into its bodies: they leave it first.
  ~Impl() {
    for (auto& r : rigid) world.removeRigidBody(r.get());
  }

  btRigidBody* add(std::unique_ptr<btCollisionShape> shape, double mass, const btTransform& at, double friction,
                   double restitution) {
    btVector3 inertia(0, 0, 0);
    if (mass > 0) shape->calculateLocalInertia(mass, inertia);
    states.push_back(std::make_unique<btDefaultMotionState>(at));
    btRigidBody::btRigidBodyConstructionInfo info(mass, states.back().get(), shape.get(), inertia);
    info.m_friction = friction;
    info.m_restitution = restitution;
    rigid.push_back(std::make_unique<btRigidBody>(info));
    shapes.push_back(std::move(shape));
    btRigidBody* r = rigid.back().get();
    world.addRigidBody(r);
    return r;
  }

  /// A triangle mesh shape of the object: in the world frame for a static collider, in the scaled
  /// object frame for a kinematic one.
  std::unique_ptr<btCollisionShape> triangle_shape(const SceneObject& so, bool world_frame) {
    auto tm = std::make_unique<btTriangleMesh>();
    const auto& pos = so.mesh.positions;
    const auto& idx = so.mesh.indices;
    auto at = [&](std::uint32_t k) {
      return bt(world_frame ? so.transform.apply_point(pos[k]) : scaled(pos[k], so.transform.scale));
    };
    for (std::size_t t = 0; t + 2 < idx.size(); t += 3) tm->addTriangle(at(idx[t]), at(idx[t + 1]), at(idx[t + 2]));
    auto shape = std::make_unique<btBvhTriangleMeshShape>(tm.get(), true);
    shape->setMargin(0.0);  // a body rests on the surface itself: its own margin is inside it
    meshes.push_back(std::move(tm));
    return shape;
  }

  Status add_body(std::size_t i, const SceneObject& so) {
    const Dynamics& d = *so.dynamics;
    const Bounds b = bounds_of(so);
    const Vec3 half = b.half();
    const Vec3 c = b.centre();
    std::unique_ptr<btCollisionShape> shape;
    switch (d.shape) {
      case BodyShape::box:
        shape = std::make_unique<btBoxShape>(btVector3(half.x, half.y, half.z));
        break;
      case BodyShape::sphere:
        shape = std::make_unique<btSphereShape>(std::max({half.x, half.y, half.z}));
        break;
      case BodyShape::convex_hull: {
        auto hull = std::make_unique<btConvexHullShape>();
        for (const Vec3& p : so.mesh.positions) hull->addPoint(bt(scaled(p, so.transform.scale) - c), false);
        hull->recalcLocalAabb();
        shape = std::move(hull);
        break;
      }
      case BodyShape::mesh:
        return Status{Error{where_of(i, so) + ": dynamics.shape mesh is a static collider: it takes no mass",
                            ErrorCode::invalid_argument}};
    }
    shape->setMargin(kMargin);
    const RigidPose base = so.base_pose();
    btTransform at(bt(base.rotation), bt(base.translation_m + rotate(base.rotation, c)));
    btRigidBody* r = add(std::move(shape), d.mass_kg, at, d.friction, d.restitution);
    r->setActivationState(DISABLE_DEACTIVATION);  // a pushed or held body never sleeps
    // A ball's contact is a point: without rolling resistance it rolls on for ever. A lever arm of
    // 2 % of its radius (rubber on wood) stops a ball let go on a table within a few centimetres.
    if (d.shape == BodyShape::sphere) r->setRollingFriction(0.02 * std::max({half.x, half.y, half.z}));
    // Continuous collision for a body falling or pushed faster than a third of its size a step.
    const double smallest = std::min({half.x, half.y, half.z});
    r->setCcdMotionThreshold(smallest * 0.5);
    r->setCcdSweptSphereRadius(smallest * 0.8);
    body_of_scene[i] = static_cast<int>(bodies.size());
    btVector3 inertia(0, 0, 0);
    r->getCollisionShape()->calculateLocalInertia(d.mass_kg, inertia);
    bodies.push_back({r, static_cast<std::uint32_t>(i), c, d.mass_kg, inertia, false});
    return Ok{};
  }

  Status build(const Scene& scene) {
    world.setGravity(bt(scene.gravity_m_per_s2));
    world.getSolverInfo().m_numIterations = opts.solver_iterations;
    body_of_scene.assign(scene.objects.size(), -1);
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
      const SceneObject& so = scene.objects[i];
      if (!collides(so)) continue;
      if (so.mesh.positions.empty() || so.mesh.indices.size() < 3) {
        if (so.dynamics && so.dynamics->mass_kg > 0.0) {
          return Status{
              Error{where_of(i, so) + ": a rigid body needs a mesh with triangles", ErrorCode::invalid_argument}};
        }
        continue;  // nothing to collide with
      }
      // Pairs of a collider with a body take the body's coefficients (Bullet multiplies the two).
      const double collider_friction = so.dynamics ? so.dynamics->friction : 1.0;
      const double collider_restitution = so.dynamics ? so.dynamics->restitution : 1.0;
      if (so.dynamics && so.dynamics->mass_kg > 0.0) {
        if (Status st = add_body(i, so); !st.ok()) return st;
      } else if (so.motion) {
        const RigidPose base = so.base_pose();
        btTransform at(bt(base.rotation), bt(base.translation_m));
        btRigidBody* r = add(triangle_shape(so, false), 0.0, at, collider_friction, collider_restitution);
        r->setCollisionFlags(r->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
        r->setActivationState(DISABLE_DEACTIVATION);
        kinematic.push_back({r, *so.motion, base});
      } else {
        add(triangle_shape(so, true), 0.0, btTransform::getIdentity(), collider_friction, collider_restitution);
      }
    }
    if (bodies.size() > opts.max_bodies) {
      return Status{
          Error{"scene: more than " + std::to_string(opts.max_bodies) + " rigid bodies", ErrorCode::out_of_range}};
    }
    applied_impulse.assign(bodies.size(), Vec3{});
    applied_moment.assign(bodies.size(), Vec3{});
    return Ok{};
  }

  /// A grasp takes the body: kinematic (Bullet moves it to its motion state's transform each step
  /// and derives its velocity), out of the pushes' and the speed clamp's reach.
  void hold(std::size_t k) {
    Body& b = bodies[k];
    btRigidBody* r = b.rigid;
    world.removeRigidBody(r);
    r->setCollisionFlags(r->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
    r->setMassProps(0.0, btVector3(0, 0, 0));
    r->setLinearVelocity(btVector3(0, 0, 0));
    r->setAngularVelocity(btVector3(0, 0, 0));
    r->getMotionState()->setWorldTransform(r->getCenterOfMassTransform());
    world.addRigidBody(r);
    r->setActivationState(DISABLE_DEACTIVATION);
    b.held = true;
  }

  /// The grasp lets go: dynamic again where the hand left it, moving as the hand moved.
  void release(std::size_t k, const Vec3& velocity) {
    Body& b = bodies[k];
    btRigidBody* r = b.rigid;
    world.removeRigidBody(r);
    r->setCollisionFlags(r->getCollisionFlags() & ~btCollisionObject::CF_KINEMATIC_OBJECT);
    r->setMassProps(b.mass, b.inertia);
    r->updateInertiaTensor();
    r->setLinearVelocity(is_finite(velocity) ? bt(velocity) : btVector3(0, 0, 0));
    r->setAngularVelocity(btVector3(0, 0, 0));
    world.addRigidBody(r);
    r->setActivationState(DISABLE_DEACTIVATION);
    b.held = false;
  }

  void place_held(std::size_t k, const RigidPose& pose) {
    const Body& b = bodies[k];
    const Quat q = normalized(pose.rotation);
    if (!is_finite(pose.translation_m) || !std::isfinite(q.w) || !std::isfinite(q.x) || !std::isfinite(q.y) ||
        !std::isfinite(q.z)) {
      return;
    }
    b.rigid->getMotionState()->setWorldTransform(btTransform(bt(q), bt(pose.translation_m + rotate(q, b.com_local))));
  }

  void apply(std::size_t k, Vec3 force, Vec3 torque) {
    if (bodies[k].held) return;  // the hand holds it: pushes do not move it
    if (!is_finite(force) || !is_finite(torque)) {
      ++stats.pushes_dropped;
      return;
    }
    const double f = norm(force);
    if (f > opts.max_push_n) {
      const double s = opts.max_push_n / f;
      force = force * s;
      torque = torque * s;
      ++stats.pushes_clamped;
    }
    btRigidBody* r = bodies[k].rigid;
    r->applyCentralForce(bt(force));
    r->applyTorque(bt(torque));
  }

  void damp_contacts();
  [[nodiscard]] Vec3 com(std::size_t k) const { return from_bt(bodies[k].rigid->getCenterOfMassPosition()); }

  void clamp_speeds() {
    for (const Body& b : bodies) {
      if (b.held) continue;
      btRigidBody* r = b.rigid;
      bool clamped = false;
      const btVector3 v = r->getLinearVelocity();
      const double vn = v.length();
      if (!std::isfinite(vn)) {
        r->setLinearVelocity(btVector3(0, 0, 0));
        clamped = true;
      } else if (vn > opts.max_speed_m_per_s) {
        r->setLinearVelocity(v * (opts.max_speed_m_per_s / vn));
        clamped = true;
      }
      const btVector3 w = r->getAngularVelocity();
      const double wn = w.length();
      if (!std::isfinite(wn)) {
        r->setAngularVelocity(btVector3(0, 0, 0));
        clamped = true;
      } else if (wn > opts.max_angular_speed_rad_per_s) {
        r->setAngularVelocity(w * (opts.max_angular_speed_rad_per_s / wn));
        clamped = true;
      }
      if (clamped) ++stats.speeds_clamped;
    }
  }
};

PhysicsWorld::PhysicsWorld() : impl_(std::make_unique<Impl>()) {}
PhysicsWorld::~PhysicsWorld() = default;
PhysicsWorld::PhysicsWorld(PhysicsWorld&&) noexcept = default;
PhysicsWorld& PhysicsWorld::operator=(PhysicsWorld&&) noexcept = default;

bool PhysicsWorld::needed(const Scene& scene) noexcept {
  return std::any_of(scene.objects.begin(), scene.objects.end(),
                     [](const SceneObject& so) { return so.dynamics && so.dynamics->mass_kg > 0.0; });
}

Result<PhysicsWorld> PhysicsWorld::build(const Scene& scene, const PhysicsOptions& opts) {
  if (!(opts.dt_s > 0.0) || !std::isfinite(opts.dt_s) || opts.solver_iterations < 1 ||
      !(opts.max_speed_m_per_s > 0.0) || !(opts.max_angular_speed_rad_per_s > 0.0) || !(opts.max_push_n > 0.0)) {
    return Error{"physics world: dt_s, solver_iterations and the speed and push limits must be positive",
                 ErrorCode::invalid_argument};
  }
  PhysicsWorld w;
  w.impl_->opts = opts;
  if (Status st = w.impl_->build(scene); !st.ok()) return st.error();
  return w;
}

std::size_t PhysicsWorld::body_count() const noexcept { return impl_->bodies.size(); }
std::uint32_t PhysicsWorld::body_object(std::size_t body) const noexcept { return impl_->bodies[body].scene_index; }
int PhysicsWorld::body_of(std::size_t scene_index) const noexcept {
  return scene_index < impl_->body_of_scene.size() ? impl_->body_of_scene[scene_index] : -1;
}
const PhysicsStats& PhysicsWorld::stats() const noexcept { return impl_->stats; }

void PhysicsWorld::push(std::size_t body, const Vec3& force_n, const Vec3& at_m) noexcept {
  if (body >= impl_->bodies.size()) return;
  if (!is_finite(at_m)) {
    ++impl_->stats.pushes_dropped;
    return;
  }
  impl_->apply(body, force_n, cross(at_m - impl_->com(body), force_n));
}

void PhysicsWorld::take_pushes(BodyLink& link) noexcept {
  Impl& w = *impl_;
  link.pushes.acquire();
  const BodyPushes& p = link.pushes.front();
  if (p.seq == w.applied_seq) return;
  w.applied_seq = p.seq;
  const std::size_t n = std::min<std::size_t>(p.count, w.bodies.size());
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3 dj = p.impulse_n_s[k] - w.applied_impulse[k];
    const Vec3 dm = p.moment_n_m_s[k] - w.applied_moment[k];
    w.applied_impulse[k] = p.impulse_n_s[k];
    w.applied_moment[k] = p.moment_n_m_s[k];
    if (dj.x == 0.0 && dj.y == 0.0 && dj.z == 0.0 && dm.x == 0.0 && dm.y == 0.0 && dm.z == 0.0) continue;
    // The moment about the origin, moved to the centre of mass: M_c = M_o − c × J.
    const Vec3 mc = dm - cross(w.com(k), dj);
    w.apply(k, dj / w.opts.dt_s, mc / w.opts.dt_s);
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (p.held[k] != 0 && !w.bodies[k].held) w.hold(k);
    if (p.held[k] == 0 && w.bodies[k].held) w.release(k, p.release_velocity_m_per_s[k]);
    if (w.bodies[k].held) w.place_held(k, p.held_pose[k]);
  }
  w.contact = p;
  w.have_contact = true;
}

void PhysicsWorld::Impl::damp_contacts() {
  if (!have_contact) return;
  const std::size_t n = std::min<std::size_t>(contact.count, bodies.size());
  for (std::size_t k = 0; k < n; ++k) {
    if (contact.contact_seq[k] == 0 || contact.contact_seq[k] != contact.seq || bodies[k].held) continue;
    const Vec3 nrm = contact.contact_normal[k];
    const Vec3 at = contact.contact_at_m[k];
    const double kk = contact.contact_stiffness_n_per_m[k];
    const double push = contact.contact_force_n[k];
    if (!is_finite(nrm) || !is_finite(at) || !is_finite(contact.device_velocity_m_per_s[k]) || !(kk >= 0.0) ||
        !(push >= 0.0) || !std::isfinite(kk) || !std::isfinite(push)) {
      continue;
    }
    btRigidBody* r = bodies[k].rigid;
    const Vec3 c = com(k);
    const Vec3 v_point = from_bt(r->getLinearVelocity()) + cross(from_bt(r->getAngularVelocity()), at - c);
    const double v_rel = dot(v_point - contact.device_velocity_m_per_s[k], nrm);
    const double m = bodies[k].mass;
    const double b = std::min(2.0 * opts.coupling_damping_ratio * std::sqrt(kk * m), 0.5 * m / opts.dt_s);
    const double f = std::clamp(-b * v_rel, -push, push);
    const Vec3 force = nrm * f;
    apply(k, force, cross(at - c, force));
  }
}

void PhysicsWorld::step(double t_s) {
  Impl& w = *impl_;
  w.damp_contacts();
  for (Impl::Kinematic& k : w.kinematic) {
    const RigidPose p = motion_pose(k.motion, k.base, t_s);
    k.rigid->getMotionState()->setWorldTransform(btTransform(bt(p.rotation), bt(p.translation_m)));
  }
  // maxSubSteps 0: exactly one step of dt_s (Bullet's fixed-step accumulator would sometimes
  // take none through rounding).
  w.world.stepSimulation(w.opts.dt_s, 0);
  w.clamp_speeds();
  ++w.stats.steps;
}

void PhysicsWorld::step_linked(BodyLink& link, double t_s) {
  take_pushes(link);
  step(t_s);
  ObjectPoses& out = link.poses.back();
  poses(out);
  out.seq = impl_->stats.steps;
  out.t_s = t_s;
  link.poses.publish();
}

RigidPose PhysicsWorld::pose(std::size_t body) const noexcept {
  const Impl::Body& b = impl_->bodies[body];
  const btTransform& t = b.rigid->getCenterOfMassTransform();
  const Quat q = normalized(from_bt(t.getRotation()));
  return {q, from_bt(t.getOrigin()) - rotate(q, b.com_local)};
}

void PhysicsWorld::poses(ObjectPoses& out) const noexcept {
  const std::size_t n = std::min(impl_->bodies.size(), kMaxMovingObjects);
  out.count = static_cast<std::uint32_t>(n);
  for (std::size_t k = 0; k < n; ++k) out.poses[k] = {impl_->bodies[k].scene_index, pose(k)};
}

Vec3 PhysicsWorld::centre_of_mass_m(std::size_t body) const noexcept { return impl_->com(body); }
Vec3 PhysicsWorld::velocity_m_per_s(std::size_t body) const noexcept {
  return from_bt(impl_->bodies[body].rigid->getLinearVelocity());
}
Vec3 PhysicsWorld::angular_velocity_rad_per_s(std::size_t body) const noexcept {
  return from_bt(impl_->bodies[body].rigid->getAngularVelocity());
}
double PhysicsWorld::mass_kg(std::size_t body) const noexcept { return impl_->bodies[body].mass; }
bool PhysicsWorld::held(std::size_t body) const noexcept { return impl_->bodies[body].held; }

double PhysicsWorld::kinetic_energy_j() const noexcept {
  double e = 0.0;
  for (const Impl::Body& b : impl_->bodies) {
    const btRigidBody* r = b.rigid;
    const btVector3 v = r->getLinearVelocity();
    // ½ωᵀIω with I in the body frame.
    const btVector3 wl = r->getAngularVelocity() * r->getCenterOfMassTransform().getBasis();
    const btVector3 inv = r->getInvInertiaDiagLocal();
    double rot = 0.0;
    for (int a = 0; a < 3; ++a) {
      if (inv[a] > 0.0) rot += wl[a] * wl[a] / inv[a];
    }
    e += 0.5 * b.mass * v.length2() + 0.5 * rot;
  }
  return e;
}

}  // namespace tactus::physics
