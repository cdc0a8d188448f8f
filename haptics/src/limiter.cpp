#include "tactus/haptics/limiter.hpp"

#include <algorithm>
#include <cmath>

namespace tactus::haptics {

SafetyLimiter::SafetyLimiter(const DeviceInfo& info, const LimiterOptions& options) noexcept
    : max_force_n_(std::isfinite(info.max_force_n) ? std::max(0.0, info.max_force_n) : 0.0),
      max_rate_n_per_s_(std::isfinite(info.max_force_rate_n_per_s) ? std::max(0.0, info.max_force_rate_n_per_s) : 0.0),
      stale_after_ns_(info.stale_after_ns),
      ramp_ns_(std::isfinite(options.ramp_in_s) && options.ramp_in_s > 0
                   ? static_cast<std::int64_t>(options.ramp_in_s * 1e9)
                   : 0) {}

void SafetyLimiter::reset(std::int64_t now_ns) noexcept {
  started_ = true;
  ramp_start_ns_ = now_ns;
  last_ns_ = now_ns;
  last_ = {};
  was_stale_ = false;
}

Vec3 SafetyLimiter::apply(const Vec3& force_n, std::int64_t now_ns, const DeviceSample& sample) noexcept {
  flags_ = 0;
  if (!started_) reset(now_ns);
  const std::int64_t dt_ns = now_ns - last_ns_;
  last_ns_ = now_ns;

  const std::int64_t age_ns = now_ns - sample.t_ns;
  if (!sample.valid || age_ns > stale_after_ns_ || age_ns < -stale_after_ns_) {
    flags_ |= kLimiterStale;
    ++stale_;
    was_stale_ = true;
    last_ = {};
    return last_;
  }
  if (was_stale_) {  // fresh again after a gap: ramp in anew
    was_stale_ = false;
    ramp_start_ns_ = now_ns;
  }
  if (!is_finite(force_n)) {
    flags_ |= kLimiterNonFinite;
    ++nonfinite_;
    last_ = {};
    return last_;
  }
  Vec3 f = force_n;
  if (ramp_ns_ > 0) {
    const double s = std::clamp(static_cast<double>(now_ns - ramp_start_ns_) / static_cast<double>(ramp_ns_), 0.0, 1.0);
    if (s < 1.0) {
      flags_ |= kLimiterRamping;
      f *= s;
    }
  }
  const double mag = norm(f);
  if (mag > max_force_n_) {
    flags_ |= kLimiterClamped;
    ++clamped_;
    f = mag > 0.0 && std::isfinite(mag) ? f * (max_force_n_ / mag) : Vec3{};
  }
  if (max_rate_n_per_s_ > 0.0) {
    const double max_step = max_rate_n_per_s_ * static_cast<double>(std::max<std::int64_t>(dt_ns, 0)) * 1e-9;
    const Vec3 step = f - last_;
    const double step_n = norm(step);
    if (step_n > max_step) {
      flags_ |= kLimiterRateLimited;
      ++rate_limited_;
      f = last_ + step * (max_step / step_n);
    }
  }
  if (!is_finite(f)) {  // cannot happen with finite inputs; never let it reach a motor
    flags_ |= kLimiterNonFinite;
    ++nonfinite_;
    f = {};
  }
  last_ = f;
  return f;
}

}  // namespace tactus::haptics
