#include "tactus/render/adaptive.hpp"

#include <algorithm>
#include <cmath>

namespace tactus::render {

AdaptiveController::AdaptiveController(const AdaptiveOptions& opts) noexcept : opts_(opts) {
  if (!(opts_.target_hz > 0.0)) opts_.target_hz = 60.0;
  opts_.min_error_px = std::max(opts_.min_error_px, 0.0);
  opts_.max_error_px = std::max(opts_.max_error_px, opts_.min_error_px);
  opts_.min_resolution_scale = std::clamp(opts_.min_resolution_scale, 0.05, 1.0);
  state_.lod_error_px = opts_.min_error_px;
}

const AdaptiveState& AdaptiveController::update(double frame_time_s, double frame_error_px) noexcept {
  if (!std::isfinite(frame_time_s) || frame_time_s < 0.0) return state_;
  const double ms = frame_time_s * 1e3;
  state_.frame_ms = first_ ? ms : state_.frame_ms + opts_.smoothing * (ms - state_.frame_ms);
  first_ = false;
  const double budget_ms = 1e3 / opts_.target_hz;
  state_.holding = state_.frame_ms <= budget_ms;
  if (state_.frame_ms > opts_.high_water * budget_ms) {
    // Cheapest loss first: coarser meshes, then fewer pixels.
    if (state_.lod_error_px < opts_.max_error_px) {
      state_.lod_error_px = std::min(opts_.max_error_px, std::max(state_.lod_error_px, 0.25) * 1.5);
    } else {
      state_.resolution_scale = std::max(opts_.min_resolution_scale, state_.resolution_scale * 0.9);
    }
  } else if (state_.frame_ms < opts_.low_water * budget_ms) {
    // Win back in the opposite order: resolution first, then detail.
    if (state_.resolution_scale < 1.0) {
      state_.resolution_scale = std::min(1.0, state_.resolution_scale * 1.05);
    } else if (state_.lod_error_px > opts_.min_error_px) {
      state_.lod_error_px = std::max(opts_.min_error_px, state_.lod_error_px / 1.2);
    }
  }
  const double err = std::isfinite(frame_error_px) ? std::max(frame_error_px, 0.0) : 0.0;
  state_.paying_error_px = err / state_.resolution_scale + (1.0 / state_.resolution_scale - 1.0);
  return state_;
}

int AdaptiveController::scaled(int full) const noexcept {
  return std::max(1, static_cast<int>(std::lround(full * state_.resolution_scale)));
}

}  // namespace tactus::render
