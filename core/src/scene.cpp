#include "tactus/core/scene.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <set>
#include <vector>

#include "tactus/core/input_file.hpp"

namespace tactus {

const char* to_string(Shading s) noexcept {
  switch (s) {
    case Shading::wireframe:
      return "wireframe";
    case Shading::flat:
      return "flat";
    case Shading::gouraud:
      return "gouraud";
    case Shading::phong:
      return "phong";
  }
  return "phong";
}

std::optional<Shading> parse_shading(const std::string& s) noexcept {
  if (s == "wireframe") return Shading::wireframe;
  if (s == "flat") return Shading::flat;
  if (s == "gouraud") return Shading::gouraud;
  if (s == "phong") return Shading::phong;
  return std::nullopt;
}

std::array<double, 16> Transform::matrix() const noexcept {
  const double d2r = std::numbers::pi / 180.0;
  const double cx = std::cos(rotate_deg.x * d2r), sx = std::sin(rotate_deg.x * d2r);
  const double cy = std::cos(rotate_deg.y * d2r), sy = std::sin(rotate_deg.y * d2r);
  const double cz = std::cos(rotate_deg.z * d2r), sz = std::sin(rotate_deg.z * d2r);
  // R = Rz · Ry · Rx, row-major r[row][col]
  const double r[3][3] = {{cz * cy, cz * sy * sx - sz * cx, cz * sy * cx + sz * sx},
                          {sz * cy, sz * sy * sx + cz * cx, sz * sy * cx - cz * sx},
                          {-sy, cy * sx, cy * cx}};
  const double s[3] = {scale.x, scale.y, scale.z};
  std::array<double, 16> m{};
  for (int col = 0; col < 3; ++col)
    for (int row = 0; row < 3; ++row) m[static_cast<std::size_t>(col * 4 + row)] = r[row][col] * s[col];
  m[12] = translate_m.x;
  m[13] = translate_m.y;
  m[14] = translate_m.z;
  m[15] = 1.0;
  return m;
}

std::array<double, 5> FingerScript::at(double t_s) const noexcept {
  if (keys.empty()) return {};
  const double first = keys.front().t_s, last = keys.back().t_s;
  double t = std::isfinite(t_s) ? t_s : first;
  if (loop && last > first && t > last) t = first + std::fmod(t - first, last - first);
  if (t <= first) return keys.front().curl;
  if (t >= last) return keys.back().curl;
  const auto next = std::upper_bound(keys.begin(), keys.end(), t, [](double v, const Key& k) { return v < k.t_s; });
  const Key& b = *next;
  const Key& a = *(next - 1);
  const double u = (t - a.t_s) / (b.t_s - a.t_s);
  std::array<double, 5> out{};
  for (std::size_t f = 0; f < out.size(); ++f) out[f] = a.curl[f] + (b.curl[f] - a.curl[f]) * u;
  return out;
}

Vec3 Transform::apply_point(const Vec3& p) const noexcept {
  const auto m = matrix();
  return {m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12], m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13],
          m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14]};
}

Vec3 Transform::apply_normal(const Vec3& n) const noexcept {
  // Inverse transpose of R·S is R·S⁻¹ (R orthonormal).
  const Transform rot_only{{}, rotate_deg, {1.0, 1.0, 1.0}};
  const Vec3 scaled{n.x / scale.x, n.y / scale.y, n.z / scale.z};
  return normalized(rot_only.apply_point(scaled));
}

const char* to_string(EffectType t) noexcept {
  switch (t) {
    case EffectType::spring:
      return "spring";
    case EffectType::viscous:
      return "viscous";
    case EffectType::constant:
      return "constant";
    case EffectType::vibration:
      return "vibration";
    case EffectType::magnet:
      return "magnet";
    case EffectType::stick_slip:
      return "stick_slip";
  }
  return "spring";
}

