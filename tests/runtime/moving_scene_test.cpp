// A moving scene end to end through the `tactus` executable: the render loop draws a keyframed
// object at the pose the haptic thread published, the same object without motion where it stands;
// a rigid body pushed by the scripted hand is drawn where the physics thread moved it.
#include <gtest/gtest.h>

#include <stb/stb_image.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

int run_tactus(const std::string& args) {
  const std::string cmd = std::string(TACTUS_EXE) + " " + args + " >/dev/null 2>&1";
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

/// Mean column of the green box's pixels as a fraction of the width, -1 when there are none.
double green_centroid(const std::filesystem::path& png) {
  int w = 0, h = 0, n = 0;
  unsigned char* px = stbi_load(png.string().c_str(), &w, &h, &n, 3);
  if (px == nullptr) return -2.0;
  double sum = 0.0;
  long count = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const unsigned char* p = px + (y * w + x) * 3;
      if (p[1] > 80 && p[1] > 2 * p[0] && p[1] > 2 * p[2]) {
        sum += x;
        ++count;
      }
    }
  }
  stbi_image_free(px);
  return count > 20 ? sum / static_cast<double>(count) / w : -1.0;
}

std::string scene_text(bool moving) {
  const std::string motion = moving
                                 ? R"(, "motion": {"type": "keyframes", "keys": [{"t": 0, "translate": [-0.12, 0, 0]},
                                                       {"t": 0.3, "translate": [0.12, 0, 0]}]})"
                                 : "";
  return R"({
  "camera": {"position": [0, 0, 0.5], "target": [0, 0, 0], "up": [0, 1, 0], "fov_y_deg": 50, "near": 0.01, "far": 5},
  "ambient": [0.2, 0.2, 0.2],
  "lights": [{"type": "directional", "direction": [0, 0, -1], "intensity": [1, 1, 1]}],
  "objects": [
    {"name": "box", "mesh": {"builtin": "box", "size": [0.06, 0.06, 0.06]},
     "transform": {"translate": [-0.12, 0, 0]},
     "material": {"ka": [0.1, 0.6, 0.1], "kd": [0.1, 0.8, 0.1]})" +
         motion + R"(}
  ]
})";
}

double run_scene(bool moving) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("tactus_moving_" + std::to_string(::getpid()) + (moving ? "_moving" : "_still"));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "scene.json") << scene_text(moving);
  const int status =
      run_tactus("run --scene " + (dir / "scene.json").string() +
                 " --sim --headless --duration 1 --width 160 --height 120 --out " + (dir / "out").string());
  EXPECT_EQ(status, 0);
  const double x = green_centroid(dir / "out" / "frame.png");
  std::filesystem::remove_all(dir);
  return x;
}

TEST(MovingScene, TheRenderLoopDrawsAMovingObjectAtItsLatestPose) {
  const double still = run_scene(false);
  const double moved = run_scene(true);
  ASSERT_GE(still, 0.0) << "the still box is in the last frame";
  ASSERT_GE(moved, 0.0) << "the moving box is in the last frame";
  EXPECT_LT(still, 0.4) << "the box without motion stands left of centre";
  EXPECT_GT(moved, 0.6) << "the keyframed box ended right of centre";
}

/// A green 2 cm box body on a table, the simulated hand scripted (devices.sim_hand) to come down
/// left of it and, with `push`, move 4 cm right through where it stands; else to stay left.
std::string pushed_box_scene(bool push) {
  const std::string end = push ? "0.0" : "-0.05";
  return R"({
  "camera": {"position": [0, 0.03, 0.25], "target": [0, 0.02, 0], "up": [0, 1, 0], "fov_y_deg": 40, "near": 0.01, "far": 5},
  "ambient": [0.2, 0.2, 0.2],
  "lights": [{"type": "directional", "direction": [0, 0, -1], "intensity": [1, 1, 1]}],
  "devices": {"sim_hand": {"keys": [{"t": 0, "position": [-0.05, 0.045, 0]}, {"t": 0.5, "position": [-0.05, 0.02, 0]},
                                    {"t": 2.0, "position": [)" +
         end + R"(, 0.02, 0]}]}},
  "objects": [
    {"name": "table", "mesh": {"builtin": "plate", "size": [0.3, 0.2], "thickness": 0.02},
     "haptic": {"stiffness": 800}},
    {"name": "box", "mesh": {"builtin": "box", "size": [0.02, 0.02, 0.02]},
     "transform": {"translate": [-0.03, 0.02, 0]},
     "material": {"ka": [0.1, 0.6, 0.1], "kd": [0.1, 0.8, 0.1]}, "haptic": {"stiffness": 800},
     "dynamics": {"mass_kg": 0.1, "friction": 0.5, "shape": "box"}}
  ]
})";
}

double run_pushed_box(bool push, nlohmann::json& report) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("tactus_pushed_" + std::to_string(::getpid()) + (push ? "_push" : "_still"));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "scene.json") << pushed_box_scene(push);
  const int status = run_tactus("run --scene " + (dir / "scene.json").string() +
                                " --sim --glove none --headless --duration 2.6 --width 160 --height 120 --out " +
                                (dir / "out").string());
  EXPECT_EQ(status, 0);
  const double x = green_centroid(dir / "out" / "frame.png");
  std::ifstream jf(dir / "out" / "run.json");
  report = nlohmann::json::parse(jf, nullptr, false);
  std::filesystem::remove_all(dir);
  return x;
}

