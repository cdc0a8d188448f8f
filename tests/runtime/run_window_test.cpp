// `tactus run --window` end to end on a private Xvfb display (GLX on Mesa llvmpipe): the session
// opens a GLFW window, shows the demo, paces itself where the swap does not wait for vsync, stamps
// motion-to-photon after the swap, and writes the report and the last frame; closing the window (the
// window manager's WM_DELETE_WINDOW) ends an open-ended run cleanly with every file complete.
// Skips only when the Xvfb binary is absent.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

#include <X11/Xlib.h>
#include <X11/Xutil.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "../render/xvfb.hpp"

namespace {

using tactus::render::test::find_xvfb;
using tactus::render::test::XvfbServer;

extern "C" char** environ;

/// A top-level window of the X display named `name`, or 0.
::Window find_window(::Display* d, const char* name) {
  ::Window root_ret = 0, parent = 0;
  ::Window* children = nullptr;
  unsigned int n = 0;
  ::Window found = 0;
  if (XQueryTree(d, DefaultRootWindow(d), &root_ret, &parent, &children, &n) == 0) return 0;
  for (unsigned int i = 0; i < n && found == 0; ++i) {
    char* title = nullptr;
    if (XFetchName(d, children[i], &title) != 0 && title != nullptr) {
      if (std::strcmp(title, name) == 0) found = children[i];
      XFree(title);
    }
  }
  if (children != nullptr) XFree(children);
  return found;
}

/// What a window manager sends when the user clicks the close button.
void send_close(::Display* d, ::Window w) {
  XEvent e{};
  e.xclient.type = ClientMessage;
  e.xclient.window = w;
  e.xclient.message_type = XInternAtom(d, "WM_PROTOCOLS", False);
  e.xclient.format = 32;
  e.xclient.data.l[0] = static_cast<long>(XInternAtom(d, "WM_DELETE_WINDOW", False));
  e.xclient.data.l[1] = CurrentTime;
  XSendEvent(d, w, False, NoEventMask, &e);
  XFlush(d);
}

/// Exit status of `pid` within `timeout`, or −1 (the process is then killed).
int wait_for_exit(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    int st = 0;
    const pid_t r = ::waitpid(pid, &st, WNOHANG);
    if (r == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &st, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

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

TEST(RunWindow, ClosingTheWindowEndsTheRunWithEveryFileComplete) {
  const auto xvfb = find_xvfb();
  if (!xvfb) GTEST_SKIP() << "Xvfb is not installed (scripts/install-deps.sh installs it)";
  XvfbServer server;
  const std::string err = server.start(*xvfb);
  ASSERT_TRUE(err.empty()) << "cannot start Xvfb: " << err;
  ::Display* d = XOpenDisplay(nullptr);
  ASSERT_NE(d, nullptr) << "cannot open the Xvfb display";

  const auto out = std::filesystem::temp_directory_path() / ("tactus_run_close_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  std::vector<std::string> args{TACTUS_EXE, "run", "--sim", "--window", "--duration", "0", "--width", "320",
                                "--height", "240", "--out", out.string(), "--json", (out / "run.json").string(),
                                "--trace", (out / "trace.csv").string()};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(::posix_spawn(&pid, TACTUS_EXE, nullptr, nullptr, argv.data(), environ), 0);

  // The window appears, shows frames for a while, then the user closes it.
  ::Window w = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (w == 0 && std::chrono::steady_clock::now() < until) {
    w = find_window(d, "Tactus");
    if (w == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (w == 0) {
    wait_for_exit(pid, std::chrono::milliseconds(0));
    XCloseDisplay(d);
    FAIL() << "no window named Tactus appeared";
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  send_close(d, w);
  const int status = wait_for_exit(pid, std::chrono::seconds(15));
  XCloseDisplay(d);
  ASSERT_EQ(status, 0) << "a clean exit after the window closed (-1: still running after 15 s)";

  std::ifstream jf(out / "run.json");
  ASSERT_TRUE(jf.good());
  const auto j = nlohmann::json::parse(jf);
  EXPECT_EQ(j.at("display").get<std::string>(), "window");
  EXPECT_GT(j.at("frames").get<int>(), 0) << "it drew before the close (few frames under a sanitizer)";
  std::ifstream trace(out / "trace.csv");
  ASSERT_TRUE(trace.good());
  std::string line, last;
  std::size_t rows = 0;
  std::getline(trace, line);
  while (std::getline(trace, line)) {
    ++rows;
    last = line;
  }
  EXPECT_EQ(rows, j.at("haptic_ticks").get<std::size_t>()) << "every tick of the run is in the trace";
  EXPECT_GT(rows, 1000u);
  EXPECT_EQ(std::count(last.begin(), last.end(), ','), 12) << "the last row is complete: " << last;
  EXPECT_TRUE(std::filesystem::exists(out / "frame.png"));
  EXPECT_FALSE(std::filesystem::exists(out / "trace.csv.tmp"));
  std::filesystem::remove_all(out);
}

}  // namespace