namespace {

using nlohmann::json;

// Bounds of the movement keys (docs/physics.md, "Scene keys").
constexpr std::size_t kMaxKeyframes = 10000;
constexpr double kMaxSpinDegPerS = 36000.0;
constexpr double kMinMassKg = 0.001;
constexpr double kMaxMassKg = 10000.0;

struct ParseError {
  std::string message;
  ErrorCode code = ErrorCode::invalid_argument;
};

// Reads one JSON object, remembering the key path for messages and rejecting unknown keys.
class Reader {
 public:
  Reader(const json& j, std::string path) : j_(j), path_(std::move(path)) {}

  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] std::string child(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  void expect_object(std::initializer_list<const char*> allowed) const {
    if (!j_.is_object()) fail(path_, "expected an object");
    std::set<std::string> ok(allowed.begin(), allowed.end());
    for (const auto& [k, v] : j_.items()) {
      (void)v;
      if (!ok.contains(k)) {
        std::string list;
        for (const auto* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        fail(child(k), "unknown key (allowed here: " + list + ")");
      }
    }
  }
  [[nodiscard]] bool has(const char* key) const { return j_.contains(key); }
  [[nodiscard]] const json& at(const char* key) const { return j_.at(key); }
  [[nodiscard]] const json& at_self() const { return j_; }

  [[noreturn]] static void fail(const std::string& path, const std::string& what,
                                ErrorCode code = ErrorCode::invalid_argument) {
    throw ParseError{(path.empty() ? std::string("(top level)") : path) + ": " + what, code};
  }

  [[nodiscard]] double number(const char* key, double fallback, bool required = false) const {
    if (!has(key)) {
      if (required) fail(child(key), "missing");
      return fallback;
    }
    return number_at(at(key), child(key));
  }
  static double number_at(const json& v, const std::string& path) {
    if (!v.is_number()) fail(path, std::string("expected a number, got ") + v.type_name());
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(path, "not a finite number");
    return d;
  }
  [[nodiscard]] int integer(const char* key, int fallback) const {
    if (!has(key)) return fallback;
    const auto& v = at(key);
    if (!v.is_number_integer()) fail(child(key), std::string("expected an integer, got ") + v.type_name());
    const auto i = v.get<long long>();
    if (i < -1'000'000'000LL || i > 1'000'000'000LL) fail(child(key), "integer out of range");
    return static_cast<int>(i);
  }
  [[nodiscard]] bool boolean(const char* key, bool fallback) const {
    if (!has(key)) return fallback;
    if (!at(key).is_boolean()) fail(child(key), std::string("expected true or false, got ") + at(key).type_name());
    return at(key).get<bool>();
  }
  [[nodiscard]] std::string string(const char* key, const std::string& fallback, bool required = false) const {
    if (!has(key)) {
      if (required) fail(child(key), "missing");
      return fallback;
    }
    if (!at(key).is_string()) fail(child(key), std::string("expected a string, got ") + at(key).type_name());
    return at(key).get<std::string>();
  }
  template <std::size_t N>
  [[nodiscard]] std::array<double, N> numbers(const char* key, std::array<double, N> fallback) const {
    if (!has(key)) return fallback;
    const auto& v = at(key);
    const std::string p = child(key);
    if (!v.is_array() || v.size() != N) fail(p, "expected an array of " + std::to_string(N) + " numbers");
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) out[i] = number_at(v[i], p + "[" + std::to_string(i) + "]");
    return out;
  }
  [[nodiscard]] Vec3 vec3(const char* key, Vec3 fallback) const {
    const auto a = numbers<3>(key, {fallback.x, fallback.y, fallback.z});
    return {a[0], a[1], a[2]};
  }
  [[nodiscard]] Rgb rgb(const char* key, Rgb fallback) const {
    const auto a = numbers<3>(key, {fallback.r, fallback.g, fallback.b});
    for (std::size_t i = 0; i < 3; ++i)
      if (a[i] < 0.0) fail(child(key) + "[" + std::to_string(i) + "]", "colour components must be >= 0");
    return {a[0], a[1], a[2]};
  }

 private:
  const json& j_;
  std::string path_;
};

void require(bool cond, const std::string& path, const std::string& what) {
  if (!cond) Reader::fail(path, what);
}

Camera read_camera(const Reader& r) {
  r.expect_object({"position", "target", "up", "fov_y_deg", "near", "far"});
  Camera c;
  c.position = r.vec3("position", c.position);
  c.target = r.vec3("target", c.target);
  c.up = r.vec3("up", c.up);
  c.fov_y_deg = r.number("fov_y_deg", c.fov_y_deg);
  c.near_m = r.number("near", c.near_m);
  c.far_m = r.number("far", c.far_m);
  require(c.fov_y_deg > 0.0 && c.fov_y_deg < 180.0, r.child("fov_y_deg"), "must be in (0, 180)");
  require(c.near_m > 0.0, r.child("near"), "must be > 0");
  require(c.far_m > c.near_m, r.child("far"), "must be greater than near");
  require(norm(c.position - c.target) > 0.0, r.path(), "position and target must differ");
  require(norm(cross(c.target - c.position, c.up)) > 0.0, r.child("up"), "must not be parallel to the view direction");
  return c;
}

Light read_light(const Reader& r) {
  r.expect_object(
      {"type", "position", "direction", "intensity", "attenuation", "inner_cone_deg", "outer_cone_deg", "shadows"});
  Light l;
  const std::string type = r.string("type", "", true);
  if (type == "point") {
    l.type = LightType::point;
    require(!r.has("direction"), r.child("direction"),
            "a point light has no direction (did you mean type \"directional\" or \"spot\"?)");
    l.position = r.vec3("position", l.position);
  } else if (type == "directional") {
    l.type = LightType::directional;
    require(!r.has("position"), r.child("position"), "a directional light has no position");
    l.direction = r.vec3("direction", l.direction);
    require(norm(l.direction) > 0.0, r.child("direction"), "must not be the zero vector");
    require(!r.has("attenuation"), r.child("attenuation"), "a directional light has no attenuation");
  } else if (type == "spot") {
    l.type = LightType::spot;
    l.position = r.vec3("position", l.position);
    l.direction = r.vec3("direction", l.direction);
    require(norm(l.direction) > 0.0, r.child("direction"), "must not be the zero vector");
    l.inner_cone_deg = r.number("inner_cone_deg", l.inner_cone_deg);
    l.outer_cone_deg = r.number("outer_cone_deg", l.outer_cone_deg);
    require(l.outer_cone_deg > 0.0 && l.outer_cone_deg < 90.0, r.child("outer_cone_deg"), "must be in (0, 90)");
    require(l.inner_cone_deg >= 0.0 && l.inner_cone_deg <= l.outer_cone_deg, r.child("inner_cone_deg"),
            "must be in [0, outer_cone_deg]");
  } else {
    Reader::fail(r.child("type"), "expected \"point\", \"directional\" or \"spot\", got \"" + type + "\"");
  }
  if (l.type != LightType::spot)
    for (const char* k : {"inner_cone_deg", "outer_cone_deg"})
      require(!r.has(k), r.child(k), "only a spot light has cone angles");
  l.intensity = r.rgb("intensity", l.intensity);
  l.attenuation = r.numbers<3>("attenuation", l.attenuation);
  for (std::size_t i = 0; i < 3; ++i)
    require(l.attenuation[i] >= 0.0, r.child("attenuation") + "[" + std::to_string(i) + "]", "must be >= 0");
  require(l.attenuation[0] + l.attenuation[1] + l.attenuation[2] > 0.0, r.child("attenuation"),
          "at least one coefficient must be > 0");
  l.shadows = r.boolean("shadows", l.shadows);
  return l;
}

BuiltinShape read_builtin(const Reader& r) {
  BuiltinShape s;
  s.kind = r.string("builtin", "", true);
  if (s.kind == "torus") {
    r.expect_object({"builtin", "ring_radius", "tube_radius", "ring_segments", "tube_segments"});
    s.ring_radius_m = r.number("ring_radius", s.ring_radius_m);
    s.tube_radius_m = r.number("tube_radius", s.tube_radius_m);
    s.ring_segments = r.integer("ring_segments", s.ring_segments);
    s.tube_segments = r.integer("tube_segments", s.tube_segments);
  } else if (s.kind == "sphere") {
    r.expect_object({"builtin", "radius", "segments", "rings"});
    s.radius_m = r.number("radius", s.radius_m);
    s.segments = r.integer("segments", s.segments);
    s.rings = r.integer("rings", s.rings);
  } else if (s.kind == "box") {
    r.expect_object({"builtin", "size"});
    s.size_m = r.numbers<3>("size", s.size_m);
  } else if (s.kind == "plane") {
    r.expect_object({"builtin", "size"});
    const auto xz = r.numbers<2>("size", {1.0, 1.0});
    s.size_m = {xz[0], 1.0, xz[1]};
  } else if (s.kind == "plate") {
    r.expect_object({"builtin", "size", "thickness"});
    const auto xz = r.numbers<2>("size", {0.1, 0.1});
    s.size_m = {xz[0], 1.0, xz[1]};
    s.thickness_m = r.number("thickness", s.thickness_m);
  } else {
    Reader::fail(r.child("builtin"),
                 "unknown built-in shape \"" + s.kind + "\" (expected torus, sphere, box, plane or plate)");
  }
  return s;
}

Vec3 unit_axis(const Reader& r) {
  const Vec3 axis = r.vec3("axis", {0.0, 1.0, 0.0});
  require(norm(axis) > 1e-12, r.child("axis"), "must not be the zero vector");
  return normalized(axis);
}

/// The `keys` array of a keyframed motion or path: 1..kMaxKeyframes objects with the keys
/// `allowed`, each read by `read_key` (which sets everything but t), t >= 0 and increasing.
template <class ReadKey>
void read_keys(const Reader& r, std::initializer_list<const char*> allowed, const char* what, Motion& m,
               ReadKey read_key) {
  require(r.has("keys"), r.child("keys"), "missing");
  const auto& keys = r.at("keys");
  const std::string kp = r.child("keys");
  require(keys.is_array() && !keys.empty(), kp, "expected a non-empty array of keys");
  require(keys.size() <= kMaxKeyframes, kp,
          std::to_string(keys.size()) + " keys, more than the " + std::to_string(kMaxKeyframes) + " a " + what +
              " may have");
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const Reader k(keys[i], kp + "[" + std::to_string(i) + "]");
    k.expect_object(allowed);
    Keyframe key;
    key.t_s = k.number("t", 0.0, true);
    read_key(k, key);
    require(key.t_s >= 0.0, k.child("t"), "must be >= 0");
    if (i > 0) require(key.t_s > m.keys.back().t_s, k.child("t"), "must be greater than the previous key's t");
    m.keys.push_back(key);
  }
  if (m.loop) require(m.keys.size() >= 2, kp, std::string("a looping ") + what + " needs at least two keys");
}

