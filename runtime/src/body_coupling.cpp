#include "tactus/runtime/body_coupling.hpp"

#include <algorithm>
#include <cmath>

namespace tactus::runtime {

BodyCoupling::BodyCoupling(const Scene& scene, const physics::PhysicsWorld& physics, physics::BodyLink& link)
    : link_(link) {
  // Touchable objects are numbered in scene order, as HapticWorld numbers them.
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    if (scene.objects[i].haptic) body_of_touchable_.push_back(physics.body_of(i));
  }
  totals_.count = static_cast<std::uint32_t>(std::min(physics.body_count(), kMaxMovingObjects));
  for (std::size_t k = 0; k < totals_.count; ++k) {
    graspable_.push_back(scene.objects[physics.body_object(k)].graspable ? 1 : 0);
    object_of_body_.push_back(static_cast<std::int32_t>(physics.body_object(k)));
  }
}

void BodyCoupling::hold(int body, const RigidPose& pose) noexcept {
  if (body < 0 || static_cast<std::uint32_t>(body) >= totals_.count) return;
  totals_.held[body] = 1;
  totals_.held_pose[body] = pose;
}

void BodyCoupling::release(int body, const Vec3& velocity) noexcept {
  if (body < 0 || static_cast<std::uint32_t>(body) >= totals_.count) return;
  totals_.held[body] = 0;
  totals_.release_velocity_m_per_s[body] = is_finite(velocity) ? velocity : Vec3{};
}

bool BodyCoupling::pose_of(int body, RigidPose& out) const noexcept {
  if (!have_poses_ || body < 0) return false;
  const ObjectPoses& p = link_.poses.front();
  if (static_cast<std::uint32_t>(body) >= p.count) return false;
  out = p.poses[body].pose;
  return true;
}

std::int32_t BodyCoupling::body_object(int body) const noexcept {
  return body >= 0 && static_cast<std::size_t>(body) < object_of_body_.size()
             ? object_of_body_[static_cast<std::size_t>(body)]
             : -1;
}

bool BodyCoupling::graspable(int body) const noexcept {
  return body >= 0 && static_cast<std::size_t>(body) < graspable_.size() &&
         graspable_[static_cast<std::size_t>(body)] != 0;
}

bool BodyCoupling::acquire() noexcept {
  link_.poses.acquire();
  have_poses_ = link_.poses.front().seq > 0;
  return have_poses_;
}

void BodyCoupling::place(haptics::HapticWorld& world) const noexcept {
  if (!have_poses_) return;
  const ObjectPoses& p = link_.poses.front();
  for (std::uint32_t k = 0; k < p.count && k < kMaxMovingObjects; ++k)
    world.set_object_pose(p.poses[k].object, p.poses[k].pose);
}

int BodyCoupling::body_of_touchable(std::int32_t object) const noexcept {
  if (object < 0 || static_cast<std::size_t>(object) >= body_of_touchable_.size()) return -1;
  return body_of_touchable_[static_cast<std::size_t>(object)];
}

void BodyCoupling::push(const haptics::TickOutput& out, const Vec3& sent_n, const Vec3& device_vel,
                        double stiffness_n_per_m, double proxy_radius_m, double dt_s) noexcept {
  if (out.contacts == 0) return;
  const int body = body_of_touchable(out.object);
  if (body < 0 || static_cast<std::uint32_t>(body) >= totals_.count) return;
  const double f = norm(out.force_n);
  const double sent = norm(sent_n);
  if (!(f > 0.0) || !std::isfinite(f) || !std::isfinite(sent) || !is_finite(out.proxy_m) || !is_finite(device_vel) ||
      !std::isfinite(stiffness_n_per_m) || !(dt_s > 0.0)) {
    return;
  }
  const double share = std::min(1.0, sent / f);
  const Vec3 on_body = out.force_n * (-share);
  const Vec3 at = out.proxy_m - out.force_n * (proxy_radius_m / f);
  const auto k = static_cast<std::size_t>(body);
  totals_.impulse_n_s[k] += on_body * dt_s;
  totals_.moment_n_m_s[k] += cross(at, on_body) * dt_s;
  totals_.contact_seq[k] = totals_.seq + 1;  // the seq publish() gives this tick
  totals_.contact_at_m[k] = at;
  totals_.contact_normal[k] = out.force_n / f;
  totals_.device_velocity_m_per_s[k] = device_vel;
  totals_.contact_force_n[k] = norm(on_body);
  totals_.contact_stiffness_n_per_m[k] = stiffness_n_per_m;
}

