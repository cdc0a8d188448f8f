// `tactus run --window` end to end on a private Xvfb display (GLX on Mesa llvmpipe): the session
// opens a GLFW window, shows the demo, paces itself where the swap does not wait for vsync, stamps
// motion-to-photon after the swap, and writes the report and the last frame.
// Skips only when the Xvfb binary is absent.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "../render/xvfb.hpp"

namespace {

using tactus::render::test::find_xvfb;
using tactus::render::test::XvfbServer;

TEST(RunWindow, DemoInAWindowIsPacedPresentedAndWritesItsReport) {
  const auto xvfb = find_xvfb();
  if (!xvfb) GTEST_SKIP() << "Xvfb is not installed (scripts/install-deps.sh installs it)";
  XvfbServer server;
  const std::string err = server.start(*xvfb);
  ASSERT_TRUE(err.empty()) << "cannot start Xvfb: " << err;

  const auto out = std::filesystem::temp_directory_path() / ("tactus_run_window_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  const std::string cmd = std::string(TACTUS_EXE) + " run --sim --window --duration 3 --width 320 --height 240 --out " +
                          out.string() + " --json " + (out / "run.json").string() + " > " + (out.string() + ".log") +
                          " 2>&1";
  const int st = std::system(cmd.c_str());
  std::ifstream log(out.string() + ".log");
  const std::string log_text((std::istreambuf_iterator<char>(log)), {});
  ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << log_text;

  std::ifstream jf(out / "run.json");
  ASSERT_TRUE(jf.good()) << log_text;
  const auto j = nlohmann::json::parse(jf);
  EXPECT_EQ(j.at("display").get<std::string>(), "window");
  // Xvfb's swap does not wait for a vertical blank: the loop is capped at --render-hz (60).
  EXPECT_GT(j.at("render_hz").get<double>(), 15.0);
  EXPECT_LT(j.at("render_hz").get<double>(), 66.0);
  EXPECT_GT(j.at("haptic_hz").get<double>(), 900.0);
  ASSERT_TRUE(j.contains("motion_to_photon_us"));
  EXPECT_GT(j.at("motion_to_photon_us").at("count").get<int>(), 20);
  ASSERT_TRUE(j.contains("render_work_us"));
  EXPECT_LE(j.at("render_work_us").at("p50").get<double>(), j.at("frame_time_us").at("p50").get<double>());

  int w = 0, h = 0, n = 0;
  unsigned char* px = stbi_load((out / "frame.png").string().c_str(), &w, &h, &n, 3);
  ASSERT_NE(px, nullptr);
  EXPECT_EQ(w, 320);
  EXPECT_EQ(h, 240);
  const unsigned char* c = px + ((h / 2) * w + w / 2) * 3;
  EXPECT_GT(c[0], 80) << "the red demo sphere in the middle of the window";
  EXPECT_GT(c[0], 2 * c[1]);
  stbi_image_free(px);
  std::filesystem::remove_all(out);
  std::filesystem::remove(out.string() + ".log");
}

}  // namespace