void read_keyframes(const Reader& r, Motion& m) {
  r.expect_object({"type", "loop", "keys"});
  m.loop = r.boolean("loop", false);
  read_keys(r, {"t", "translate", "rotate_deg"}, "motion", m, [](const Reader& k, Keyframe& key) {
    key.translate_m = k.vec3("translate", {});
    key.rotate_deg = k.vec3("rotate_deg", {});
    key.rotation = from_euler_deg(key.rotate_deg);
  });
  if (m.loop) {
    const Keyframe& a = m.keys.front();
    const Keyframe& b = m.keys.back();
    const double turn = std::abs(a.rotation.w * b.rotation.w + a.rotation.x * b.rotation.x +
                                 a.rotation.y * b.rotation.y + a.rotation.z * b.rotation.z);
    require(norm(a.translate_m - b.translate_m) <= 1e-9 && turn >= 1.0 - 1e-12,
            r.child("keys") + "[" + std::to_string(m.keys.size() - 1) + "]",
            "a looping motion must end where it starts (the last key's pose equal to the first's), or the object "
            "jumps");
  }
}

/// devices.sim_hand: {"loop", "keys": [{"t", "position"}]}, a keyframed path of positions.
Motion read_sim_hand(const Reader& r) {
  if (!r.at_self().is_object()) Reader::fail(r.path(), "expected an object");
  r.expect_object({"loop", "keys"});
  Motion m;
  m.type = MotionType::keyframes;
  m.loop = r.boolean("loop", false);
  read_keys(r, {"t", "position"}, "path", m, [](const Reader& k, Keyframe& key) {
    require(k.has("position"), k.child("position"), "missing");
    key.translate_m = k.vec3("position", {});
  });
  if (m.loop) {
    require(norm(m.keys.front().translate_m - m.keys.back().translate_m) <= 1e-9,
            r.child("keys") + "[" + std::to_string(m.keys.size() - 1) + "]",
            "a looping path must end where it starts, or the hand jumps");
  }
  return m;
}

