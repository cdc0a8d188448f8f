// The moving world's scene keys (motion, dynamics, graspable, gravity) and the pose maths.
#include "tactus/core/motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "tactus/core/scene.hpp"

namespace tactus {
namespace {

constexpr double kPi = std::numbers::pi;

void expect_near(const Vec3& a, const Vec3& b, double tol, const std::string& what = {}) {
  EXPECT_NEAR(a.x, b.x, tol) << what;
  EXPECT_NEAR(a.y, b.y, tol) << what;
  EXPECT_NEAR(a.z, b.z, tol) << what;
}

TEST(Motion, EulerMatchesTheTransformConvention) {
  for (const Vec3 deg : {Vec3{10, 20, 30}, Vec3{-170, 45, 95}, Vec3{0, 90, 0}, Vec3{33, -90, 0}, Vec3{0, 0, 0}}) {
    Transform t;
    t.rotate_deg = deg;
    const Quat q = from_euler_deg(deg);
    for (const Vec3 p : {Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0.3, -0.2, 0.7}}) {
      expect_near(rotate(q, p), t.apply_point(p), 1e-12, "rotate_deg and the quaternion disagree");
    }
    // Back to angles and forward again gives the same rotation (the angles may differ at ±90°).
    Transform back;
    back.rotate_deg = to_euler_deg(q);
    for (const Vec3 p : {Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}}) {
      expect_near(back.apply_point(p), t.apply_point(p), 1e-9, "to_euler_deg round trip");
    }
  }
}

TEST(Motion, SpinTurnsAboutTheAxisAfterTheObjectsRotation) {
  Motion m;
  m.type = MotionType::spin;
  m.axis = {0, 1, 0};
  m.deg_per_s = 90.0;
  const RigidPose base{from_euler_deg({90, 0, 0}), {1, 2, 3}};
  const RigidPose p = motion_pose(m, base, 1.0);  // 90° about +Y after 90° about +X
  expect_near(p.translation_m, {1, 2, 3}, 0.0);
  // +Y → (X 90°) → +Z → (Y 90°) → +X
  expect_near(rotate(p.rotation, {0, 1, 0}), {1, 0, 0}, 1e-12);
  const RigidPose p0 = motion_pose(m, base, 0.0);
  expect_near(rotate(p0.rotation, {0, 1, 0}), {0, 0, 1}, 1e-12);
}

TEST(Motion, OscillateIsAxisTimesAmplitudeTimesSine) {
  Motion m;
  m.type = MotionType::oscillate;
  m.axis = {0, 1, 0};
  m.amplitude_m = 0.03;
  m.hz = 2.0;
  const RigidPose base{{}, {0, 0.1, 0}};
  for (const double t : {0.0, 0.1, 0.125, 0.3, 1.7}) {
    const RigidPose p = motion_pose(m, base, t);
    EXPECT_NEAR(p.translation_m.y, 0.1 + 0.03 * std::sin(2 * kPi * 2 * t), 1e-15) << t;
  }
}

Motion keyframes(bool loop) {
  Motion m;
  m.type = MotionType::keyframes;
  m.loop = loop;
  m.keys = {Keyframe{0.0, {0, 0, 0}, {0, 0, 0}, from_euler_deg({0, 0, 0})},
            Keyframe{1.0, {1, 0, 0}, {0, 90, 0}, from_euler_deg({0, 90, 0})},
            Keyframe{3.0, {0, 0, 0}, {0, 0, 0}, from_euler_deg({0, 0, 0})}};
  return m;
}

TEST(Motion, KeyframesInterpolateLinearlyAndSlerp) {
  const Motion m = keyframes(false);
  const RigidPose half = motion_pose(m, {}, 0.5);
  expect_near(half.translation_m, {0.5, 0, 0}, 1e-15);
  // Halfway along the slerp from 0° to 90° about Y is 45° about Y.
  expect_near(rotate(half.rotation, {1, 0, 0}), {std::cos(kPi / 4), 0, -std::sin(kPi / 4)}, 1e-12);
  expect_near(motion_pose(m, {}, 2.0).translation_m, {0.5, 0, 0}, 1e-15);
  // Held after the last key without loop, repeated with it.
  expect_near(motion_pose(m, {}, 10.0).translation_m, {0, 0, 0}, 0.0);
  expect_near(motion_pose(keyframes(true), {}, 3.5).translation_m, {0.5, 0, 0}, 1e-12);
  expect_near(motion_pose(keyframes(true), {}, 1.0 + 3.0 * 7).translation_m, {1, 0, 0}, 1e-9);
}

std::string object_with(const std::string& keys) {
  return R"({"objects":[{"name":"o","mesh":{"builtin":"box","size":[0.1,0.1,0.1]})" + keys + "}]}";
}

