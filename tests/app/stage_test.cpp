// The application stage against a haptic pipeline ticked on a manual clock: edits while the loop
// runs (an object moved under the proxy, stiffness changed mid-contact), a full queue, bounded work
// per tick, events once per contact, the recorder against the tick's own records, and no heap
// allocation in ticks that apply edits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "rig.hpp"
#include "tactus/core/hand_model.hpp"
#include "tactus/haptics/limiter.hpp"
#include "tactus/runtime/finger_forces.hpp"

namespace tactus::app {
namespace {

using test::kCubeHalf;
using test::kCubeStiffness;
using test::Rig;

RigidPose at(double x, double y, double z) { return {Quat{}, {x, y, z}}; }

/// The device comes down from above (a proxy that starts inside an object stays inside) to `y`.
void press_to(Rig& rig, double y) {
  rig.device.position_m = {0.0, 0.01, 0.0};
  rig.ticks(5);
  rig.device.position_m = {0.0, y, 0.0};
}

/// Past the limiter's ramp-in (0.5 s after its first force) with the device free above the cube.
void settle_above(Rig& rig) {
  rig.device.position_m = {0.0, 0.01, 0.0};
  rig.ticks(600);
}

// The cube starts 5 cm below its rest and the application raises it under the proxy, 5 mm a frame:
// each pose is in effect one tick after it was queued (the state's count of applied edits and the
// pose buffer say so), the proxy is carried up onto the cube's top, and the force settles at the
// cube's stiffness times the proxy's offset from the device.
TEST(AppStage, MovesAnObjectUnderTheProxyOneTickAfterEachEdit) {
  Rig rig;
  const std::size_t cube = rig.cube();
  ASSERT_TRUE(rig.world().set_pose(cube, at(0.0, -kCubeHalf - 0.05, 0.0)).ok());
  settle_above(rig);
  EXPECT_EQ(rig.snapshot().contacts, 0u) << "the cube starts out of reach";
  const double device_y = rig.device.position_m.y;
  const double final_centre = -kCubeHalf + 0.015;  // top 5 mm above the device
  double centre = -kCubeHalf - 0.05;
  while (centre < final_centre) {
    centre = std::min(final_centre, centre + 0.005);
    ASSERT_TRUE(rig.world().set_pose(cube, at(0.0, centre, 0.0)).ok());
    const std::uint64_t sent = rig.world().haptic_edits_sent();
    rig.tick();
    EXPECT_EQ(rig.world().latest().edits_applied, sent) << "an edit is applied by the next tick";
    const ObjectPoses& p = rig.poses.read();
    ASSERT_EQ(p.count, 1u);
    EXPECT_EQ(p.poses[0].object, cube);
    EXPECT_DOUBLE_EQ(p.poses[0].pose.translation_m.y, centre) << "the render loop gets the pose the same tick";
    rig.ticks(15);  // the rest of a 60 Hz frame
  }
  rig.ticks(200);
  const HapticState& s = rig.world().latest();
  const double top = centre + kCubeHalf;
  ASSERT_GT(s.contacts, 0u);
  ASSERT_EQ(s.touching_count, 1u);
  EXPECT_EQ(s.touching[0], cube);
  EXPECT_NEAR(s.proxy_m.y, top + 0.002, 1e-6) << "the proxy rests on the raised top";
  const double offset = s.proxy_m.y - device_y;
  EXPECT_NEAR(s.force_n.y, kCubeStiffness * offset, 1e-3 * kCubeStiffness * offset);
}

// Mid-contact the stiffness goes from 500 to 2000 N/m: the force never changes by more than the
// limiter's rise rate in a tick (the limiter says it limited some), and settles at the new
// stiffness times the same offset.
TEST(AppStage, StiffnessChangedMidContactRisesAtTheLimitersRateToTheNewForce) {
  Rig rig;
  const std::size_t cube = rig.cube();
  press_to(rig, -0.003);  // 3 mm into the top
  rig.ticks(800);
  const HapticState before = rig.world().latest();
  ASSERT_GT(before.contacts, 0u);
  const double offset = before.proxy_m.y - before.device_m.y;
  ASSERT_NEAR(before.force_n.y, kCubeStiffness * offset, 1e-6);
  const double k2 = 2000.0;
  ASSERT_TRUE(rig.world().set_stiffness(cube, k2).ok());
  EXPECT_EQ(rig.world().haptic_material(cube)->stiffness_n_per_m, k2);
  const double max_step = rig.device.info().max_force_rate_n_per_s * 1e-3;
  Vec3 last = before.force_n;
  int rate_limited = 0;
  for (int i = 0; i < 100; ++i) {
    rig.tick();
    const Snapshot& snap = rig.snapshot();
    EXPECT_LE(norm(snap.force_n - last), max_step * (1 + 1e-9)) << "tick " << i;
    rate_limited += (snap.limiter_flags & haptics::kLimiterRateLimited) != 0 ? 1 : 0;
    last = snap.force_n;
  }
  EXPECT_GE(rate_limited, 5) << "a step of " << (k2 - kCubeStiffness) * offset << " N takes several ticks";
  const HapticState& after = rig.world().latest();
  EXPECT_NEAR(after.force_n.y, k2 * (after.proxy_m.y - after.device_m.y), 1e-6);
  EXPECT_NEAR(after.proxy_m.y - after.device_m.y, offset, 1e-9) << "the same contact";
}

// Friction edits reach the tick too: with friction the proxy sticks where the device slides.
TEST(AppStage, DampingAndForceShadingEditsAreKept) {
  Rig rig;
  World& w = rig.world();
  const std::size_t cube = rig.cube();
  ASSERT_TRUE(w.set_damping(cube, 2.5).ok());
  ASSERT_TRUE(w.set_force_shading(cube, true).ok());
  EXPECT_EQ(w.haptic_material(cube)->damping_n_s_per_m, 2.5);
  EXPECT_TRUE(w.haptic_material(cube)->force_shading);
  EXPECT_EQ(w.haptic_material(cube)->stiffness_n_per_m, kCubeStiffness) << "the rest of the material stays";
  rig.tick();
  EXPECT_EQ(w.latest().edits_applied, 2u);
}

TEST(AppStage, FrictionEditTakesEffect) {
  Rig rig;
  const std::size_t cube = rig.cube();
  press_to(rig, -0.003);
  rig.ticks(800);
  ASSERT_TRUE(rig.world().set_friction(cube, 0.8, 0.6).ok());
  rig.tick();
  rig.device.position_m = {0.001, -0.003, 0.0};  // a small slide: inside the static cone
  rig.ticks(5);
  const HapticState& s = rig.world().latest();
  EXPECT_NEAR(s.proxy_m.x, 0.0, 1e-9) << "the proxy sticks";
  EXPECT_LT(s.force_n.x, -0.1) << "friction pulls back";
}

TEST(AppStage, EditsOutsideTheirObjectsLimitsAreRefusedWithTheirCode) {
  Rig rig;
  World& w = rig.world();
  const std::size_t cube = rig.cube();
  const std::size_t floor = *w.find("floor");
  EXPECT_EQ(w.find("nothing").error().code, ErrorCode::not_found);
  EXPECT_EQ(w.set_pose(99, at(0, 0, 0)).error().code, ErrorCode::not_found);
  EXPECT_EQ(w.set_pose(floor, at(0, 0, 0)).error().code, ErrorCode::invalid_argument) << "not movable";
  EXPECT_EQ(w.set_pose(cube, {Quat{0, 0, 0, 0}, {}}).error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(w.set_pose(cube, at(NAN, 0, 0)).error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(w.set_stiffness(cube, -1.0).error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(w.set_stiffness(cube, 1e6).error().code, ErrorCode::out_of_range) << "above the device's limit";
  EXPECT_EQ(w.set_friction(cube, 0.1, 0.2).error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(w.set_colour(cube, {1.5, 0, 0}).error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(w.set_damping(cube, -1.0).error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(w.set_force_shading(99, true).error().code, ErrorCode::not_found);
  EXPECT_EQ(w.haptic_edits_sent(), 0u) << "nothing refused was queued";
  Scene scene = test::cube_scene();
  StageOptions o;
  o.movable = {"missing"};
  EXPECT_EQ(Stage::create(scene, o).error().code, ErrorCode::not_found);
  o.movable = {};
  o.edit_queue_log2 = 0;
  EXPECT_EQ(Stage::create(scene, o).error().code, ErrorCode::out_of_range);
}

// Light and camera edits are checked on the application thread: a light keeps the scene's type and
// shadows flag (they choose shaders and shadow maps), values must be finite and in range, and what
// was accepted is what World reports back; the render queue carries them.
TEST(AppStage, LightAndCameraEditsAreCheckedAndKept) {
  Scene scene = test::cube_scene();
  Light point;
  point.position = {0.1, 0.3, 0.2};
  Light spot;
  spot.type = LightType::spot;
  spot.direction = {0.0, -1.0, 0.0};
  scene.lights = {point, spot};
  Rig rig({}, scene);
  World& w = rig.world();
  ASSERT_EQ(w.lights().size(), 2u);
  Light l = w.lights()[0];
  l.position = {0.0, 0.5, 0.0};
  l.intensity = {0.5, 0.25, 0.0};
  ASSERT_TRUE(w.set_light(0, l).ok());
  EXPECT_EQ(w.lights()[0].position.y, 0.5);
  EXPECT_EQ(w.lights()[0].intensity.g, 0.25);
  EXPECT_EQ(w.set_light(2, l).error().code, ErrorCode::not_found);
  Light bad = w.lights()[0];
  bad.type = LightType::directional;
  EXPECT_EQ(w.set_light(0, bad).error().code, ErrorCode::invalid_argument) << "another type";
  bad = w.lights()[0];
  bad.shadows = !bad.shadows;
  EXPECT_EQ(w.set_light(0, bad).error().code, ErrorCode::invalid_argument) << "another shadows flag";
  bad = w.lights()[0];
  bad.intensity.r = -0.1;
  EXPECT_EQ(w.set_light(0, bad).error().code, ErrorCode::invalid_argument);
  bad = w.lights()[0];
  bad.position.x = NAN;
  EXPECT_EQ(w.set_light(0, bad).error().code, ErrorCode::invalid_argument);
  bad = w.lights()[0];
  bad.attenuation = {0.0, 0.0, 0.0};
  EXPECT_EQ(w.set_light(0, bad).error().code, ErrorCode::invalid_argument);
  bad = w.lights()[1];
  bad.direction = {0.0, 0.0, 0.0};
  EXPECT_EQ(w.set_light(1, bad).error().code, ErrorCode::invalid_argument);
  bad = w.lights()[1];
  bad.inner_cone_deg = 40.0;
  bad.outer_cone_deg = 30.0;
  EXPECT_EQ(w.set_light(1, bad).error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(w.lights()[1].direction.y, -1.0) << "a refused edit changed nothing";

  Camera c = w.camera();
  c.position = {0.0, 0.2, 0.4};
  ASSERT_TRUE(w.set_camera(c).ok());
  EXPECT_EQ(w.camera().position.z, 0.4);
  Camera badc = c;
  badc.target = badc.position;
  EXPECT_EQ(w.set_camera(badc).error().code, ErrorCode::invalid_argument) << "target at the position";
  badc = c;
  badc.up = c.target - c.position;
  EXPECT_EQ(w.set_camera(badc).error().code, ErrorCode::invalid_argument) << "up along the view";
  badc = c;
  badc.fov_y_deg = 180.0;
  EXPECT_EQ(w.set_camera(badc).error().code, ErrorCode::invalid_argument);
  badc = c;
  badc.near_m = 2.0 * badc.far_m;
  EXPECT_EQ(w.set_camera(badc).error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(w.edits_refused(), 0u);
  EXPECT_EQ(w.haptic_edits_sent(), 0u) << "lights and the camera are the render loop's alone";
}

// Effects added, changed and turned off while the session runs act from the tick that applies them
// and reach the device through the limiter; refused ones change nothing.
TEST(AppStage, EffectsAddedChangedAndTurnedOffActFromTheNextTick) {
  Rig rig;
  World& w = rig.world();
  const std::size_t cube = rig.cube();
  settle_above(rig);
  EXPECT_NEAR(norm(w.latest().force_n), 0.0, 1e-9) << "free above the cube";
  HapticEffect push;
  push.type = EffectType::constant;
  push.force_n = {0.0, 0.0, 1.0};
  const auto slot = w.add_effect(push);
  ASSERT_TRUE(slot.ok()) << slot.error().message;
  EXPECT_EQ(*slot, 0u);
  ASSERT_EQ(w.effects().size(), 1u);
  rig.ticks(100);
  EXPECT_NEAR(w.latest().force_n.z, 1.0, 1e-6) << "the constant force, everywhere";
  push.force_n = {0.0, 0.0, -0.5};
  ASSERT_TRUE(w.set_effect(*slot, push).ok());
  rig.ticks(100);
  EXPECT_NEAR(w.latest().force_n.z, -0.5, 1e-6);
  ASSERT_TRUE(w.set_effect_enabled(*slot, false).ok());
  rig.ticks(100);
  EXPECT_NEAR(norm(w.latest().force_n), 0.0, 1e-6) << "turned off";
  EXPECT_FALSE(w.effects()[0].enabled);

  // An object's effect acts only while the proxy touches it: a viscous drag on the cube.
  HapticEffect drag;
  drag.type = EffectType::viscous;
  drag.damping_n_s_per_m = 5.0;
  drag.max_force_n = std::numeric_limits<double>::infinity();
  const auto on_cube = w.add_effect(drag, static_cast<std::int32_t>(cube));
  ASSERT_TRUE(on_cube.ok()) << on_cube.error().message;
  EXPECT_EQ(w.effects()[*on_cube].object, static_cast<std::int32_t>(cube));

  // Refused: each with its code, nothing queued.
  const std::uint64_t sent = w.haptic_edits_sent();
  HapticEffect magnet;
  magnet.type = EffectType::magnet;
  magnet.stiffness_n_per_m = 100.0;
  magnet.max_force_n = 1.0;
  magnet.distance_m = 0.05;
  EXPECT_EQ(w.add_effect(magnet, static_cast<std::int32_t>(cube)).error().code, ErrorCode::unimplemented);
  HapticEffect slip;
  slip.type = EffectType::stick_slip;
  slip.stiffness_n_per_m = 100.0;
  slip.max_force_n = 1.0;
  EXPECT_EQ(w.add_effect(slip).error().code, ErrorCode::invalid_argument) << "stick-slip acts at an object";
  EXPECT_EQ(w.add_effect(push, 99).error().code, ErrorCode::not_found);
  drag.damping_n_s_per_m = -1.0;
  EXPECT_EQ(w.add_effect(drag).error().code, ErrorCode::invalid_argument);
  EXPECT_EQ(w.set_effect(*slot, slip).error().code, ErrorCode::invalid_argument) << "another type";
  EXPECT_EQ(w.set_effect(7, push).error().code, ErrorCode::not_found);
  EXPECT_EQ(w.set_effect_enabled(7, true).error().code, ErrorCode::not_found);
  EXPECT_EQ(w.haptic_edits_sent(), sent);
  EXPECT_EQ(w.effects().size(), 2u);
}

// A queue of four: the fifth edit is refused with out_of_range (nothing blocks, nothing is
// queued), and once a tick has drained the queue edits go through again.
TEST(AppStage, AFullQueueRefusesTheEditAndSaysSo) {
  StageOptions o;
  o.edit_queue_log2 = 2;
  Rig rig(o);
  World& w = rig.world();
  const std::size_t cube = rig.cube();
  ASSERT_EQ(w.queue_capacity(), 4u);
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(w.set_stiffness(cube, 100.0 + i).ok()) << i;
  const Status full = w.set_stiffness(cube, 999.0);
  ASSERT_FALSE(full.ok());
  EXPECT_EQ(full.error().code, ErrorCode::out_of_range);
  EXPECT_EQ(w.edits_refused(), 1u);
  EXPECT_EQ(w.haptic_material(cube)->stiffness_n_per_m, 103.0) << "the refused edit changed nothing";
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(w.set_colour(cube, {0.1 * i, 0, 0}).ok());
  EXPECT_EQ(w.set_visible(cube, false).error().code, ErrorCode::out_of_range) << "the render queue is full too";
  rig.tick();
  EXPECT_EQ(w.latest().edits_applied, 4u);
  EXPECT_TRUE(w.set_stiffness(cube, 200.0).ok());
}

// At most max_edits_per_tick edits per tick; the rest wait, in order, for the next ticks.
TEST(AppStage, EachTickAppliesABoundedNumberOfEdits) {
  StageOptions o;
  o.max_edits_per_tick = 2;
  Rig rig(o);
  World& w = rig.world();
  const std::size_t cube = rig.cube();
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(w.set_pose(cube, at(0.0, -0.1 - 0.01 * i, 0.0)).ok());
  rig.tick();
  EXPECT_EQ(w.latest().edits_applied, 2u);
  EXPECT_DOUBLE_EQ(rig.poses.read().poses[0].pose.translation_m.y, -0.11);
  rig.tick();
  EXPECT_EQ(w.latest().edits_applied, 4u);
  rig.tick();
  EXPECT_EQ(w.latest().edits_applied, 5u);
  EXPECT_DOUBLE_EQ(rig.poses.read().poses[0].pose.translation_m.y, -0.14);
}

/// Counts every callback (the test thread plays the application thread).
struct Counting final : Application {
  std::map<std::uint32_t, int> began, ended;
  std::vector<ButtonEvent> buttons;
  int lost = 0, found = 0, frames = 0;
  std::uint64_t last_tick = 0;
  bool in_order = true;
  void on_frame(World&, double) override { ++frames; }
  void on_contact_began(World&, const ContactEvent& e) override {
    ++began[e.object];
    check(e.tick);
  }
  void on_contact_ended(World&, const ContactEvent& e) override {
    ++ended[e.object];
    check(e.tick);
  }
  void on_button_changed(World&, const ButtonEvent& e) override {
    buttons.push_back(e);
    check(e.tick);
  }
  void on_device_lost(World&, const DeviceEvent& e) override {
    ++lost;
    check(e.tick);
  }
  void on_device_found(World&, const DeviceEvent& e) override {
    ++found;
    check(e.tick);
  }
  void check(std::uint64_t tick) {
    in_order = in_order && tick >= last_tick;
    last_tick = tick;
  }
};

// Two presses on the cube, a button pressed and released, the device lost and found: each event
// once, in tick order, delivered at the next frame.
TEST(AppStage, EventsFireOncePerContactBeganAndEnded) {
  Rig rig;
  Counting app;
  rig.stage->start(app);
  auto run_frames = [&](int n) {
    for (int f = 0; f < n; ++f) {
      rig.ticks(16);
      rig.stage->frame(app, 0.016);
    }
  };
  const std::size_t cube = rig.cube();
  for (int press = 0; press < 2; ++press) {
    rig.device.position_m = {0.0, 0.01, 0.0};
    run_frames(5);
    rig.device.position_m = {0.0, -0.004, 0.0};
    run_frames(5);
    EXPECT_EQ(app.began[static_cast<std::uint32_t>(cube)], press + 1);
    EXPECT_EQ(app.ended[static_cast<std::uint32_t>(cube)], press);
  }
  rig.device.position_m = {0.0, 0.01, 0.0};
  run_frames(3);
  EXPECT_EQ(app.began[static_cast<std::uint32_t>(cube)], 2);
  EXPECT_EQ(app.ended[static_cast<std::uint32_t>(cube)], 2);
  EXPECT_EQ(app.began.size(), 1u) << "the floor was never touched";
  rig.device.buttons = 1;
  run_frames(2);
  rig.device.buttons = 0;
  run_frames(2);
  ASSERT_EQ(app.buttons.size(), 2u);
  EXPECT_EQ(app.buttons[0].previous, 0u);
  EXPECT_EQ(app.buttons[0].current, 1u);
  EXPECT_EQ(app.buttons[1].current, 0u);
  rig.device.set_state(DeviceState::lost);
  run_frames(3);
  rig.device.set_state(DeviceState::ok);
  run_frames(3);
  EXPECT_EQ(app.lost, 1);
  EXPECT_EQ(app.found, 1);
  EXPECT_TRUE(app.in_order);
  EXPECT_EQ(app.frames, 5 * 4 + 3 + 4 + 6);
  EXPECT_EQ(rig.stage->events_lost(), 0u);
}

// A device lost mid-contact ends the contact (one ended event). Found again inside the cube, its
// proxy starts there (free to leave, no contact: the world's reset); lifted and pressed, it begins
// again.
TEST(AppStage, ALostDeviceEndsItsContact) {
  Rig rig;
  Counting app;
  const auto cube = static_cast<std::uint32_t>(rig.cube());
  press_to(rig, -0.004);
  rig.ticks(50);
  rig.stage->frame(app, 0.05);
  ASSERT_EQ(app.began[cube], 1);
  rig.device.set_state(DeviceState::lost);
  rig.ticks(10);
  rig.device.set_state(DeviceState::ok);
  rig.ticks(10);
  rig.stage->frame(app, 0.02);
  EXPECT_EQ(app.lost, 1);
  EXPECT_EQ(app.found, 1);
  EXPECT_EQ(app.ended[cube], 1);
  EXPECT_EQ(app.began[cube], 1);
  press_to(rig, -0.004);
  rig.ticks(10);
  rig.stage->frame(app, 0.02);
  EXPECT_EQ(app.began[cube], 2);
  EXPECT_EQ(app.ended[cube], 1);
}

/// A glove held flat (every finger straight) whose servos take whatever they are sent.
struct FlatGlove final : HandPoseSource, FingerForceActuator {
  HandPose pose;
  FingerServoInfo info;
  FlatGlove() { pose.valid = true; }
  bool read(HandPose& out) noexcept override {
    out = pose;
    return true;
  }
  [[nodiscard]] DeviceState state() const noexcept override { return DeviceState::ok; }
  [[nodiscard]] const FingerServoInfo& finger_info() const noexcept override { return info; }
  void write_finger_forces(const std::array<float, HandPose::kFingers>&) noexcept override {}
};

// A glove with finger servos: each fingertip has a proxy of its own, and the fingertips lowered
// onto the cube report a contact each, by finger, once when they land and once when they lift;
// the device's own point, far behind the fingers, touches nothing.
TEST(AppStage, FingertipContactsAreReportedPerFinger) {
  Rig rig;
  FlatGlove glove;
  haptics::WorldOptions wo;
  wo.device = rig.device.info();
  auto ff = runtime::FingerForces::build(rig.stage->scene(), wo);
  ASSERT_TRUE(ff.ok()) << ff.error().message;
  rig.pipe->attach_glove(&glove);
  rig.pipe->attach_finger_servos(std::move(ff).value(), runtime::LimitedFingerOutput(glove));
  const auto cube = static_cast<std::uint32_t>(rig.cube());
  // The index fingertip over the cube's left half; which tips are over the cube follows from the
  // hand model.
  const Vec3 tip_offset = fingertips_m(glove.pose, kHandAboveDevice)[1];
  const double x = -0.01 - tip_offset.x, z = -tip_offset.z;
  const auto tips_at = [&](double y) { return fingertips_m(glove.pose, Vec3{x, y, z} + kHandAboveDevice); };
  const double radius = runtime::FingerForceOptions{}.fingertip_radius_m;
  std::set<int> over;
  for (int f = 0; f < HandPose::kFingers; ++f) {
    const Vec3 t = tips_at(0.0)[static_cast<std::size_t>(f)];
    if (std::abs(t.x) < kCubeHalf - radius && std::abs(t.z) < kCubeHalf - radius) over.insert(f);
  }
  ASSERT_GE(over.size(), 2u) << "at least two fingertips over the cube for the test to mean anything";
  std::map<int, int> began, ended;
  struct Fingers final : Application {
    std::map<int, int>& b;
    std::map<int, int>& e;
    std::uint32_t object;
    int device_contacts = 0;
    Fingers(std::map<int, int>& b_, std::map<int, int>& e_, std::uint32_t o) : b(b_), e(e_), object(o) {}
    void on_contact_began(World&, const ContactEvent& ev) override {
      if (ev.by == Toucher::device) ++device_contacts;
      if (ev.object == object) ++b[static_cast<int>(ev.by) - 1];
    }
    void on_contact_ended(World&, const ContactEvent& ev) override {
      if (ev.object == object) ++e[static_cast<int>(ev.by) - 1];
    }
  } app(began, ended, cube);
  const double above = 0.01 - tips_at(0.0)[1].y;   // tips 1 cm above the top
  const double into = -0.003 - tips_at(0.0)[1].y;  // 3 mm into it
  rig.device.position_m = {x, above, z};
  rig.ticks(20);
  rig.stage->frame(app, 0.02);
  rig.device.position_m = {x, into, z};
  rig.ticks(20);
  rig.stage->frame(app, 0.02);
  for (int f : over) EXPECT_EQ(began[f], 1) << "finger " << f;
  EXPECT_EQ(began.size(), over.size()) << "only the fingertips over the cube";
  EXPECT_TRUE(ended.empty());
  rig.device.position_m = {x, above, z};
  rig.ticks(20);
  rig.stage->frame(app, 0.02);
  for (int f : over) EXPECT_EQ(ended[f], 1) << "finger " << f;
  EXPECT_EQ(ended.size(), over.size());
  // The fingertips' worlds get the edits too: the cube moved away, the lowered hand touches nothing.
  ASSERT_TRUE(rig.world().set_pose(cube, {Quat{}, {0.3, -kCubeHalf, 0.0}}).ok());
  rig.ticks(5);
  rig.device.position_m = {x, into, z};
  rig.ticks(20);
  rig.stage->frame(app, 0.02);
  for (int f : over) EXPECT_EQ(began[f], 1) << "finger " << f << " touched the cube where it no longer is";
  EXPECT_EQ(app.device_contacts, 0);
}

// The recorder's window against the pipeline's own tick records: the same ticks, the same device
// position, proxy, force and contacts, bit for bit; the arrays and the CSV carry the same rows.
TEST(AppStage, RecorderRowsAreWhatTheTickComputed) {
  StageOptions o;
  o.recorder_capacity_ticks = 1000;
  Rig rig(o, test::cube_scene(), 4000);
  Recorder& rec = rig.world().recorder();
  EXPECT_EQ(rec.start(0).error().code, ErrorCode::out_of_range);
  EXPECT_EQ(rec.start(1001).error().code, ErrorCode::out_of_range);
  rig.device.position_m = {0.0, 0.01, 0.0};
  rig.ticks(100);
  ASSERT_TRUE(rec.start(600).ok());
  EXPECT_TRUE(rec.recording());
  EXPECT_EQ(rec.start(10).error().code, ErrorCode::invalid_argument) << "a window is open";
  for (int i = 0; i < 800; ++i) {
    rig.device.position_m = {0.002 * std::sin(i * 0.01), 0.01 - 0.015 * std::sin(i * 0.005), 0.0};
    if (i == 300) {
      ASSERT_TRUE(rig.world().set_stiffness(rig.cube(), 500.0).ok());  // applied by tick 400
    }
    rig.tick();
  }
  EXPECT_FALSE(rec.recording()) << "the window is full";
  const auto rows = rec.rows();
  ASSERT_EQ(rows.size(), 600u);
  std::size_t contact_rows = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const RecordRow& r = rows[i];
    ASSERT_LT(r.tick, rig.records.size());
    const runtime::TickRecord& t = rig.records[r.tick];
    EXPECT_EQ(r.tick, 100 + i);
    EXPECT_EQ(r.device_m, t.device_m);
    EXPECT_EQ(r.proxy_m, t.proxy_m);
    EXPECT_EQ(r.force_n, t.force_n);
    EXPECT_EQ(r.contacts, t.contacts);
    EXPECT_EQ(r.contact, t.contacts > 0);
    EXPECT_DOUBLE_EQ(r.t_s, static_cast<double>(r.tick) * 1e-3);
    EXPECT_EQ(r.wake_ns - rows[0].wake_ns, static_cast<std::int64_t>(i) * 1'000'000) << "the manual clock's wake time";
    EXPECT_EQ(r.edits_applied, r.tick >= 400 ? 1u : 0u) << "the edit queued before tick 400 is in effect there";
    contact_rows += r.contact ? 1 : 0;
  }
  EXPECT_GT(contact_rows, 50u) << "the window must hold contact for the comparison to mean anything";
  EXPECT_LT(contact_rows, 550u);
  const RecordedArrays a = rec.arrays();
  ASSERT_EQ(a.force_y.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(a.force_y[i], rows[i].force_n.y);
    EXPECT_EQ(a.proxy_x[i], rows[i].proxy_m.x);
    EXPECT_EQ(a.contact[i], rows[i].contact ? 1 : 0);
  }
  const auto csv = std::filesystem::path(::testing::TempDir()) / "app_recorder.csv";
  ASSERT_TRUE(rec.write_csv(csv).ok());
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "tick,t,device_x,device_y,device_z,proxy_x,proxy_y,proxy_z,force_x,force_y,force_z,contact");
  std::size_t n = 0;
  while (std::getline(in, line)) {
    if (n == 599) {
      // The last row's force_y, read back exactly (%.17g).
      std::vector<std::string> cells;
      std::size_t start = 0;
      for (std::size_t p = line.find(','); p != std::string::npos; p = line.find(',', start = p + 1))
        cells.push_back(line.substr(start, p - start));
      ASSERT_EQ(cells.size(), 11u);
      EXPECT_EQ(std::stod(cells[9]), rows[599].force_n.y);
    }
    ++n;
  }
  EXPECT_EQ(n, 600u);
  std::filesystem::remove(csv);
  // stop() ends a window early; a new one starts over.
  ASSERT_TRUE(rec.start(600).ok());
  rig.ticks(10);
  rec.stop();
  rig.ticks(10);
  EXPECT_FALSE(rec.recording());
  EXPECT_EQ(rec.rows().size(), 10u);
}

// Ticks that apply pose and stiffness edits, detect contacts and feed the recorder and the state
// buffer allocate nothing (the allocations are counted around the ticks alone).
TEST(AppStage, TicksApplyingEditsMakeNoHeapAllocation) {
  Rig rig;
  Counting app;
  World& w = rig.world();
  const std::size_t cube = rig.cube();
  ASSERT_TRUE(w.recorder().start(3000).ok());
  press_to(rig, -0.004);  // below the cube's top wherever it moves
  rig.ticks(200);
  HapticEffect shake;
  shake.type = EffectType::vibration;
  shake.frequency_hz = 100.0;
  shake.amplitude_n = 0.1;
  const auto slot = w.add_effect(shake);
  ASSERT_TRUE(slot.ok()) << slot.error().message;
  std::uint64_t in_ticks = 0;
  std::uint32_t contact_ticks = 0;
  for (int frame = 0; frame < 200; ++frame) {
    const double y = -kCubeHalf + 0.003 * std::sin(frame * 0.1);
    ASSERT_TRUE(w.set_pose(cube, at(0.001 * std::cos(frame * 0.1), y, 0.0)).ok());
    ASSERT_TRUE(w.set_stiffness(cube, 400.0 + 200.0 * (frame % 3)).ok());
    ASSERT_TRUE(w.set_colour(cube, {0.5, 0.5, 0.5}).ok());
    shake.amplitude_n = 0.05 * (frame % 3);
    ASSERT_TRUE(frame % 2 == 0 ? w.set_effect(*slot, shake).ok() : w.set_effect_enabled(*slot, frame % 4 == 1).ok());
    for (int i = 0; i < 16; ++i) {
      const std::uint64_t before = tactus::test::heap_allocations();
      rig.tick();
      in_ticks += tactus::test::heap_allocations() - before;
      contact_ticks += rig.snapshot().contacts > 0 ? 1u : 0u;
    }
    rig.stage->frame(app, 0.016);
  }
  EXPECT_EQ(in_ticks, 0u) << "heap allocations in ticks applying edits";
  EXPECT_EQ(w.latest().edits_applied, 601u);
  EXPECT_GT(contact_ticks, 2000u) << "the ticks must be in contact for the test to mean anything";
  EXPECT_GT(app.began.size() + app.ended.size(), 0u);
}

}  // namespace
}  // namespace tactus::app

namespace tactus::app {
namespace {

struct GraspCounting final : Application {
  std::vector<std::pair<char, std::uint32_t>> seen;  // 'g' grasped, 'r' released, and the object
  void on_grasped(World&, const GraspEvent& e) override { seen.emplace_back('g', e.object); }
  void on_released(World&, const GraspEvent& e) override { seen.emplace_back('r', e.object); }
};

// The pipeline reports which body the hand holds each tick (TickOutcome::held_object); the stage
// turns a change into grasped and released events, once each, in order, at the next frame.
TEST(AppStage, GraspAndReleaseOfABodyAreEventsOnceEach) {
  Scene scene;
  for (int i = 0; i < 3; ++i) {
    SceneObject o;
    o.name = "box" + std::to_string(i);
    o.mesh = make_box(0.02, 0.02, 0.02);
    o.dynamics = Dynamics{0.1, 0.0, 0.5, BodyShape::box};
    o.graspable = true;
    scene.objects.push_back(std::move(o));
  }
  auto stage = Stage::create(scene, {});
  ASSERT_TRUE(stage.ok()) << stage.error().message;
  GraspCounting app;
  (*stage)->start(app);
  runtime::TickOutcome t;
  auto tick = [&](std::int32_t held) {
    t.index++;
    t.held_object = held;
    (*stage)->after_tick(t);
  };
  for (int i = 0; i < 5; ++i) tick(-1);
  for (int i = 0; i < 5; ++i) tick(1);
  (*stage)->frame(app, 0.016);
  ASSERT_EQ(app.seen.size(), 1u);
  EXPECT_EQ(app.seen[0], std::make_pair('g', 1u));
  tick(2);  // let go of one and took another in the same tick
  tick(-1);
  (*stage)->frame(app, 0.016);
  ASSERT_EQ(app.seen.size(), 4u);
  EXPECT_EQ(app.seen[1], std::make_pair('r', 1u));
  EXPECT_EQ(app.seen[2], std::make_pair('g', 2u));
  EXPECT_EQ(app.seen[3], std::make_pair('r', 2u));
}

}  // namespace
}  // namespace tactus::app