/// devices.sim_glove: {"loop", "keys": [{"t", "curl": [thumb, index, middle, ring, pinky]}]}.
FingerScript read_sim_glove(const Reader& r) {
  if (!r.at_self().is_object()) Reader::fail(r.path(), "expected an object");
  r.expect_object({"loop", "keys"});
  Motion times;  // the keys' times, checked as every keyframed list is
  times.loop = r.boolean("loop", false);
  FingerScript script;
  script.loop = times.loop;
  read_keys(r, {"t", "curl"}, "script", times, [&script](const Reader& k, Keyframe& key) {
    require(k.has("curl"), k.child("curl"), "missing");
    const auto& c = k.at("curl");
    require(c.is_array() && c.size() == 5, k.child("curl"), "expected 5 numbers (thumb, index, middle, ring, pinky)");
    FingerScript::Key out;
    out.t_s = k.number("t", 0.0, true);
    for (std::size_t f = 0; f < 5; ++f) {
      const std::string at = k.child("curl") + "[" + std::to_string(f) + "]";
      require(c[f].is_number() && std::isfinite(c[f].get<double>()), at, "expected a number");
      out.curl[f] = c[f].get<double>();
      require(out.curl[f] >= 0.0 && out.curl[f] <= 1.0, at, "must be in [0, 1]");
    }
    script.keys.push_back(out);
    (void)key;
  });
  if (script.loop) {
    require(script.keys.front().curl == script.keys.back().curl,
            r.child("keys") + "[" + std::to_string(script.keys.size() - 1) + "]",
            "a looping script must end where it starts, or the fingers jump");
  }
  return script;
}

Motion read_motion(const Reader& r) {
  if (!r.at_self().is_object()) Reader::fail(r.path(), "expected an object");
  Motion m;
  const std::string type = r.string("type", "", true);
  if (type == "spin") {
    r.expect_object({"type", "axis", "deg_per_s"});
    m.type = MotionType::spin;
    m.axis = unit_axis(r);
    m.deg_per_s = r.number("deg_per_s", 0.0, true);
    require(std::abs(m.deg_per_s) <= kMaxSpinDegPerS, r.child("deg_per_s"),
            "must be within ±" + std::to_string(static_cast<int>(kMaxSpinDegPerS)) + " (100 turns a second)");
  } else if (type == "oscillate") {
    r.expect_object({"type", "axis", "amplitude_m", "hz"});
    m.type = MotionType::oscillate;
    m.axis = unit_axis(r);
    m.amplitude_m = r.number("amplitude_m", 0.0, true);
    m.hz = r.number("hz", 0.0, true);
    require(m.amplitude_m >= 0.0 && m.amplitude_m <= 10.0, r.child("amplitude_m"), "must be in [0, 10]");
    require(m.hz > 0.0 && m.hz <= 100.0, r.child("hz"), "must be in (0, 100]");
  } else if (type == "keyframes") {
    m.type = MotionType::keyframes;
    read_keyframes(r, m);
  } else {
    Reader::fail(r.child("type"), "expected \"spin\", \"oscillate\" or \"keyframes\", got \"" + type + "\"");
  }
  return m;
}

Dynamics read_dynamics(const Reader& r) {
  r.expect_object({"mass_kg", "restitution", "friction", "shape"});
  Dynamics d;
  const std::string shape = r.string("shape", "", true);
  if (shape == "box") {
    d.shape = BodyShape::box;
  } else if (shape == "sphere") {
    d.shape = BodyShape::sphere;
  } else if (shape == "convex_hull") {
    d.shape = BodyShape::convex_hull;
  } else if (shape == "mesh") {
    d.shape = BodyShape::mesh;
  } else {
    Reader::fail(r.child("shape"), "expected \"box\", \"sphere\", \"convex_hull\" or \"mesh\", got \"" + shape + "\"");
  }
  d.mass_kg = r.number("mass_kg", 0.0, d.shape != BodyShape::mesh);
  d.restitution = r.number("restitution", d.restitution);
  d.friction = r.number("friction", d.friction);
  if (d.shape == BodyShape::mesh) {
    require(d.mass_kg == 0.0, r.child("mass_kg"),
            "a mesh shape is static only (a collider for other bodies): its mass must be 0 or absent");
  } else {
    require(d.mass_kg >= kMinMassKg && d.mass_kg <= kMaxMassKg, r.child("mass_kg"),
            "must be in [0.001, 10000] (kg) for a moving body");
  }
  require(d.restitution >= 0.0 && d.restitution <= 1.0, r.child("restitution"), "must be in [0, 1]");
  require(d.friction >= 0.0 && d.friction <= 10.0, r.child("friction"), "must be in [0, 10]");
  return d;
}