void BodyCoupling::publish() noexcept {
  ++totals_.seq;
  physics::BodyPushes& back = link_.pushes.back();
  back.seq = totals_.seq;
  back.count = totals_.count;
  std::copy_n(totals_.impulse_n_s, totals_.count, back.impulse_n_s);
  std::copy_n(totals_.moment_n_m_s, totals_.count, back.moment_n_m_s);
  std::copy_n(totals_.contact_seq, totals_.count, back.contact_seq);
  std::copy_n(totals_.contact_at_m, totals_.count, back.contact_at_m);
  std::copy_n(totals_.contact_normal, totals_.count, back.contact_normal);
  std::copy_n(totals_.device_velocity_m_per_s, totals_.count, back.device_velocity_m_per_s);
  std::copy_n(totals_.contact_force_n, totals_.count, back.contact_force_n);
  std::copy_n(totals_.contact_stiffness_n_per_m, totals_.count, back.contact_stiffness_n_per_m);
  std::copy_n(totals_.held, totals_.count, back.held);
  std::copy_n(totals_.held_pose, totals_.count, back.held_pose);
  std::copy_n(totals_.release_velocity_m_per_s, totals_.count, back.release_velocity_m_per_s);
  link_.pushes.publish();
}

Result<std::unique_ptr<ReplayBodies>> ReplayBodies::make(const Scene& scene, double rate_hz) {
  if (!physics::PhysicsWorld::needed(scene)) return std::unique_ptr<ReplayBodies>();
  physics::PhysicsOptions po;
  po.dt_s = 1.0 / rate_hz;
  auto pw = physics::PhysicsWorld::build(scene, po);
  if (!pw) return Error{"physics world: " + pw.error().message, pw.error().code};
  return std::unique_ptr<ReplayBodies>(new ReplayBodies(scene, std::move(pw).value(), rate_hz));
}

ReplayBodies::ReplayBodies(const Scene& scene, physics::PhysicsWorld physics, double rate_hz)
    : physics_(std::move(physics)),
      link_(std::make_unique<physics::BodyLink>()),
      coupling_(scene, physics_, *link_),
      dt_s_(1.0 / rate_hz) {}

void ReplayBodies::attach(haptics::ReplayOptions& options) noexcept {
  options.tick_user = this;
  options.before_tick = [](haptics::HapticWorld& world, void* user) {
    auto& b = *static_cast<ReplayBodies*>(user);
    // Step i runs at time i·dt, as the haptic world's motions do.
    b.physics_.step_linked(*b.link_, static_cast<double>(b.steps_++) * b.dt_s_);
    if (b.coupling_.acquire()) b.coupling_.place(world);
  };
  options.after_tick = [](haptics::HapticWorld& world, const haptics::TickOutput& out, const Vec3& device_vel,
                          double dt_s, void* user) {
    auto& b = *static_cast<ReplayBodies*>(user);
    if (out.object >= 0 && static_cast<std::size_t>(out.object) < world.object_count()) {
      const double k = world.objects()[static_cast<std::size_t>(out.object)].material.stiffness_n_per_m;
      b.coupling_.push(out, out.force_n, device_vel, k, world.proxy_radius_m(), dt_s);
    }
    b.coupling_.publish();
  };
}

}  // namespace tactus::runtime