TEST(MovingScene, ARigidBodyPushedByTheHandIsDrawnWhereThePhysicsMovedIt) {
  nlohmann::json still_report, pushed_report;
  const double still = run_pushed_box(false, still_report);
  const double pushed = run_pushed_box(true, pushed_report);
  ASSERT_GE(still, 0.0) << "the box is in the last frame";
  ASSERT_GE(pushed, 0.0) << "the pushed box is in the last frame";
  // The box starts at x = −0.03 (a fifth of the view left of centre); the push ends with the
  // hand at x = 0, its face about 1.2 cm to the right of where it started.
  EXPECT_GT(pushed - still, 0.06) << "still at " << still << ", pushed at " << pushed;
  ASSERT_TRUE(pushed_report.is_object());
  EXPECT_EQ(pushed_report.at("physics").at("bodies").get<int>(), 1);
  EXPECT_GT(pushed_report.at("physics").at("steps").get<long>(), 1000);
  EXPECT_EQ(pushed_report.at("physics").at("pushes_dropped").get<long>(), 0);
  EXPECT_LE(pushed_report.at("max_force_n").get<double>(), pushed_report.at("max_force_limit_n").get<double>());
}

// The pick-and-place demo as a user runs it: its scripted hand (devices.sim_hand) pushes the red
// box, then the simulated glove's scripted fingers (devices.sim_glove) pinch the ball off its post,
// carry it and open: one grasp and one release, every force within the device's limit.
TEST(MovingScene, ThePickAndPlaceDemoGraspsTheBallAndLetsItGo) {
  const auto dir = std::filesystem::temp_directory_path() / ("tactus_pick_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const int status = run_tactus("run --scene " + std::string(TACTUS_SOURCE_DIR) +
                                "/scenes/pick-and-place.json --sim --headless --duration 8.5 --width 64 --height 48 "
                                "--out " +
                                (dir / "out").string());
  ASSERT_EQ(status, 0);
  std::ifstream jf(dir / "out" / "run.json");
  const auto j = nlohmann::json::parse(jf);
  const auto& p = j.at("physics");
  EXPECT_EQ(p.at("bodies").get<int>(), 4);
  EXPECT_EQ(p.at("grasps").get<int>(), 1) << "the fingers took the ball";
  EXPECT_EQ(p.at("releases").get<int>(), 1) << "the hand let it go";
  EXPECT_EQ(p.at("pushes_dropped").get<int>(), 0);
  // Nothing flies: a body overlapping another at rest is thrown out of it far faster than anything
  // in the scene moves, and the speed cap would count it.
  EXPECT_EQ(p.at("speeds_clamped").get<int>(), 0);
  EXPECT_LE(j.at("max_force_n").get<double>(), j.at("max_force_limit_n").get<double>());
  std::filesystem::remove_all(dir);
}

// The demo scene with its floor turning and its sphere swaying, touched by the simulated hand: the
// session runs, the hand is in contact for much of it and the force stays within the device's limit.
TEST(MovingScene, TheSimulatedHandTouchesMovingObjectsWithinTheForceLimit) {
  const auto dir = std::filesystem::temp_directory_path() / ("tactus_moving_touch_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::ifstream demo(std::string(TACTUS_SOURCE_DIR) + "/scenes/demo.json");
  auto scene = nlohmann::json::parse(demo);
  scene["objects"][0]["motion"] = {{"type", "spin"}, {"axis", {0, 1, 0}}, {"deg_per_s", 30}};
  scene["objects"][1]["motion"] = {{"type", "oscillate"}, {"axis", {1, 0, 0}}, {"amplitude_m", 0.02}, {"hz", 1}};
  std::ofstream(dir / "scene.json") << scene.dump();
  const int status = run_tactus("run --scene " + (dir / "scene.json").string() +
                                " --sim --headless --duration 2 --width 64 --height 48 --out " +
                                (dir / "out").string() + " --trace " + (dir / "t.csv").string());
  ASSERT_EQ(status, 0);
  std::ifstream jf(dir / "out" / "run.json");
  const auto j = nlohmann::json::parse(jf);
  EXPECT_GT(j.at("max_force_n").get<double>(), 0.5) << "the hand pressed into a moving object";
  EXPECT_LE(j.at("max_force_n").get<double>(), j.at("max_force_limit_n").get<double>());
  std::ifstream csv(dir / "t.csv");
  std::string line;
  std::getline(csv, line);
  std::size_t rows = 0, touching = 0;
  while (std::getline(csv, line)) {
    ++rows;
    std::size_t comma = 0;
    for (int k = 0; k < 10; ++k) comma = line.find(',', comma) + 1;  // the 11th column: contacts
    touching += std::stoi(line.substr(comma)) > 0;
  }
  EXPECT_GT(rows, 1000u);
  EXPECT_GT(touching, rows / 4);
  std::filesystem::remove_all(dir);
}

}  // namespace