/// `motion`, `dynamics` and `graspable`, and how they go together.
void read_movement(const Reader& r, SceneObject& o) {
  if (r.has("motion")) o.motion = read_motion(Reader(r.at("motion"), r.child("motion")));
  if (r.has("dynamics")) o.dynamics = read_dynamics(Reader(r.at("dynamics"), r.child("dynamics")));
  o.graspable = r.boolean("graspable", false);
  require(!(o.motion && o.dynamics), r.child("dynamics"),
          "an object with a motion is kinematic (it moves on its own); dynamics is for bodies the physics moves");
  require(!o.graspable || (o.dynamics && o.dynamics->mass_kg > 0.0), r.child("graspable"),
          "only a rigid body with a mass can be grasped (give the object dynamics with mass_kg)");
}

// The highest vibration frequency: half the 1 kHz haptic rate (above it the tick samples an alias).
constexpr double kMaxVibrationHz = 500.0;

Vec3 unit_vec3(const Reader& r, const char* key, Vec3 fallback) {
  const Vec3 v = r.vec3(key, fallback);
  require(norm(v) > 0.0, r.child(key), "must not be the zero vector");
  return normalized(v);
}

double positive(const Reader& r, const char* key, bool required, double fallback = 0.0) {
  const double v = r.number(key, fallback, required);
  if (required || r.has(key)) require(v > 0.0, r.child(key), "must be > 0");
  return v;
}

// One effect; `object` is the touchable object it belongs to (nullptr: scene-level).
HapticEffect read_effect(const Reader& r, const HapticMaterial* object) {
  const std::string type = r.string("type", "", true);
  HapticEffect e;
  constexpr double kNoClamp = std::numeric_limits<double>::infinity();
  if (type == "spring") {
    r.expect_object({"type", "point", "axis", "stiffness", "max_force"});
    e.type = EffectType::spring;
    require(r.has("point"), r.child("point"), "missing");
    e.point_m = r.vec3("point", {});
    if (r.has("axis")) e.axis = unit_vec3(r, "axis", {});
    e.stiffness_n_per_m = r.number("stiffness", 0.0, true);
    require(e.stiffness_n_per_m >= 0.0, r.child("stiffness"), "must be >= 0");
    e.max_force_n = positive(r, "max_force", false, kNoClamp);
  } else if (type == "viscous") {
    r.expect_object({"type", "damping", "max_force"});
    e.type = EffectType::viscous;
    e.damping_n_s_per_m = r.number("damping", 0.0, true);
    require(e.damping_n_s_per_m >= 0.0, r.child("damping"), "must be >= 0");
    e.max_force_n = positive(r, "max_force", false, kNoClamp);
  } else if (type == "constant") {
    r.expect_object({"type", "force"});
    e.type = EffectType::constant;
    require(r.has("force"), r.child("force"), "missing");
    e.force_n = r.vec3("force", {});
  } else if (type == "vibration") {
    r.expect_object({"type", "frequency", "amplitude", "direction"});
    e.type = EffectType::vibration;
    e.frequency_hz = positive(r, "frequency", true);
    require(e.frequency_hz <= kMaxVibrationHz, r.child("frequency"),
            "must be at most 500 Hz (half the 1 kHz haptic rate)");
    e.amplitude_n = r.number("amplitude", 0.0, true);
    require(e.amplitude_n >= 0.0, r.child("amplitude"), "must be >= 0");
    e.direction = unit_vec3(r, "direction", e.direction);
  } else if (type == "magnet" || type == "stick_slip") {
    require(object != nullptr, r.child("type"),
            "\"" + type + "\" acts at an object's surface: put it in that object's effects");
    if (type == "magnet") {
      r.expect_object({"type", "max_force", "distance", "stiffness"});
      e.type = EffectType::magnet;
      e.max_force_n = positive(r, "max_force", true);
      e.distance_m = positive(r, "distance", true);
      e.stiffness_n_per_m = positive(r, "stiffness", false, object->stiffness_n_per_m);
      require(e.stiffness_n_per_m > 0.0, r.child("stiffness"), "missing, and the object's haptic stiffness is 0");
      require(e.max_force_n / e.stiffness_n_per_m < e.distance_m, r.child("distance"),
              "must exceed max_force / stiffness (where the pull peaks)");
    } else {
      r.expect_object({"type", "stiffness", "max_force"});
      e.type = EffectType::stick_slip;
      e.stiffness_n_per_m = positive(r, "stiffness", true);
      e.max_force_n = positive(r, "max_force", true);
    }
  } else {
    Reader::fail(r.child("type"),
                 "expected spring, viscous, constant, vibration, magnet or stick_slip, got \"" + type + "\"");
  }
  return e;
}