Result<Scene> parse(const std::string& text) { return parse_scene(text, ".", "t.json"); }

void expect_error(const std::string& text, ErrorCode code, const std::string& path) {
  const auto r = parse(text);
  ASSERT_FALSE(r.ok()) << text;
  EXPECT_EQ(r.error().code, code) << r.error().message;
  // The message names the key path ("t.json: objects[0].motion.hz: must be ...").
  EXPECT_EQ(r.error().message.rfind("t.json: " + path + ": ", 0), 0u) << r.error().message;
}

TEST(SceneMotion, KeysParse) {
  const auto r = parse(R"({"gravity":[0,-1.62,0], "objects":[
    {"name":"plate","mesh":{"builtin":"plate","size":[0.1,0.1]},
     "motion":{"type":"oscillate","axis":[0,2,0],"amplitude_m":0.03,"hz":2}},
    {"name":"turn","mesh":{"builtin":"box","size":[0.1,0.01,0.1]},"motion":{"type":"spin","axis":[0,1,0],"deg_per_s":45}},
    {"name":"path","mesh":{"builtin":"box","size":[0.1,0.1,0.1]},"motion":{"type":"keyframes","loop":true,
      "keys":[{"t":0},{"t":1,"translate":[0,0.1,0],"rotate_deg":[0,90,0]},{"t":2}]}},
    {"name":"cube","mesh":{"builtin":"box","size":[0.04,0.04,0.04]},
     "dynamics":{"mass_kg":0.2,"restitution":0.2,"friction":0.5,"shape":"box"},"graspable":true},
    {"name":"table","mesh":{"builtin":"box","size":[1,0.05,1]},"dynamics":{"shape":"mesh"}},
    {"name":"still","mesh":{"builtin":"box","size":[1,0.05,1]}}]})");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Scene& s = *r;
  EXPECT_EQ(s.gravity_m_per_s2, (Vec3{0, -1.62, 0}));
  ASSERT_EQ(s.objects.size(), 6u);
  ASSERT_TRUE(s.objects[0].motion);
  EXPECT_EQ(s.objects[0].motion->type, MotionType::oscillate);
  EXPECT_EQ(s.objects[0].motion->axis, (Vec3{0, 1, 0})) << "the axis is normalised";
  EXPECT_DOUBLE_EQ(s.objects[0].motion->hz, 2.0);
  EXPECT_EQ(s.objects[1].motion->type, MotionType::spin);
  EXPECT_DOUBLE_EQ(s.objects[1].motion->deg_per_s, 45.0);
  ASSERT_EQ(s.objects[2].motion->keys.size(), 3u);
  EXPECT_TRUE(s.objects[2].motion->loop);
  EXPECT_EQ(s.objects[2].motion->keys[1].translate_m, (Vec3{0, 0.1, 0}));
  ASSERT_TRUE(s.objects[3].dynamics);
  EXPECT_EQ(s.objects[3].dynamics->shape, BodyShape::box);
  EXPECT_DOUBLE_EQ(s.objects[3].dynamics->mass_kg, 0.2);
  EXPECT_TRUE(s.objects[3].graspable);
  EXPECT_EQ(s.objects[4].dynamics->shape, BodyShape::mesh);
  EXPECT_TRUE(s.objects[0].moves());
  EXPECT_TRUE(s.objects[3].moves());
  EXPECT_FALSE(s.objects[4].moves()) << "a static mesh collider does not move";
  EXPECT_FALSE(s.objects[5].moves());
}

TEST(SceneMotion, DefaultGravityAndNoMovement) {
  const auto r = parse(object_with(""));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->gravity_m_per_s2, (Vec3{0, -9.81, 0}));
  EXPECT_FALSE(r->objects[0].motion);
  EXPECT_FALSE(r->objects[0].dynamics);
  EXPECT_FALSE(r->objects[0].graspable);
}

