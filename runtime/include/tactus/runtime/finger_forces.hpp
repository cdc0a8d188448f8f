// Finger force feedback: one god-object proxy per fingertip of the hand model (tactus/core/
// hand_model.hpp) against the same touchable objects as the device's proxy; a fingertip pressed
// into a surface makes that finger's servo resist curling, in proportion to the contact force.
// Built only when the glove has finger servos. tick() runs inside the haptic tick: no allocation,
// lock, exception or unbounded loop (five proxy ticks and one atomic store in the driver).
#pragma once

#include <array>
#include <cmath>
#include <utility>

#include "tactus/core/device.hpp"
#include "tactus/core/hand_model.hpp"
#include "tactus/core/result.hpp"
#include "tactus/core/scene.hpp"
#include "tactus/haptics/world.hpp"

namespace tactus::runtime {

struct FingerForceOptions {
  double fingertip_radius_m = 0.008;  // the phalanges are 16 mm thick
  double full_force_n = 3.0;          // contact force at which a servo holds its finger fully
};

class FingerForces {
 public:
  [[nodiscard]] static Result<FingerForces> build(const Scene& scene, haptics::WorldOptions wo,
                                                  const FingerForceOptions& opts = {}) {
    wo.proxy_radius_m = opts.fingertip_radius_m;
    FingerForces ff;
    ff.opts_ = opts;
    for (auto& w : ff.worlds_) {
      auto built = haptics::HapticWorld::build(scene, wo);
      if (!built) return Error{"fingertips: " + built.error().message};
      w = std::move(built).value();
    }
    return ff;
  }

  /// One tick: fingertips of `pose` with the palm kHandAboveDevice above `device_world_m`. A pose
  /// that is not usable releases every finger and the proxies start afresh when it is back.
  std::array<float, HandPose::kFingers> tick(const HandPose& pose, bool usable, const Vec3& device_world_m,
                                             double dt_s) noexcept {
    std::array<float, HandPose::kFingers> out{};
    if (!usable || !is_finite(device_world_m)) {
      was_usable_ = false;
      last_ = out;
      outputs_ = {};
      return out;
    }
    palm_ = device_world_m + kHandAboveDevice;
    const auto tips = fingertips_m(pose, palm_);
    for (std::size_t i = 0; i < worlds_.size(); ++i) {
      if (!was_usable_) {
        worlds_[i].reset(tips[i]);
        prev_[i] = tips[i];
      }
      const Vec3 v = dt_s > 0.0 ? (tips[i] - prev_[i]) / dt_s : Vec3{};
      prev_[i] = tips[i];
      const haptics::TickOutput t = worlds_[i].tick(tips[i], v, dt_s);
      outputs_[i] = t;
      velocities_[i] = v;
      const double f = norm(t.force_n);
      out[i] = std::isfinite(f) ? static_cast<float>(std::min(1.0, f / opts_.full_force_n)) : 0.0f;
      contacts_[i] = t.contacts;
    }
    was_usable_ = true;
    last_ = out;
    return out;
  }

  /// Moving objects: every fingertip's world at time `t_s` (HapticWorld::set_time).
  void set_time(double t_s) noexcept {
    for (auto& w : worlds_) w.set_time(t_s);
  }

  [[nodiscard]] const std::array<float, HandPose::kFingers>& last() const noexcept { return last_; }
  [[nodiscard]] const std::array<std::uint32_t, HandPose::kFingers>& contacts() const noexcept { return contacts_; }
  /// The last tick's fingertip outputs (zero when the pose was not usable), their velocities and
  /// the palm's position: what pushes rigid bodies and grasps them.
  [[nodiscard]] const std::array<haptics::TickOutput, HandPose::kFingers>& outputs() const noexcept { return outputs_; }
  [[nodiscard]] const std::array<Vec3, HandPose::kFingers>& velocities() const noexcept { return velocities_; }
  [[nodiscard]] const Vec3& palm_m() const noexcept { return palm_; }
  [[nodiscard]] double fingertip_radius_m() const noexcept { return opts_.fingertip_radius_m; }
  [[nodiscard]] const haptics::HapticWorld& world(int finger) const noexcept {
    return worlds_[static_cast<std::size_t>(finger)];
  }
  /// Every fingertip's world, thumb..pinky: an application's scene edits reach them too.
  [[nodiscard]] std::array<haptics::HapticWorld, HandPose::kFingers>& worlds() noexcept { return worlds_; }

 private:
  FingerForceOptions opts_;
  std::array<haptics::HapticWorld, HandPose::kFingers> worlds_;
  std::array<Vec3, HandPose::kFingers> prev_{};
  std::array<float, HandPose::kFingers> last_{};
  std::array<std::uint32_t, HandPose::kFingers> contacts_{};
  std::array<haptics::TickOutput, HandPose::kFingers> outputs_{};
  std::array<Vec3, HandPose::kFingers> velocities_{};
  Vec3 palm_;
  bool was_usable_ = false;
};

}  // namespace tactus::runtime