// The `effects` array under `r` (absent: none); `object` as in read_effect.
std::vector<HapticEffect> read_effects(const Reader& r, const HapticMaterial* object) {
  std::vector<HapticEffect> out;
  if (!r.has("effects")) return out;
  const auto& list = r.at("effects");
  const std::string path = r.child("effects");
  require(list.is_array(), path, "expected an array");
  if (list.size() > kMaxHapticEffects) {
    Reader::fail(path,
                 std::to_string(list.size()) + " effects, more than the " + std::to_string(kMaxHapticEffects) +
                     " a scene may have",
                 ErrorCode::out_of_range);
  }
  for (std::size_t i = 0; i < list.size(); ++i)
    out.push_back(read_effect(Reader(list[i], path + "[" + std::to_string(i) + "]"), object));
  return out;
}

SceneObject read_object(const Reader& r, const std::filesystem::path& base_dir, std::vector<std::string>& warnings) {
  r.expect_object({"name", "mesh", "transform", "material", "haptic", "motion", "dynamics", "graspable", "effects"});
  SceneObject o;
  o.name = r.string("name", "");
  require(r.has("mesh"), r.child("mesh"), "missing");
  const Reader mr(r.at("mesh"), r.child("mesh"));
  if (!r.at("mesh").is_object()) Reader::fail(mr.path(), "expected an object");
  if (mr.has("file")) {
    mr.expect_object({"file", "units"});
    const std::string f = mr.string("file", "", true);
    const std::string units = mr.string("units", "m");
    const auto to_m = length_unit_to_m(units);
    require(to_m.has_value(), mr.child("units"), "expected \"m\", \"cm\" or \"mm\", got \"" + units + "\"");
    std::filesystem::path p(f);
    if (p.is_relative()) p = base_dir / p;
    o.mesh_source.file = p;
    auto mesh = load_mesh(p);
    if (!mesh) Reader::fail(mr.child("file"), mesh.error().message, mesh.error().code);
    o.mesh = std::move(mesh).value();
    if (*to_m != 1.0) scale_positions(o.mesh, *to_m);
    if (o.mesh.inverted_triangles > 0) {
      warnings.push_back(mr.child("file") + ": " + p.string() + ": " + std::to_string(o.mesh.inverted_triangles) +
                         " of " + std::to_string(o.mesh.triangle_count()) +
                         " triangles are wound clockwise (inverted): they face inward, render unlit and push the "
                         "wrong way");
    }
  } else if (mr.has("builtin")) {
    o.mesh_source.builtin = read_builtin(mr);
    auto mesh = make_builtin(*o.mesh_source.builtin);
    if (!mesh) Reader::fail(mr.path(), mesh.error().message, mesh.error().code);
    o.mesh = std::move(mesh).value();
  } else {
    Reader::fail(mr.path(), "expected {\"file\": …} or {\"builtin\": …}");
  }
  if (r.has("transform")) {
    const Reader tr(r.at("transform"), r.child("transform"));
    tr.expect_object({"translate", "rotate_deg", "scale"});
    o.transform.translate_m = tr.vec3("translate", {});
    o.transform.rotate_deg = tr.vec3("rotate_deg", {});
    if (tr.has("scale") && tr.at("scale").is_number()) {
      const double s = Reader::number_at(tr.at("scale"), tr.child("scale"));
      o.transform.scale = {s, s, s};
    } else {
      o.transform.scale = tr.vec3("scale", {1, 1, 1});
    }
    const Vec3 s = o.transform.scale;
    require(s.x != 0.0 && s.y != 0.0 && s.z != 0.0, tr.child("scale"), "must not be zero");
    // A mirroring scale (negative determinant) turns counter-clockwise triangles clockwise in the
    // world: reversing them in object space keeps the object lit and its surfaces pushing outward.
    if (s.x * s.y * s.z < 0.0) flip_winding(o.mesh);
  }
  if (r.has("material")) {
    const Reader m(r.at("material"), r.child("material"));
    m.expect_object({"ka", "kd", "ks", "shininess"});
    Material mat;
    if (const auto& fm = o.mesh.material) mat = Material{fm->ka, fm->kd, fm->ks, fm->shininess};  // the file's (glTF)
    mat.ka = m.rgb("ka", mat.ka);
    mat.kd = m.rgb("kd", mat.kd);
    mat.ks = m.rgb("ks", mat.ks);
    mat.shininess = m.number("shininess", mat.shininess);
    require(mat.shininess >= 0.0, m.child("shininess"), "must be >= 0");
    o.material = mat;
  }
  if (r.has("haptic")) {
    const Reader h(r.at("haptic"), r.child("haptic"));
    h.expect_object({"stiffness", "damping", "static_friction", "dynamic_friction", "force_shading"});
    HapticMaterial hm;
    hm.stiffness_n_per_m = h.number("stiffness", hm.stiffness_n_per_m);
    hm.damping_n_s_per_m = h.number("damping", hm.damping_n_s_per_m);
    hm.static_friction = h.number("static_friction", hm.static_friction);
    hm.dynamic_friction = h.number("dynamic_friction", hm.dynamic_friction);
    hm.force_shading = h.boolean("force_shading", hm.force_shading);
    require(hm.stiffness_n_per_m >= 0.0, h.child("stiffness"), "must be >= 0");
    require(hm.damping_n_s_per_m >= 0.0, h.child("damping"), "must be >= 0");
    require(hm.static_friction >= 0.0, h.child("static_friction"), "must be >= 0");
    require(hm.dynamic_friction >= 0.0, h.child("dynamic_friction"), "must be >= 0");
    require(hm.dynamic_friction <= hm.static_friction || hm.static_friction == 0.0, h.child("dynamic_friction"),
            "must not exceed static_friction");
    o.haptic = hm;
  }
  read_movement(r, o);
  if (r.has("effects")) {
    require(o.haptic.has_value(), r.child("effects"), "effects act through touch: the object needs a haptic block");
    o.effects = read_effects(r, &*o.haptic);
  }
  return o;
}

