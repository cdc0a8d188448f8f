#include "tactus/runtime/grasp.hpp"

#include <cmath>

namespace tactus::runtime {

bool Grasp::pinching(const std::array<FingerContact, HandPose::kFingers>& contacts, int body, double min_n,
                     bool opposed, const BodyCoupling& bodies) const noexcept {
  const FingerContact& thumb = contacts[0];
  if (bodies.body_of_touchable(thumb.object) != body) return false;
  const double ft = norm(thumb.force_n);
  if (!(ft >= min_n) || !std::isfinite(ft)) return false;
  for (std::size_t f = 1; f < contacts.size(); ++f) {
    const FingerContact& c = contacts[f];
    if (bodies.body_of_touchable(c.object) != body) continue;
    const double ff = norm(c.force_n);
    if (!(ff >= min_n) || !std::isfinite(ff)) continue;
    if (!opposed || dot(thumb.force_n, c.force_n) <= opts_.max_opposition * ft * ff) return true;
  }
  return false;
}

void Grasp::tick(const std::array<FingerContact, HandPose::kFingers>& contacts, const Vec3& palm_m, double dt_s,
                 BodyCoupling& bodies) noexcept {
  if (!is_finite(palm_m)) return;
  if (have_palm_ && dt_s > 0.0) palm_velocity_ = palm_velocity_ * 0.8 + (palm_m - palm_prev_) * (0.2 / dt_s);
  palm_prev_ = palm_m;
  have_palm_ = true;
  if (held_ < 0) {
    const int body = bodies.body_of_touchable(contacts[0].object);
    RigidPose pose;
    if (body < 0 || !bodies.graspable(body) || !pinching(contacts, body, opts_.min_force_n, true, bodies) ||
        !bodies.pose_of(body, pose)) {
      return;
    }
    held_ = body;
    offset_ = pose.translation_m - palm_m;
    rotation_ = pose.rotation;
    lost_ = 0;
    ++grasps_;
  } else if (pinching(contacts, held_, 0.5 * opts_.min_force_n, false, bodies)) {
    lost_ = 0;
  } else if (++lost_ >= opts_.release_ticks) {
    bodies.release(held_, palm_velocity_);
    held_ = -1;
    ++releases_;
    return;
  }
  bodies.hold(held_, RigidPose{rotation_, palm_m + offset_});
}

}  // namespace tactus::runtime