TEST(SceneMotion, EveryBadKeyIsNamed) {
  const auto bad = ErrorCode::invalid_argument;
  expect_error(object_with(R"(,"motion":{"type":"wobble"})"), bad, "objects[0].motion.type");
  expect_error(object_with(R"(,"motion":[1])"), bad, "objects[0].motion");
  expect_error(object_with(R"(,"motion":{"type":"spin","axis":[0,0,0],"deg_per_s":1})"), bad, "objects[0].motion.axis");
  expect_error(object_with(R"(,"motion":{"type":"spin","axis":[0,1],"deg_per_s":1})"), bad, "objects[0].motion.axis");
  expect_error(object_with(R"(,"motion":{"type":"spin"})"), bad, "objects[0].motion.deg_per_s");
  expect_error(object_with(R"(,"motion":{"type":"spin","deg_per_s":1e9})"), bad, "objects[0].motion.deg_per_s");
  expect_error(object_with(R"(,"motion":{"type":"spin","deg_per_s":1,"hz":2})"), bad, "objects[0].motion.hz");
  expect_error(object_with(R"(,"motion":{"type":"oscillate","amplitude_m":0.1,"hz":0})"), bad, "objects[0].motion.hz");
  expect_error(object_with(R"(,"motion":{"type":"oscillate","amplitude_m":-1,"hz":1})"), bad,
               "objects[0].motion.amplitude_m");
  expect_error(object_with(R"(,"motion":{"type":"keyframes"})"), bad, "objects[0].motion.keys");
  expect_error(object_with(R"(,"motion":{"type":"keyframes","keys":[]})"), bad, "objects[0].motion.keys");
  expect_error(object_with(R"(,"motion":{"type":"keyframes","keys":[{"t":1},{"t":1}]})"), bad,
               "objects[0].motion.keys[1].t");
  expect_error(object_with(R"(,"motion":{"type":"keyframes","keys":[{"t":0,"translate":[0,"a",0]}]})"), bad,
               "objects[0].motion.keys[0].translate[1]");
  expect_error(object_with(R"(,"motion":{"type":"keyframes","keys":[{"t":0,"scale":2}]})"), bad,
               "objects[0].motion.keys[0].scale");
  expect_error(object_with(R"(,"motion":{"type":"keyframes","keys":[{}]})"), bad, "objects[0].motion.keys[0].t");
  expect_error(
      object_with(R"(,"motion":{"type":"keyframes","loop":true,"keys":[{"t":0},{"t":1,"translate":[1,0,0]}]})"), bad,
      "objects[0].motion.keys[1]");
  expect_error(object_with(R"(,"motion":{"type":"keyframes","loop":1,"keys":[{"t":0}]})"), bad,
               "objects[0].motion.loop");
  expect_error(object_with(R"(,"dynamics":{"mass_kg":1})"), bad, "objects[0].dynamics.shape");
  expect_error(object_with(R"(,"dynamics":{"mass_kg":1,"shape":"cone"})"), bad, "objects[0].dynamics.shape");
  expect_error(object_with(R"(,"dynamics":{"shape":"box"})"), bad, "objects[0].dynamics.mass_kg");
  expect_error(object_with(R"(,"dynamics":{"mass_kg":0,"shape":"box"})"), bad, "objects[0].dynamics.mass_kg");
  expect_error(object_with(R"(,"dynamics":{"mass_kg":1,"shape":"mesh"})"), bad, "objects[0].dynamics.mass_kg");
  expect_error(object_with(R"(,"dynamics":{"mass_kg":1,"shape":"box","restitution":1.5})"), bad,
               "objects[0].dynamics.restitution");
  expect_error(object_with(R"(,"dynamics":{"mass_kg":1,"shape":"box","friction":-0.1})"), bad,
               "objects[0].dynamics.friction");
  expect_error(object_with(R"(,"dynamics":{"mass_kg":1,"shape":"box","inertia":1})"), bad,
               "objects[0].dynamics.inertia");
  expect_error(object_with(R"(,"motion":{"type":"spin","deg_per_s":1},"dynamics":{"mass_kg":1,"shape":"box"})"), bad,
               "objects[0].dynamics");
  expect_error(object_with(R"(,"graspable":true)"), bad, "objects[0].graspable");
  expect_error(object_with(R"(,"graspable":"yes")"), bad, "objects[0].graspable");
  expect_error(object_with(R"(,"dynamics":{"shape":"mesh"},"graspable":true)"), bad, "objects[0].graspable");
  expect_error(R"({"gravity":[0,-9.81]})", bad, "gravity");
  expect_error(R"({"gravity":[0,"down",0]})", bad, "gravity[1]");
}