// Each shader keeps every light in uniforms; past this a GL driver refuses to link them.
constexpr std::size_t kMaxLights = 32;

Scene read_scene(const json& j, const std::filesystem::path& base_dir) {
  const Reader r(j, "");
  r.expect_object(
      {"camera", "ambient", "fog", "lights", "shading", "haptics", "objects", "devices", "gravity", "effects"});
  Scene s;
  if (r.has("devices")) {
    const Reader d(r.at("devices"), "devices");
    d.expect_object({"force", "glove", "sim_hand", "sim_glove"});
    s.devices.force = d.string("force", "");
    s.devices.glove = d.string("glove", "");
    if (d.has("sim_hand")) s.devices.sim_hand = read_sim_hand(Reader(d.at("sim_hand"), d.child("sim_hand")));
    if (d.has("sim_glove")) s.devices.sim_glove = read_sim_glove(Reader(d.at("sim_glove"), d.child("sim_glove")));
    const auto& fo = s.devices.force;
    require(fo.empty() || fo == "sim" || fo == "falcon" || (fo.rfind("evdev:", 0) == 0 && fo.size() > 6),
            "devices.force", "expected \"sim\", \"falcon\" or \"evdev:PATH\", got \"" + fo + "\"");
    const auto& gl = s.devices.glove;
    require(gl.empty() || gl == "none" || gl == "sim" || gl == "sim-opengloves" || gl == "5dt" || gl == "opengloves" ||
                (gl.rfind("opengloves:", 0) == 0 && gl.size() > 11) || gl.rfind("opengloves,", 0) == 0,
            "devices.glove",
            "expected \"none\", \"sim\", \"sim-opengloves\", \"5dt\", \"opengloves\", \"opengloves:TTY\" or either "
            "with \",max=N\", got \"" +
                gl + "\"");
  }
  if (r.has("camera")) s.camera = read_camera(Reader(r.at("camera"), "camera"));
  s.ambient = r.rgb("ambient", s.ambient);
  if (r.has("fog")) {
    const Reader f(r.at("fog"), "fog");
    f.expect_object({"color", "start", "end"});
    Fog fog;
    fog.color = f.rgb("color", fog.color);
    fog.start_m = f.number("start", fog.start_m);
    fog.end_m = f.number("end", fog.end_m);
    require(fog.end_m >= fog.start_m, "fog.end", "must be >= fog.start");
    s.fog = fog;
  }
  if (r.has("lights")) {
    const auto& lights = r.at("lights");
    require(lights.is_array(), "lights", "expected an array");
    require(
        lights.size() <= kMaxLights, "lights",
        std::to_string(lights.size()) + " lights, more than the " + std::to_string(kMaxLights) + " a scene may have");
    for (std::size_t i = 0; i < lights.size(); ++i)
      s.lights.push_back(read_light(Reader(lights[i], "lights[" + std::to_string(i) + "]")));
  }
  if (r.has("shading")) {
    const std::string sh = r.string("shading", "phong");
    const auto parsed = parse_shading(sh);
    require(parsed.has_value(), "shading", "expected wireframe, flat, gouraud or phong, got \"" + sh + "\"");
    s.shading = *parsed;
  }
  if (r.has("haptics")) {
    const Reader h(r.at("haptics"), "haptics");
    h.expect_object({"proxy_radius"});
    s.haptics.proxy_radius_m = h.number("proxy_radius", s.haptics.proxy_radius_m);
    require(s.haptics.proxy_radius_m >= 0.0, "haptics.proxy_radius", "must be >= 0");
  }
  s.gravity_m_per_s2 = r.vec3("gravity", s.gravity_m_per_s2);
  if (r.has("objects")) {
    const auto& objects = r.at("objects");
    require(objects.is_array(), "objects", "expected an array");
    std::size_t moving = 0;
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const std::string where = "objects[" + std::to_string(i) + "]";
      s.objects.push_back(read_object(Reader(objects[i], where), base_dir, s.warnings));
      if (s.objects.back().name.empty()) s.objects.back().name = "object" + std::to_string(i);
      if (s.objects.back().moves() && ++moving > kMaxMovingObjects) {
        Reader::fail(
            where,
            "more than " + std::to_string(kMaxMovingObjects) + " moving objects (motion or dynamics with a mass)",
            ErrorCode::out_of_range);
      }
    }
  }
  s.effects = read_effects(r, nullptr);
  std::size_t effect_count = s.effects.size();
  for (const SceneObject& o : s.objects) effect_count += o.effects.size();
  if (effect_count > kMaxHapticEffects) {
    Reader::fail("effects",
                 std::to_string(effect_count) + " effects in the scene and its objects, more than the " +
                     std::to_string(kMaxHapticEffects) + " a scene may have",
                 ErrorCode::out_of_range);
  }
  return s;
}

