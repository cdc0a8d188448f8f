#include "tactus/render/reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <glm/glm.hpp>

#include "tactus/render/camera.hpp"
#include "tactus/render/mesh_prep.hpp"

namespace tactus::render::reference {

namespace {

Rgb operator*(const Rgb& a, const Rgb& b) { return {a.r * b.r, a.g * b.g, a.b * b.b}; }
Rgb operator*(const Rgb& a, double s) { return {a.r * s, a.g * s, a.b * s}; }
Rgb operator+(const Rgb& a, const Rgb& b) { return {a.r + b.r, a.g + b.g, a.b + b.b}; }

double spec_pow(double x, double n) {
  if (n == 0.0) return 1.0;
  return x > 0.0 ? std::pow(x, n) : 0.0;
}

Rgb light_term(const Material& m, const Vec3& N, const Vec3& L, const Vec3& V, bool blinn) {
  const double nl = dot(N, L);
  if (nl <= 0.0) return {};
  Rgb c = m.kd * nl;
  if (m.ks.r > 0.0 || m.ks.g > 0.0 || m.ks.b > 0.0) {
    double s = 0.0;
    if (blinn) {
      const Vec3 h = L + V;
      const double hl = norm(h);
      s = hl > 0.0 ? dot(N, h / hl) : 0.0;
    } else {
      const Vec3 R = N * (2.0 * nl) - L;
      s = dot(V, R);
    }
    c = c + m.ks * spec_pow(s, m.shininess);
  }
  return c;
}

struct WorldMesh {
  std::size_t scene_index = 0;
  const Material* material = nullptr;
  std::vector<Vec3> p;      // world positions
  std::vector<Vec3> n;      // world normals (inverse transpose, not renormalised: as GL interpolates)
  std::vector<Vec3> n_obj;  // object normals
  std::vector<std::uint32_t> idx;
  std::vector<Vec3> centroid_obj;
  std::vector<Vec3> face_obj;
  glm::dmat3 normal_mat{1.0};
  Transform transform;
  Vec3 centre;
  double radius = 0.0;
};

Vec3 mul(const glm::dmat3& m, const Vec3& v) {
  const glm::dvec3 r = m * glm::dvec3(v.x, v.y, v.z);
  return {r.x, r.y, r.z};
}

}  // namespace

double attenuation(const std::array<double, 3>& c, double d) noexcept {
  const double den = c[0] + (c[1] + c[2] * d) * d;
  return den > 1.0 ? 1.0 / den : 1.0;
}

Rgb shade(const Scene& scene, const Material& m, const Vec3& P, const Vec3& N, const Vec3& eye, bool blinn) {
  Rgb I = scene.ambient * m.ka;
  const Vec3 V = normalized(eye - P);
  for (const auto& l : scene.lights) {
    if (l.type == LightType::point) {
      const Vec3 D = l.position - P;
      const double d = norm(D);
      if (d <= 1e-6) continue;
      I = I + l.intensity * light_term(m, N, D / d, V, blinn) * attenuation(l.attenuation, d);
    } else {
      I = I + l.intensity * light_term(m, N, normalized(-l.direction), V, blinn);
    }
  }
  return I;
}

Rgb apply_fog(const std::optional<Fog>& fog, const Rgb& I, double d) noexcept {
  if (!fog) return I;
  double g = 0.0;
  if (fog->end_m <= fog->start_m) {
    g = d <= fog->end_m ? 1.0 : 0.0;
  } else {
    g = std::clamp((fog->end_m - d) / (fog->end_m - fog->start_m), 0.0, 1.0);
  }
  return I * g + fog->color * (1.0 - g);
}

std::uint8_t to_byte(double v) noexcept {
  if (!(v > 0.0)) return 0;  // NaN and negatives
  if (v >= 1.0) return 255;
  return static_cast<std::uint8_t>(std::lround(255.0 * v));
}

bool Frame::interior(int x, int y, bool same_triangle) const noexcept {
  const int w = image.width, h = image.height;
  if (x < 1 || y < 1 || x >= w - 1 || y >= h - 1) return false;
  const auto at = [w](int xx, int yy) {
    return static_cast<std::size_t>(yy) * static_cast<std::size_t>(w) + static_cast<std::size_t>(xx);
  };
  const auto o = object[at(x, y)];
  const auto t = triangle[at(x, y)];
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      if (object[at(x + dx, y + dy)] != o) return false;
      if (same_triangle && triangle[at(x + dx, y + dy)] != t) return false;
    }
  return true;
}

