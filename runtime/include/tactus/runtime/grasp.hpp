// Grasping with the glove: a graspable rigid body pinched between the thumb's fingertip proxy and
// another finger's (each pushing on it with at least min_force_n, their pushes at least 90° apart)
// is attached to the hand while the pinch holds: kinematic, at the pose it had relative to the
// palm when the pinch began (the hand model does not turn, so neither does the body). When the
// pinch has been lost for release_ticks ticks in a row (the hand opened) the body is let go with
// the palm's velocity and falls. One body at a time. Runs inside the haptic tick: no allocation,
// lock, exception, logging; bounded work.
#pragma once

#include <array>
#include <cstdint>

#include "tactus/core/device.hpp"
#include "tactus/core/motion.hpp"
#include "tactus/core/vec.hpp"
#include "tactus/runtime/body_coupling.hpp"

namespace tactus::runtime {

struct GraspOptions {
  double min_force_n = 0.2;     // each side's push on the body to start a pinch (half of it keeps one)
  double max_opposition = 0.0;  // cosine between the thumb's and the finger's pushes, at most
  int release_ticks = 20;       // the pinch lost this many ticks in a row lets go
};

/// One fingertip's contact in a tick: its touchable object (-1: none) and the force on the finger.
struct FingerContact {
  std::int32_t object = -1;
  Vec3 force_n;
};

class Grasp {
 public:
  explicit Grasp(const GraspOptions& options = {}) noexcept : opts_(options) {}

  /// One tick: the five fingertips' contacts (thumb first), the palm's position; holds, starts or
  /// ends the grasp through `bodies`.
  void tick(const std::array<FingerContact, HandPose::kFingers>& contacts, const Vec3& palm_m, double dt_s,
            BodyCoupling& bodies) noexcept;
  /// The held body, -1 when none.
  [[nodiscard]] int held() const noexcept { return held_; }
  [[nodiscard]] std::uint64_t grasps() const noexcept { return grasps_; }
  [[nodiscard]] std::uint64_t releases() const noexcept { return releases_; }

 private:
  /// Thumb and another finger on body `body` with pushes of at least `min_n`; `opposed`: the
  /// pushes also at least 90° apart.
  [[nodiscard]] bool pinching(const std::array<FingerContact, HandPose::kFingers>& contacts, int body, double min_n,
                              bool opposed, const BodyCoupling& bodies) const noexcept;

  GraspOptions opts_;
  int held_ = -1;
  Vec3 offset_;  // body translation − palm, when the pinch began
  Quat rotation_;
  int lost_ = 0;
  bool have_palm_ = false;
  Vec3 palm_prev_;
  Vec3 palm_velocity_;  // smoothed over about 5 ticks
  std::uint64_t grasps_ = 0, releases_ = 0;
};

}  // namespace tactus::runtime
