// The `tactus` executable end to end: bad input gets one clear line and a non-zero exit; the
// headless slice writes a PNG that shows the lit sphere and a JSON report with a ~1 kHz loop.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>

namespace {

struct RunResult {
  int status = -1;
  std::string out;
  std::string err;
};

RunResult run(const std::string& args) {
  static int n = 0;
  const auto dir = std::filesystem::temp_directory_path();
  const auto err_path = dir / ("tactus_cli_err_" + std::to_string(::getpid()) + "_" + std::to_string(n++));
  const std::string cmd = std::string(TACTUS_EXE) + " " + args + " 2>" + err_path.string();
  RunResult r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  std::ifstream e(err_path);
  r.err.assign(std::istreambuf_iterator<char>(e), {});
  std::filesystem::remove(err_path);
  return r;
}

int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

void expect_one_line_error(const std::string& args, const std::string& needle) {
  const RunResult r = run(args);
  EXPECT_NE(r.status, 0) << args;
  EXPECT_EQ(lines(r.err), 1) << args << "\nstderr: " << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << args << "\nstderr: " << r.err;
  EXPECT_EQ(r.err.rfind("tactus", 0), 0u) << r.err;
}

TEST(Cli, UnknownFlagsAndBadValuesGiveOneLine) {
  expect_one_line_error("--bogus", "--bogus");
  expect_one_line_error("run --bogus", "--bogus");
  expect_one_line_error("run --duration abc", "duration");
  expect_one_line_error("run --duration -3", "duration");
  expect_one_line_error("run --width 0", "width");
  expect_one_line_error("run --shading toon", "shading");
  expect_one_line_error("run --device teleporter", "device");
  expect_one_line_error("run --scene /nonexistent/scene.json", "scene");
  expect_one_line_error("frobnicate", "frobnicate");
}

TEST(Cli, BadSceneFileNamesTheKey) {
  const auto p = std::filesystem::temp_directory_path() / "tactus_cli_bad_scene.json";
  std::ofstream(p) << R"({"objects":[{"mesh":{"builtin":"sphere"}, "material":{"kd":[1,1,1], "shine":3}}]})";
  expect_one_line_error("run --sim --headless --duration 0.2 --scene " + p.string(), "objects[0].material.shine");
}

TEST(Cli, HeadlessAndWindowExcludeEachOther) {
  expect_one_line_error("run --headless --window --duration 0.1", "exclude");
}

TEST(Cli, HelpExitsZero) {
  const RunResult r = run("run --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("--duration"), std::string::npos);
}

TEST(Cli, CtrlCWhileTracingLosesNothing) {
  const auto out = std::filesystem::temp_directory_path() / ("tactus_sigint_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  // An open-ended run, interrupted by SIGINT after 4 s as Ctrl-C would.
  const std::string args = "run --sim --headless --duration 0 --width 64 --height 48 --out " + out.string() +
                           " --trace " + (out / "trace.csv").string();
  const std::string cmd = "timeout --preserve-status -s INT 4 " + std::string(TACTUS_EXE) + " " + args + " >/dev/null 2>&1";
  const int st = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 0) << "a clean stop on SIGINT";
  std::ifstream trace(out / "trace.csv");
  ASSERT_TRUE(trace.good()) << "the trace was written";
  std::string line, last;
  std::size_t rows = 0;
  std::getline(trace, line);
  EXPECT_EQ(line.rfind("t,device_x,device_y,device_z,proxy_x", 0), 0u) << line;
  while (std::getline(trace, line)) {
    ++rows;
    last = line;
  }
  EXPECT_GT(rows, 500u) << "the ticks of the run are there";
  EXPECT_EQ(std::count(last.begin(), last.end(), ','), 12) << "the last row is complete: " << last;
  std::ifstream jf(out / "run.json");
  ASSERT_TRUE(jf.good());
  const auto j = nlohmann::json::parse(jf);
  EXPECT_EQ(j.at("haptic_ticks").get<std::size_t>(), rows) << "the trace has every tick the report counted";
  EXPECT_TRUE(std::filesystem::exists(out / "frame.png"));
  EXPECT_FALSE(std::filesystem::exists(out / "trace.csv.tmp"));
  std::filesystem::remove_all(out);
}

TEST(Slice, HeadlessRunWritesLitSphereAndNearKilohertzReport) {
  const auto out = std::filesystem::temp_directory_path() / ("tactus_slice_" + std::to_string(::getpid()));
  std::filesystem::remove_all(out);
  const RunResult r = run("run --sim --headless --duration 3 --width 160 --height 120 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.err;

  // The report.
  std::ifstream jf(out / "run.json");
  ASSERT_TRUE(jf.good());
  const auto j = nlohmann::json::parse(jf);
  EXPECT_GT(j.at("haptic_hz").get<double>(), 900.0);
  EXPECT_LT(j.at("haptic_hz").get<double>(), 1010.0);
  EXPECT_GT(j.at("render_hz").get<double>(), 20.0);
  EXPECT_GT(j.at("frames").get<int>(), 30);
  const std::string sched = j.at("scheduling").get<std::string>();
  EXPECT_TRUE(sched.rfind("SCHED_FIFO:", 0) == 0 || sched == "SCHED_OTHER") << sched;
  for (const char* key : {"haptic_period_error_us", "tick_compute_us", "frame_time_us", "motion_to_photon_us"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    for (const char* f : {"p50", "p90", "p99", "p999", "max", "count"}) EXPECT_TRUE(j[key].contains(f)) << key << "." << f;
  }
  EXPECT_GT(j.at("max_force_n").get<double>(), 0.1) << "the scripted hand presses into the sphere";
  EXPECT_LE(j.at("max_force_n").get<double>(), j.at("max_force_limit_n").get<double>());

  // The frame: the demo sphere (red, lit from the upper right) in the middle of the image.
  int w = 0, h = 0, n = 0;
  unsigned char* px = stbi_load((out / "frame.png").string().c_str(), &w, &h, &n, 3);
  ASSERT_NE(px, nullptr);
  ASSERT_EQ(w, 160);
  ASSERT_EQ(h, 120);
  auto at = [&](int x, int y) { return std::array<int, 3>{px[(y * w + x) * 3], px[(y * w + x) * 3 + 1], px[(y * w + x) * 3 + 2]}; };
  const auto centre = at(w / 2, h / 2);
  EXPECT_GT(centre[0], 80) << "sphere centre is red";
  EXPECT_GT(centre[0], 2 * centre[1]);
  EXPECT_GT(centre[0], 2 * centre[2]);
  const auto sky = at(2, 2);
  EXPECT_LT(sky[0] + sky[1] + sky[2], 60) << "the background above the floor is dark";
  // Lit, not flat: the sphere's brightness varies across it.
  int lo = 255, hi = 0;
  for (int dx = -8; dx <= 8; dx += 4) {
    lo = std::min(lo, at(w / 2 + dx, h / 2)[0]);
    hi = std::max(hi, at(w / 2 + dx, h / 2)[0]);
  }
  EXPECT_GT(hi - lo, 5);
  stbi_image_free(px);
  std::filesystem::remove_all(out);
}

}  // namespace