std::optional<Projected> project(const Camera& camera, int width, int height, const Vec3& world) {
  const ViewProjection vp = view_projection(camera, static_cast<double>(width) / height);
  const glm::dvec4 e = vp.view * glm::dvec4(world.x, world.y, world.z, 1.0);
  if (e.z >= 0.0) return std::nullopt;
  const glm::dvec4 c = vp.projection * e;
  const double nx = c.x / c.w, ny = c.y / c.w;
  return Projected{(nx + 1.0) * 0.5 * width, (1.0 - ny) * 0.5 * height, -e.z};
}

Frame render(const Scene& scene, const Camera& camera, int width, int height, const Options& opts) {
  Frame f;
  f.image.width = width;
  f.image.height = height;
  const auto npx = static_cast<std::size_t>(std::max(width, 0)) * static_cast<std::size_t>(std::max(height, 0));
  f.image.rgba.assign(npx * 4, 255);
  f.object.assign(npx, -1);
  f.triangle.assign(npx, -1);
  f.depth_m.assign(npx, std::numeric_limits<double>::infinity());
  f.distance_m.assign(npx, std::numeric_limits<double>::infinity());
  if (npx == 0) return f;

  std::vector<WorldMesh> meshes;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const auto& so = scene.objects[i];
    if (!so.material) continue;
    auto rm = prepare_mesh(so.mesh);
    if (!rm || rm->indices.empty()) continue;
    WorldMesh wm;
    wm.scene_index = i;
    wm.material = &*so.material;
    wm.transform = so.transform;
    const auto mm = so.transform.matrix();
    const glm::dmat4 m4(mm[0], mm[1], mm[2], mm[3], mm[4], mm[5], mm[6], mm[7], mm[8], mm[9], mm[10], mm[11], mm[12],
                        mm[13], mm[14], mm[15]);
    wm.normal_mat = glm::transpose(glm::inverse(glm::dmat3(m4)));
    for (std::size_t v = 0; v < rm->positions.size(); ++v) {
      wm.p.push_back(so.transform.apply_point(rm->positions[v]));
      wm.n.push_back(mul(wm.normal_mat, rm->normals[v]));
    }
    wm.n_obj = rm->normals;
    wm.idx = rm->indices;
    for (std::size_t t = 0; t < wm.idx.size(); t += 3) {
      const Vec3& a = rm->positions[wm.idx[t]];
      const Vec3& b = rm->positions[wm.idx[t + 1]];
      const Vec3& c = rm->positions[wm.idx[t + 2]];
      wm.centroid_obj.push_back((a + b + c) / 3.0);
      wm.face_obj.push_back(face_normal(a, b, c));
    }
    Vec3 lo = wm.p.front(), hi = lo;
    for (const auto& p : wm.p) {
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
    }
    wm.centre = (lo + hi) * 0.5;
    for (const auto& p : wm.p) wm.radius = std::max(wm.radius, norm(p - wm.centre));
    meshes.push_back(std::move(wm));
  }

  const ViewProjection vp = view_projection(camera, static_cast<double>(width) / height);
  const glm::dmat4 inv_view = glm::inverse(vp.view);
  const double th = std::tan(camera.fov_y_deg * std::numbers::pi / 360.0);
  const double aspect = static_cast<double>(width) / height;
  const Vec3 eye = camera.position;
  const Rgb bg = scene.fog ? scene.fog->color : Rgb{0.0, 0.0, 0.0};

  // Screen tiles: each front-facing triangle is listed in the tiles its projected bounding box
  // (plus a pixel of margin) touches, so a pixel's ray is tested only against its tile's triangles.
  // The tests themselves and their order (mesh, then triangle) are those of a ray against every
  // triangle, so the image is the same. A triangle with a corner at or behind the eye plane has no
  // bounded projection and is listed in every tile.
  const int kTile = opts.tiled ? 16 : std::max(width, height);  // untiled: one tile, every triangle per ray
  const int tiles_x = (width + kTile - 1) / kTile, tiles_y = (height + kTile - 1) / kTile;
  struct TriRef {
    std::uint32_t mesh, tri;  // index into meshes, first index of the triangle
  };
  std::vector<std::vector<TriRef>> tiles(static_cast<std::size_t>(tiles_x) * static_cast<std::size_t>(tiles_y));
  const glm::dmat4 view_proj = vp.projection * vp.view;
  for (std::size_t mi = 0; mi < meshes.size(); ++mi) {
    const WorldMesh& wm = meshes[mi];
    for (std::size_t t = 0; t < wm.idx.size(); t += 3) {
      const Vec3& a = wm.p[wm.idx[t]];
      const Vec3& b = wm.p[wm.idx[t + 1]];
      const Vec3& c = wm.p[wm.idx[t + 2]];
      if (dot(cross(b - a, c - a), eye - a) <= 0.0) continue;  // back face: no ray hits it
      double x0 = 0.0, x1 = width, y0 = 0.0, y1 = height;
      bool bounded = true;
      double lo_x = std::numeric_limits<double>::infinity(), hi_x = -lo_x, lo_y = lo_x, hi_y = -lo_x;
      for (const Vec3* q : {&a, &b, &c}) {
        const glm::dvec4 clip = view_proj * glm::dvec4(q->x, q->y, q->z, 1.0);
        if (!(clip.w > 1e-9)) {
          bounded = false;
          break;
        }
        const double px = (clip.x / clip.w + 1.0) * 0.5 * width, py = (1.0 - clip.y / clip.w) * 0.5 * height;
        lo_x = std::min(lo_x, px);
        hi_x = std::max(hi_x, px);
        lo_y = std::min(lo_y, py);
        hi_y = std::max(hi_y, py);
      }
      if (bounded && opts.tiled) {
        x0 = lo_x - 1.0;
        x1 = hi_x + 1.0;
        y0 = lo_y - 1.0;
        y1 = hi_y + 1.0;
        if (x1 < 0.0 || y1 < 0.0 || x0 > width || y0 > height) continue;  // off screen
      }
      const int tx0 = std::clamp(static_cast<int>(std::floor(x0)) / kTile, 0, tiles_x - 1);
      const int tx1 =
          std::clamp(static_cast<int>(std::floor(std::min(x1, static_cast<double>(width)))) / kTile, 0, tiles_x - 1);
      const int ty0 = std::clamp(static_cast<int>(std::floor(y0)) / kTile, 0, tiles_y - 1);
      const int ty1 =
          std::clamp(static_cast<int>(std::floor(std::min(y1, static_cast<double>(height)))) / kTile, 0, tiles_y - 1);
      for (int ty = ty0; ty <= ty1; ++ty)
        for (int tx = tx0; tx <= tx1; ++tx)
          tiles[static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x) + static_cast<std::size_t>(tx)]
              .push_back(TriRef{static_cast<std::uint32_t>(mi), static_cast<std::uint32_t>(t)});
    }
  }

  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double nx = 2.0 * (x + 0.5) / width - 1.0;
      const double ny = 1.0 - 2.0 * (y + 0.5) / height;
      // Eye-space direction with z = −1, so the ray parameter t is the eye-space depth.
      const glm::dvec4 de = inv_view * glm::dvec4(nx * th * aspect, ny * th, -1.0, 0.0);
      const Vec3 dir{de.x, de.y, de.z};
      double best_t = std::numeric_limits<double>::infinity();
      const WorldMesh* best_mesh = nullptr;
      std::size_t best_tri = 0;
      double best_u = 0.0, best_v = 0.0;
      const auto& tile = tiles[static_cast<std::size_t>(y / kTile) * static_cast<std::size_t>(tiles_x) +
                               static_cast<std::size_t>(x / kTile)];
      for (const TriRef& ref : tile) {
        const WorldMesh& wm = meshes[ref.mesh];
        const std::size_t t = ref.tri;
        const Vec3& a = wm.p[wm.idx[t]];
        const Vec3& b = wm.p[wm.idx[t + 1]];
        const Vec3& c = wm.p[wm.idx[t + 2]];
        const Vec3 e1 = b - a, e2 = c - a;
        const Vec3 pv = cross(dir, e2);
        const double det = dot(e1, pv);
        if (std::abs(det) < 1e-300) continue;
        const double inv = 1.0 / det;
        const Vec3 tv = eye - a;
        const double u = dot(tv, pv) * inv;
        if (u < 0.0 || u > 1.0) continue;
        const Vec3 qv = cross(tv, e1);
        const double v = dot(dir, qv) * inv;
        if (v < 0.0 || u + v > 1.0) continue;
        const double tt = dot(e2, qv) * inv;
        if (tt < camera.near_m || tt > camera.far_m || tt >= best_t) continue;
        best_t = tt;
        best_mesh = &wm;
        best_tri = t;
        best_u = u;
        best_v = v;
      }
      const std::size_t pi =
          static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x);
      Rgb I = bg;
      if (best_mesh != nullptr) {
        const WorldMesh& wm = *best_mesh;
        const double w0 = 1.0 - best_u - best_v, w1 = best_u, w2 = best_v;
        const std::uint32_t i0 = wm.idx[best_tri], i1 = wm.idx[best_tri + 1], i2 = wm.idx[best_tri + 2];
        const Vec3 P = wm.p[i0] * w0 + wm.p[i1] * w1 + wm.p[i2] * w2;
        const Material& m = *wm.material;
        switch (opts.shading) {
          case Shading::flat: {
            const Vec3 c = wm.transform.apply_point(wm.centroid_obj[best_tri / 3]);
            const Vec3 n = normalized(mul(wm.normal_mat, wm.face_obj[best_tri / 3]));
            I = shade(scene, m, c, n, eye, opts.blinn);
            break;
          }
          case Shading::wireframe:
          case Shading::gouraud: {
            const Rgb c0 = shade(scene, m, wm.p[i0], normalized(wm.n[i0]), eye, opts.blinn);
            const Rgb c1 = shade(scene, m, wm.p[i1], normalized(wm.n[i1]), eye, opts.blinn);
            const Rgb c2 = shade(scene, m, wm.p[i2], normalized(wm.n[i2]), eye, opts.blinn);
            I = c0 * w0 + c1 * w1 + c2 * w2;
            break;
          }
          case Shading::phong: {
            const Vec3 ni = wm.n[i0] * w0 + wm.n[i1] * w1 + wm.n[i2] * w2;
            Vec3 N = norm(ni) > 1e-6 ? normalized(ni) : normalized(mul(wm.normal_mat, wm.face_obj[best_tri / 3]));
            if (norm(ni) <= 1e-6 && dot(N, eye - P) < 0.0) N = -N;
            I = shade(scene, m, P, N, eye, opts.blinn);
            break;
          }
        }
        I = apply_fog(scene.fog, I, norm(eye - P));
        f.object[pi] = static_cast<std::int32_t>(wm.scene_index);
        f.triangle[pi] = static_cast<std::int32_t>(best_tri / 3);
        f.depth_m[pi] = best_t;
        f.distance_m[pi] = norm(eye - P);
      }
      std::uint8_t* px = f.image.rgba.data() + pi * 4;
      px[0] = to_byte(I.r);
      px[1] = to_byte(I.g);
      px[2] = to_byte(I.b);
      px[3] = 255;
    }
  }
  return f;
}

}  // namespace tactus::render::reference
