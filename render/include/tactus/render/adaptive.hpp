// Holds a target frame rate by trading image quality: first the LOD error budget (coarser meshes),
// then the render resolution. Reports the error it is paying. Pure logic: fed measured frame times.
#pragma once

namespace tactus::render {

struct AdaptiveOptions {
  double target_hz = 60.0;            // 30, 60 or 90 for the displays in use
  double min_error_px = 0.5;          // best quality: sub-pixel simplification error
  double max_error_px = 8.0;          // worst LOD error tolerated before the resolution drops
  double min_resolution_scale = 0.5;  // per axis
  double high_water = 0.9;            // degrade when the smoothed frame time exceeds this × budget
  double low_water = 0.6;             // improve when it is below this × budget
  double smoothing = 0.3;             // weight of the newest frame in the moving average
};

struct AdaptiveState {
  double lod_error_px = 0.5;      // the budget to give SceneRenderer::set_lod_error_px
  double resolution_scale = 1.0;  // render at this fraction of the output size per axis
  double frame_ms = 0.0;          // smoothed frame time
  bool holding = true;            // smoothed frame time within the budget
  /// The error being paid, in output pixels: the frame's projected LOD error (scaled up with the
  /// resolution) plus the blur of upscaling (1/scale − 1 pixels).
  double paying_error_px = 0.0;
};

class AdaptiveController {
 public:
  explicit AdaptiveController(const AdaptiveOptions& opts = {}) noexcept;
  /// Feeds one frame: its time and the largest projected error of the levels it drew (pixels of the
  /// render target). Returns the settings for the next frame.
  const AdaptiveState& update(double frame_time_s, double frame_error_px) noexcept;
  [[nodiscard]] const AdaptiveState& state() const noexcept { return state_; }
  [[nodiscard]] const AdaptiveOptions& options() const noexcept { return opts_; }
  /// Render-target size for an output of `full` pixels (at least 1).
  [[nodiscard]] int scaled(int full) const noexcept;

 private:
  AdaptiveOptions opts_;
  AdaptiveState state_;
  bool first_ = true;
};

}  // namespace tactus::render
