// The scene file (DESIGN.md's contract) parsed into plain types. Unknown keys, wrong types, NaN and
// missing files are errors naming the key path ("objects[1].material.kd[2]").
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tactus/core/mesh.hpp"
#include "tactus/core/motion.hpp"
#include "tactus/core/result.hpp"
#include "tactus/core/vec.hpp"

namespace tactus {

struct Camera {
  Vec3 position{0.0, 0.3, 1.0};
  Vec3 target{0.0, 0.0, 0.0};
  Vec3 up{0.0, 1.0, 0.0};
  double fov_y_deg = 60.0;
  double near_m = 0.01;
  double far_m = 10.0;
};

struct Fog {
  Rgb color{0.5, 0.5, 0.5};
  double start_m = 1.0;
  double end_m = 5.0;
};

enum class LightType { point, directional, spot };

struct Light {
  LightType type = LightType::point;
  Vec3 position{1.0, 1.0, 1.0};    // point, spot
  Vec3 direction{0.0, -1.0, 0.0};  // directional, spot: the direction light travels (spot: the cone's axis)
  Rgb intensity{1.0, 1.0, 1.0};
  std::array<double, 3> attenuation{1.0, 0.0, 0.0};  // f(d) = min(1, 1/(c0 + c1 d + c2 d²)); point, spot
  // Spot: half-angles from the axis. Full intensity within inner, none beyond outer, smoothstep of
  // the cosine between (a step at outer when they are equal). 0 <= inner <= outer < 90.
  double inner_cone_deg = 20.0;
  double outer_cone_deg = 30.0;
  // Whether the light casts shadows (renderers draw them only where an object can occlude another).
  bool shadows = true;
};

enum class Shading { wireframe, flat, gouraud, phong };
[[nodiscard]] const char* to_string(Shading s) noexcept;
[[nodiscard]] std::optional<Shading> parse_shading(const std::string& s) noexcept;

struct Material {
  Rgb ka{1.0, 1.0, 1.0};
  Rgb kd{0.8, 0.8, 0.8};
  Rgb ks{0.0, 0.0, 0.0};
  double shininess = 32.0;
};

struct HapticMaterial {
  double stiffness_n_per_m = 800.0;
  double damping_n_s_per_m = 0.0;
  double static_friction = 0.0;
  double dynamic_friction = 0.0;
  bool force_shading = false;
};

/// translate, then rotate (degrees about X, then Y, then Z: R = Rz·Ry·Rx), then scale:
/// p_world = T · R · S · p_object.
struct Transform {
  Vec3 translate_m;
  Vec3 rotate_deg;
  Vec3 scale{1.0, 1.0, 1.0};

  /// Column-major 4×4 matrix (OpenGL convention).
  [[nodiscard]] std::array<double, 16> matrix() const noexcept;
  [[nodiscard]] Vec3 apply_point(const Vec3& p) const noexcept;
  /// Transforms a normal by the inverse transpose and renormalises it.
  [[nodiscard]] Vec3 apply_normal(const Vec3& n) const noexcept;
};

struct MeshSource {
  std::filesystem::path file;  // absolute after loading, empty for a built-in
  std::optional<BuiltinShape> builtin;
};

/// Haptic effects (the vocabulary of CHAI3D's effects and OpenHaptics' HL effects), added to the
/// world's force before the safety limiter. Scene-level ones act everywhere; an object's act
/// while the proxy touches that object (the device pressed into it), except `magnet`, which
/// acts within `distance_m` outside its surface. Positions and directions are world-frame.
enum class EffectType { spring, viscous, constant, vibration, magnet, stick_slip };
[[nodiscard]] const char* to_string(EffectType t) noexcept;

/// Most effects a scene may hold, scene-level and per object together (the evaluator is fixed-size).
inline constexpr std::size_t kMaxHapticEffects = 32;

struct HapticEffect {
  EffectType type = EffectType::spring;
  Vec3 point_m;                    // spring: the anchor, or a point of the line
  std::optional<Vec3> axis;        // spring: the line's direction (unit); absent: a spring to the point
  double stiffness_n_per_m = 0.0;  // spring, stick_slip; magnet (0: the object's haptic stiffness)
  double damping_n_s_per_m = 0.0;  // viscous
  Vec3 force_n;                    // constant
  double frequency_hz = 0.0;       // vibration
  double amplitude_n = 0.0;        // vibration: peak force
  Vec3 direction{0.0, 1.0, 0.0};   // vibration (unit)
  double distance_m = 0.0;         // magnet: reach outside the surface
  /// spring, viscous: the force's magnitude is clamped to it (infinite: no clamp); magnet: the
  /// peak pull; stick_slip: the force at which the anchor slips.
  double max_force_n = 0.0;
};

struct SceneObject {
  std::string name;
  MeshSource mesh_source;
  Mesh mesh;  // loaded, object space
  Transform transform;
  std::optional<Material> material;      // absent: not drawn
  std::optional<HapticMaterial> haptic;  // absent: not touchable
  std::optional<Motion> motion;          // kinematic: moves on its own (tactus/core/motion.hpp)
  std::optional<Dynamics> dynamics;      // a rigid body of the physics world
  bool graspable = false;                // the glove's hand can pick it up (needs dynamics with a mass)

