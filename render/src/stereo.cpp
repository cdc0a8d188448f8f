#include "tactus/render/stereo.hpp"

namespace tactus::render {

void draw_stereo_side_by_side(SceneRenderer& renderer, const Camera& centre, double ipd_m, int width, int height,
                              const Overlay& overlay) {
  const int half = width / 2;
  renderer.draw_viewport(eye_camera(centre, Eye::left, ipd_m), 0, 0, half, height, overlay, true);
  renderer.draw_viewport(eye_camera(centre, Eye::right, ipd_m), half, 0, width - half, height, overlay, true);
}

void draw_stereo_targets(SceneRenderer& renderer, const Camera& centre, double ipd_m, RenderTarget& left,
                         RenderTarget& right, const Overlay& overlay) {
  left.bind();
  renderer.draw(eye_camera(centre, Eye::left, ipd_m), left.width(), left.height(), overlay);
  right.bind();
  renderer.draw(eye_camera(centre, Eye::right, ipd_m), right.width(), right.height(), overlay);
}

}  // namespace tactus::render