TEST(SceneMotion, TheSimulatedHandsPathParsesAndEveryBadKeyIsNamed) {
  const auto r = parse(R"({"devices":{"sim_hand":{"loop":true,"keys":[{"t":0,"position":[0,0.05,0]},
                                                                    {"t":1,"position":[0.02,0.03,0]},
                                                                    {"t":2,"position":[0,0.05,0]}]}}})");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->devices.sim_hand.has_value());
  const Motion& m = *r->devices.sim_hand;
  EXPECT_TRUE(m.loop);
  expect_near(motion_pose(m, {}, 0.5).translation_m, {0.01, 0.04, 0}, 1e-12);
  expect_near(motion_pose(m, {}, 2.5).translation_m, {0.01, 0.04, 0}, 1e-12);  // looped
  EXPECT_FALSE(parse("{}")->devices.sim_hand.has_value());
  const auto bad = ErrorCode::invalid_argument;
  expect_error(R"({"devices":{"sim_hand":[1]}})", bad, "devices.sim_hand");
  expect_error(R"({"devices":{"sim_hand":{"keys":[]}}})", bad, "devices.sim_hand.keys");
  expect_error(R"({"devices":{"sim_hand":{"loop":true}}})", bad, "devices.sim_hand.keys");
  expect_error(R"({"devices":{"sim_hand":{"keys":[{"t":0}]}}})", bad, "devices.sim_hand.keys[0].position");
  expect_error(R"({"devices":{"sim_hand":{"keys":[{"t":0,"position":[0,0,0],"rotate_deg":[0,0,0]}]}}})", bad,
               "devices.sim_hand.keys[0].rotate_deg");
  expect_error(R"({"devices":{"sim_hand":{"keys":[{"t":1,"position":[0,0,0]},{"t":1,"position":[0,0,0]}]}}})", bad,
               "devices.sim_hand.keys[1].t");
  expect_error(R"({"devices":{"sim_hand":{"keys":[{"t":-1,"position":[0,0,0]}]}}})", bad, "devices.sim_hand.keys[0].t");
  expect_error(
      R"({"devices":{"sim_hand":{"loop":true,"keys":[{"t":0,"position":[0,0,0]},{"t":1,"position":[1,0,0]}]}}})", bad,
      "devices.sim_hand.keys[1]");
  expect_error(R"({"devices":{"sim_hand":{"keys":[{"t":0,"position":[0,"up",0]}]}}})", bad,
               "devices.sim_hand.keys[0].position[1]");
}

TEST(SceneMotion, TheSimulatedGlovesScriptParsesAndEveryBadKeyIsNamed) {
  const auto r = parse(R"({"devices":{"sim_glove":{"loop":true,"keys":[{"t":0,"curl":[0,0,0,0,0]},
                                                                     {"t":1,"curl":[0.5,1,0,0,0.2]},
                                                                     {"t":2,"curl":[0,0,0,0,0]}]}}})");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->devices.sim_glove.has_value());
  const FingerScript& g = *r->devices.sim_glove;
  EXPECT_DOUBLE_EQ(g.at(0.5)[1], 0.5);
  EXPECT_DOUBLE_EQ(g.at(1.0)[4], 0.2);
  EXPECT_DOUBLE_EQ(g.at(2.5)[1], 0.5);  // looped
  EXPECT_DOUBLE_EQ(g.at(-1.0)[1], 0.0);
  const auto bad = ErrorCode::invalid_argument;
  expect_error(R"({"devices":{"sim_glove":{"keys":[{"t":0}]}}})", bad, "devices.sim_glove.keys[0].curl");
  expect_error(R"({"devices":{"sim_glove":{"keys":[{"t":0,"curl":[0,0,0,0]}]}}})", bad,
               "devices.sim_glove.keys[0].curl");
  expect_error(R"({"devices":{"sim_glove":{"keys":[{"t":0,"curl":[0,0,1.5,0,0]}]}}})", bad,
               "devices.sim_glove.keys[0].curl[2]");
  expect_error(R"({"devices":{"sim_glove":{"keys":[{"t":0,"curl":[0,0,"x",0,0]}]}}})", bad,
               "devices.sim_glove.keys[0].curl[2]");
  expect_error(R"({"devices":{"sim_glove":{"keys":[{"t":1,"curl":[0,0,0,0,0]},{"t":0.5,"curl":[0,0,0,0,0]}]}}})", bad,
               "devices.sim_glove.keys[1].t");
  expect_error(
      R"({"devices":{"sim_glove":{"loop":true,"keys":[{"t":0,"curl":[0,0,0,0,0]},{"t":1,"curl":[1,0,0,0,0]}]}}})", bad,
      "devices.sim_glove.keys[1]");
}

TEST(SceneMotion, MovingObjectsAreBoundedAtLoad) {
  auto scene_with = [](std::size_t n) {
    std::string objs;
    for (std::size_t i = 0; i < n; ++i) {
      objs += std::string(i ? "," : "") + R"({"mesh":{"builtin":"box","size":[0.1,0.1,0.1]},)" +
              (i % 2 ? R"("motion":{"type":"spin","deg_per_s":10}})" : R"("dynamics":{"mass_kg":1,"shape":"box"}})");
    }
    // Static objects do not count.
    objs += R"(,{"mesh":{"builtin":"box","size":[1,1,1]},"dynamics":{"shape":"mesh"}})";
    return R"({"objects":[)" + objs + "]}";
  };
  const auto ok = parse(scene_with(kMaxMovingObjects));
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  expect_error(scene_with(kMaxMovingObjects + 1), ErrorCode::out_of_range,
               "objects[" + std::to_string(kMaxMovingObjects) + "]");
}

}  // namespace
}  // namespace tactus