  /// Moves during a session: a motion, or a rigid body with a mass.
  [[nodiscard]] bool moves() const noexcept { return motion.has_value() || (dynamics && dynamics->mass_kg > 0.0); }
  /// The transform's rotation and translation (its scale is applied before them).
  [[nodiscard]] RigidPose base_pose() const noexcept {
    return {from_euler_deg(transform.rotate_deg), transform.translate_m};
  }
  std::vector<HapticEffect> effects;  // only on touchable objects
};

struct HapticsConfig {
  double proxy_radius_m = 0.002;
};

/// Extension of the contract: which devices drive the scene. The command line overrides them.
/// A simulated glove's scripted fingers: each key the curl 0..1 of thumb..pinky at t_s (seconds
/// from the session's first tick); linear between keys, held before the first and after the last,
/// or with `loop` repeated with the period last.t − first.t (the last key must equal the first).
struct FingerScript {
  struct Key {
    double t_s = 0.0;
    std::array<double, 5> curl{};
  };
  bool loop = false;
  std::vector<Key> keys;
  /// The curls at `t_s`.
  [[nodiscard]] std::array<double, 5> at(double t_s) const noexcept;
};

struct DeviceConfig {
  std::string force;  // "sim", "falcon", "evdev:/dev/input/eventN"; empty = not set
  std::string glove;  // "none", "sim", "5dt", "opengloves:/dev/ttyUSB0"; empty = not set
  /// The simulated force device's scripted hand: where it holds the grip (world frame, m) over
  /// time from the session's first tick, as keyframes (Keyframe::translate_m; linear between keys,
  /// held after the last, or looped). Absent: the built-in demo script. Real devices ignore it.
  std::optional<Motion> sim_hand;
  /// The simulated glove's scripted fingers (`sim` and `sim-opengloves`), on the same clock as
  /// sim_hand. Absent: each glove's own script. Real gloves ignore it.
  std::optional<FingerScript> sim_glove;
};

struct Scene {
  Camera camera;
  DeviceConfig devices;
  Rgb ambient{0.1, 0.1, 0.1};
  std::optional<Fog> fog;
  std::vector<Light> lights;
  Shading shading = Shading::phong;
  HapticsConfig haptics;
  std::vector<SceneObject> objects;
  Vec3 gravity_m_per_s2{0.0, -9.81, 0.0};  // for dynamics
  std::vector<HapticEffect> effects;       // scene-level: act everywhere
  /// What loading found questionable but usable (inverted mesh triangles), one line each, with
  /// the key path; commands print them to stderr.
  std::vector<std::string> warnings;
};

/// Parses scene JSON text; mesh files resolve relative to `base_dir`. `origin` names the text in
/// error messages (usually the file name).
[[nodiscard]] Result<Scene> parse_scene(const std::string& json_text, const std::filesystem::path& base_dir,
                                        const std::string& origin = "scene");
/// Reads the scene through the input layer (a regular file of at most 64 MiB), then parse_scene.
[[nodiscard]] Result<Scene> load_scene(const std::filesystem::path& path);

/// The built-in demo scene: a lit sphere resting above a floor plane, both touchable.
[[nodiscard]] Scene demo_scene();

}  // namespace tactus