// Rejects a key given twice in one object (nlohmann keeps the last silently), naming its path.
class DuplicateKeyCheck {
 public:
  bool operator()(int /*depth*/, json::parse_event_t event, const json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        frames_.push_back({event == json::parse_event_t::object_start, child_label(), {}, {}, 0});
        break;
      case json::parse_event_t::key: {
        Frame& top = frames_.back();
        top.key = parsed.get<std::string>();
        if (!top.keys.insert(top.key).second) Reader::fail(path_to(top.key), "key appears twice in one object");
        break;
      }
      case json::parse_event_t::value:
        if (!frames_.empty() && !frames_.back().object) ++frames_.back().index;
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        frames_.pop_back();
        if (!frames_.empty() && !frames_.back().object) ++frames_.back().index;
        break;
    }
    return true;
  }

 private:
  struct Frame {
    bool object = false;
    std::string label;  // how the parent names this value: "key" or "[i]"; empty at the top
    std::set<std::string> keys;
    std::string key;        // the key being read (objects)
    std::size_t index = 0;  // the element being read (arrays)
  };
  [[nodiscard]] std::string child_label() const {
    if (frames_.empty()) return {};
    const Frame& top = frames_.back();
    return top.object ? top.key : "[" + std::to_string(top.index) + "]";
  }
  [[nodiscard]] std::string path_to(const std::string& key) const {
    std::string p;
    for (const Frame& f : frames_) {
      if (f.label.empty()) continue;
      p += (p.empty() || f.label.front() == '[') ? f.label : "." + f.label;
    }
    return p.empty() ? key : p + "." + key;
  }
  std::vector<Frame> frames_;
};

}  // namespace

Result<Scene> parse_scene(const std::string& json_text, const std::filesystem::path& base_dir,
                          const std::string& origin) {
  json j;
  try {
    j = json::parse(json_text, DuplicateKeyCheck{});
  } catch (const json::exception& e) {  // parse_error, or out_of_range for a number that overflows
    return Error{origin + ": not valid JSON: " + e.what(), ErrorCode::invalid_argument};
  } catch (const ParseError& e) {
    return Error{origin + ": " + e.message, e.code};
  }
  try {
    return read_scene(j, base_dir);
  } catch (const ParseError& e) {
    return Error{origin + ": " + e.message, e.code};
  } catch (const json::exception& e) {
    return Error{origin + ": " + e.what(), ErrorCode::invalid_argument};
  }
}

Result<Scene> load_scene(const std::filesystem::path& path) {
  auto text = read_input_file(path, InputKind::scene);
  if (!text) return text.error();
  return parse_scene(*text, path.parent_path(), path.string());
}

Scene demo_scene() {
  Scene s;
  s.camera.position = {0.0, 0.12, 0.35};
  s.camera.target = {0.0, 0.02, 0.0};
  s.camera.near_m = 0.01;
  s.camera.far_m = 5.0;
  s.ambient = {0.1, 0.1, 0.1};
  // The floor reaches past the fog's end, so it fades into the dark background instead of ending at an edge.
  s.fog = Fog{{0.04, 0.045, 0.06}, 0.45, 0.8};
  Light key;
  key.type = LightType::point;
  key.position = {0.3, 0.5, 0.4};
  key.intensity = {1.0, 1.0, 1.0};
  s.lights.push_back(key);
  Light fill;
  fill.type = LightType::directional;
  fill.direction = {0.5, -1.0, -0.3};
  fill.intensity = {0.3, 0.3, 0.35};
  s.lights.push_back(fill);
  s.shading = Shading::phong;
  s.haptics.proxy_radius_m = 0.002;

  SceneObject floor;
  floor.name = "floor";
  floor.mesh_source.builtin = BuiltinShape{.kind = "plane", .size_m = {1.2, 1.0, 1.2}};
  floor.mesh = make_plane(1.2, 1.2);
  floor.transform.translate_m = {0.0, -0.03, 0.0};
  floor.material = Material{{0.6, 0.6, 0.6}, {0.5, 0.5, 0.55}, {0.0, 0.0, 0.0}, 1.0};
  floor.haptic = HapticMaterial{600.0, 0.5, 0.3, 0.2, false};
  s.objects.push_back(std::move(floor));

  SceneObject ball;
  ball.name = "sphere";
  ball.mesh_source.builtin = BuiltinShape{.kind = "sphere", .radius_m = 0.04, .segments = 48, .rings = 24};
  ball.mesh = make_sphere(0.04, 48, 24);
  ball.transform.translate_m = {0.0, 0.01, 0.0};
  ball.material = Material{{0.9, 0.2, 0.2}, {0.8, 0.15, 0.15}, {0.8, 0.8, 0.8}, 48.0};
  ball.haptic = HapticMaterial{800.0, 1.0, 0.2, 0.1, true};
  s.objects.push_back(std::move(ball));
  return s;
}

}  // namespace tactus
