// Stereo for a VR display: two eye views a configurable interpupillary distance apart, either side
// by side in one framebuffer or into two render targets.
#pragma once

#include "tactus/render/camera.hpp"
#include "tactus/render/renderer.hpp"
#include "tactus/render/target.hpp"

namespace tactus::render {

enum class StereoLayout { side_by_side, two_targets };

struct StereoOptions {
  double ipd_m = 0.064;
  StereoLayout layout = StereoLayout::side_by_side;
};

/// Left eye into the left half of the bound framebuffer, right eye into the right half; each half
/// is (width / 2) × height with its own aspect ratio.
void draw_stereo_side_by_side(SceneRenderer& renderer, const Camera& centre, double ipd_m, int width, int height,
                              const Overlay& overlay = {});

/// Each eye into its own target (full size each). Leaves `right` bound.
void draw_stereo_targets(SceneRenderer& renderer, const Camera& centre, double ipd_m, RenderTarget& left,
                         RenderTarget& right, const Overlay& overlay = {});

}  // namespace tactus::render
