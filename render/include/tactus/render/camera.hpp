// Camera maths shared by the GL renderer and the CPU reference (double precision), and stereo eyes.
#pragma once

#include <glm/glm.hpp>

#include "tactus/core/scene.hpp"

namespace tactus::render {

struct ViewProjection {
  glm::dmat4 view{1.0};
  glm::dmat4 projection{1.0};
  glm::dmat4 view_proj{1.0};
};

/// Right-handed look-at view and an OpenGL perspective projection (vertical fov, aspect w/h).
[[nodiscard]] ViewProjection view_projection(const Camera& camera, double aspect) noexcept;

enum class Eye { left, right };

/// One eye of a stereo pair: the camera moved by ∓ipd/2 along its right vector, looking parallel
/// to the centre view (target moved with it), so the two views converge at infinity.
[[nodiscard]] Camera eye_camera(const Camera& centre, Eye eye, double ipd_m) noexcept;

}  // namespace tactus::render
