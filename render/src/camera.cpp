#include "tactus/render/camera.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <numbers>

namespace tactus::render {

ViewProjection view_projection(const Camera& c, double aspect) noexcept {
  ViewProjection vp;
  vp.view = glm::lookAt(glm::dvec3(c.position.x, c.position.y, c.position.z),
                        glm::dvec3(c.target.x, c.target.y, c.target.z), glm::dvec3(c.up.x, c.up.y, c.up.z));
  vp.projection = glm::perspective(c.fov_y_deg * std::numbers::pi / 180.0, aspect, c.near_m, c.far_m);
  vp.view_proj = vp.projection * vp.view;
  return vp;
}

Camera eye_camera(const Camera& centre, Eye eye, double ipd_m) noexcept {
  const Vec3 forward = normalized(centre.target - centre.position);
  const Vec3 right = normalized(cross(forward, centre.up));
  const double s = (eye == Eye::left ? -0.5 : 0.5) * ipd_m;
  Camera c = centre;
  c.position += right * s;
  c.target += right * s;
  return c;
}

}  // namespace tactus::render
