// What a user or a broken file throws at the `tactus` executable, one table row per case: the input
// files, the command, the exit status, a fragment of the one-line message, the files that must be
// unchanged afterwards, and no temporary file left behind. Then the cases a row cannot say: a
// command interrupted part way, a symlink kept, the inverted winding fixed.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

struct Ran {
  int status = -1;
  std::string out;
  std::string err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void spit(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

/// Runs a shell command line in `dir`; `timeout 30` guards every run, so a hang fails (status 124)
/// instead of stalling the suite.
Ran sh(const fs::path& dir, const std::string& line) {
  const fs::path err = dir / "stderr.txt";
  const std::string cmd = "cd '" + dir.string() + "' && timeout 30 " + line + " 2>'" + err.string() + "'";
  Ran r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) r.out += buf.data();
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  r.err = slurp(err);
  fs::remove(err);
  return r;
}

std::vector<std::string> temp_files(const fs::path& dir) {
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.size() >= 4 && name.compare(name.size() - 4, 4, ".tmp") == 0) found.push_back(name);
  }
  return found;
}

const std::string kScene =
    R"({"objects":[{"name":"ball","mesh":{"builtin":"sphere","radius":0.05},"material":{"kd":[0.8,0.2,0.2]},)"
    R"("haptic":{"stiffness":800}}]})";
const std::string kPath = "t,x,y,z\n0,0,0.1,0\n0.5,0,0.0,0\n1,0,0.1,0\n";
const std::string kOld = "OLD CONTENT\n";

std::string obj_scene(const std::string& obj) {
  return R"({"objects":[{"mesh":{"file":")" + obj + R"("},"material":{},"haptic":{}}]})";
}

struct Row {
  std::string name;
  std::map<std::string, std::string> files;  // beside the defaults; "@fifo" and "@dir" make those
  std::string args;                          // after `tactus`, run in the case's folder
  int status = 0;
  std::string fragment;                                         // in stderr (or, for status 0, stdout + stderr)
  std::vector<std::string> unchanged = {};                      // files still holding kOld afterwards
  std::function<void(const fs::path&, const Ran&)> check = {};  // anything further
};

class CliInput : public ::testing::TestWithParam<Row> {};

TEST_P(CliInput, OneLineTheRightStatusAndNothingClobbered) {
  const Row& row = GetParam();
  const fs::path dir = fs::temp_directory_path() / ("tactus_input_" + std::to_string(::getpid()) + "_" + row.name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  spit(dir / "s.json", kScene);
  spit(dir / "p.csv", kPath);
  for (const char* f : {"old.csv", "old.json", "old.png"}) spit(dir / f, kOld);
  for (const auto& [name, content] : row.files) {
    if (content == "@fifo") {
      ASSERT_EQ(::mkfifo((dir / name).c_str(), 0600), 0);
    } else if (content == "@dir") {
      fs::create_directories(dir / name);
    } else {
      spit(dir / name, content);
    }
  }
  const Ran r = sh(dir, std::string(TACTUS_EXE) + " " + row.args);
  EXPECT_NE(r.status, 124) << "timed out: it hung";
  EXPECT_EQ(r.status, row.status) << row.args << "\nstderr: " << r.err;
  if (row.status != 0) {
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    EXPECT_EQ(r.err.rfind("tactus", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(row.fragment), std::string::npos) << "expected '" << row.fragment << "' in: " << r.err;
  } else if (!row.fragment.empty()) {
    EXPECT_NE((r.out + r.err).find(row.fragment), std::string::npos)
        << "expected '" << row.fragment << "' in: " << r.out << r.err;
  }
  for (const auto& f : row.unchanged) EXPECT_EQ(slurp(dir / f), kOld) << f << " was changed";
  EXPECT_TRUE(temp_files(dir).empty()) << "temporary file left: " << temp_files(dir).front();
  if (row.check) row.check(dir, r);
  fs::remove_all(dir);
}

const std::string kReplay = "replay --scene s.json --path p.csv --out old.csv";

std::vector<Row> rows() {
  const std::string degenerate = "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n";
  return {
      // Not a regular file: one line, never a hang.
      {"scene_fifo", {{"f", "@fifo"}}, "replay --scene f --path p.csv --out old.csv", 1, "FIFO", {"old.csv"}},
      {"path_fifo", {{"f", "@fifo"}}, "replay --scene s.json --path f --out old.csv", 1, "FIFO", {"old.csv"}},
      {"descriptor_fifo", {{"f", "@fifo"}}, "hid describe f", 1, "FIFO"},
      {"render_scene_fifo", {{"f", "@fifo"}}, "render --scene f --out old.png", 1, "FIFO", {"old.png"}},
      {"scene_dev_zero", {}, "replay --scene /dev/zero --path p.csv --out old.csv", 1, "character device", {"old.csv"}},
      {"path_dev_zero", {}, "replay --scene s.json --path /dev/zero --out old.csv", 1, "character device"},
      {"descriptor_dev_zero", {}, "hid describe /dev/zero", 1, "character device"},
      {"scene_directory", {{"d", "@dir"}}, "render --scene d --out old.png", 1, "directory", {"old.png"}},
      {"firmware_fifo", {{"f", "@fifo"}}, "run --device falcon --firmware f --duration 1", 1, "FIFO"},
      {"recording_fifo", {{"f", "@fifo"}}, "hid replay f", 1, "FIFO"},
      // Size caps, stated.
      {"descriptor_too_big", {{"big.bin", std::string(5000, '\x05')}}, "hid describe big.bin", 1, "4096-byte limit"},
      // Meshes: every index and number checked before use, the file and line named.
      {"obj_index_past_end",
       {{"m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 100000000\n"}, {"m.json", obj_scene("m.obj")}},
       "replay --scene m.json --path p.csv --out old.csv",
       1,
       "m.obj:4: face refers to vertex 100000000 of 3",
       {"old.csv"}},
      {"obj_negative_index",
       {{"m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -99999\n"}, {"m.json", obj_scene("m.obj")}},
       "render --scene m.json --out old.png",
       1,
       "m.obj:4: face refers to vertex -99999 with only 3",
       {"old.png"}},
      {"obj_normal_index",
       {{"m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//99999999\n"}, {"m.json", obj_scene("m.obj")}},
       "replay --scene m.json --path p.csv --out old.csv",
       1,
       "refers to normal 99999999 of 1",
       {"old.csv"}},
      {"obj_all_degenerate",
       {{"m.obj", degenerate}, {"m.json", obj_scene("m.obj")}},
       "replay --scene m.json --path p.csv --out old.csv",
       1,
       "zero area",
       {"old.csv"}},
      {"obj_nan_vertex",
       {{"m.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"}, {"m.json", obj_scene("m.obj")}},
       "replay --scene m.json --path p.csv --out old.csv",
       1,
       "m.obj:1: vertex coordinate 1 is not a finite number",
       {"old.csv"}},
      {"obj_inverted_warns",
       {{"m.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n"},
        {"m.json", obj_scene("m.obj")}},
       "replay --scene m.json --path p.csv --out t.csv",
       0,
       "4 of 4 triangles are wound clockwise"},
      // Scene values.
      {"duplicate_key",
       {{"d.json", R"({"objects":[{"mesh":{"builtin":"sphere"},"haptic":{"stiffness":1,"stiffness":2}}]})"}},
       "replay --scene d.json --path p.csv --out old.csv",
       1,
       "objects[0].haptic.stiffness: key appears twice",
       {"old.csv"}},
      {"sphere_too_fine",
       {{"b.json", R"({"objects":[{"mesh":{"builtin":"sphere","segments":20000,"rings":20000}}]})"}},
       "render --scene b.json --out old.png",
       1,
       "at most 4000000 vertices",
       {"old.png"}},
      {"torus_too_fine",
       {{"b.json", R"({"objects":[{"mesh":{"builtin":"torus","ring_segments":20000,"tube_segments":20000}}]})"}},
       "replay --scene b.json --path p.csv --out old.csv",
       1,
       "at most 4000000 vertices",
       {"old.csv"}},
      {"too_many_lights",
       {{"l.json",
         [] {
           std::string s = R"({"lights":[)";
           for (int i = 0; i < 2000; ++i) s += std::string(i ? "," : "") + R"({"type":"directional"})";
           return s + "]}";
         }()}},
       "render --scene l.json --out old.png",
       1,
       "2000 lights, more than the 32",
       {"old.png"}},
      // Numbers on the command line.
      {"duration_nan", {}, "run --duration nan", 2, "--duration: 'nan' is not a finite number"},
      {"duration_inf", {}, "latency --duration inf", 2, "--duration"},
      {"duration_negative", {}, "bench haptics --duration -1", 2, "negative"},
      {"shadow_filter_unknown", {}, "bench render --shadow-filters soft", 1, "--shadow-filters: \"soft\""},
      {"shadow_size_too_small", {}, "bench render --shadow-sizes 1024,8", 1, "--shadow-sizes: \"8\""},
      {"shadow_rows",
       {},
       "bench render --models demo --resolutions 192x108 --shadings phong --frames 1 --warmup 0 --max-levels 1 "
       "--adaptive-frames 0 --shadow-sizes 64,512 --shadow-filters nearest,pcf3x3 --json r.json",
       0,
       "512 pcf3x3",
       {},
       [](const fs::path& dir, const Ran&) {
         const auto j = nlohmann::json::parse(slurp(dir / "r.json"));
         const auto& rows = j["shadow_rows"];
         ASSERT_EQ(rows.size(), 5u) << j.dump();  // off, then 2 sizes x 2 filters
         EXPECT_EQ(rows[0]["shadows"], "off");
         EXPECT_EQ(rows[4]["shadows"], "512 pcf3x3");
         for (const auto& r : rows) {
           EXPECT_GE(r["wrong_shadow_pct"].get<double>(), 0.0);
           EXPECT_LE(r["wrong_shadow_pct"].get<double>(), 100.0);
           EXPECT_GT(r["psnr_db"].get<double>(), 10.0);
           EXPECT_GT(r["moving_median_ms"].get<double>(), 0.0);
         }
         // The demo's shadows show: drawing none is further from the exact image than a 512 map.
         EXPECT_LT(rows[3]["wrong_shadow_pct"].get<double>(), rows[0]["wrong_shadow_pct"].get<double>());
       }},
      {"rate_nan", {}, kReplay + " --rate nan", 2, "--rate", {"old.csv"}},
      {"hid_duration_nan", {}, "hid record --sim fivedt --out old.csv --duration nan", 2, "not a finite", {"old.csv"}},
      // Physical sanity in replay.
      {"stiffness_huge_stays_finite",
       {{"k.json", R"({"objects":[{"mesh":{"builtin":"sphere","radius":0.05},"haptic":{"stiffness":1e300}}]})"}},
       "replay --scene k.json --path p.csv --out t.csv --json r.json",
       0,
       "exceeded the 8.9 N limit",
       {},
       [](const fs::path& dir, const Ran&) {
         const auto j = nlohmann::json::parse(slurp(dir / "r.json"));
         ASSERT_TRUE(j["max_force"].is_number()) << j.dump();
         EXPECT_TRUE(std::isfinite(j["max_force"].get<double>()));
         EXPECT_GT(j["over_limit_ticks"].get<int>() + j["nonfinite_force_ticks"].get<int>(), 0);
       }},
      {"jump_counted",
       {{"j.csv", "t,x,y,z\n0,0,0.1,0\n0.001,1000,0.1,0\n0.002,1000,0.1,0\n"}},
       "replay --scene s.json --path j.csv --out t.csv --json r.json",
       0,
       "faster than 10 m/s",
       {},
       [](const fs::path& dir, const Ran&) {
         const auto j = nlohmann::json::parse(slurp(dir / "r.json"));
         EXPECT_EQ(j["jump_ticks"].get<int>(), 1);
         EXPECT_GT(j["max_device_speed_m_per_s"].get<double>(), 9.9e5);
       }},
      {"path_1e300_refused",
       {{"b.csv", "t,x,y,z\n0,0,0,0\n1e300,0,0,0\n"}},
       "replay --scene s.json --path b.csv --out old.csv",
       1,
       "too many ticks",
       {"old.csv"}},
      // Outputs.
      {"trace_dev_full", {}, "replay --scene s.json --path p.csv --out /dev/full", 1, "No space left"},
      {"json_dev_full_keeps_trace", {}, kReplay + " --json /dev/full", 1, "No space left", {"old.csv"}},
      {"json_directory_refused_first", {{"d", "@dir"}}, kReplay + " --json d", 1, "is a directory", {"old.csv"}},
      {"run_json_directory_refused_first",
       {{"d", "@dir"}},
       "run --sim --headless --duration 1 --json d",
       1,
       "is a directory"},
      {"latency_svg_directory_refused_first",
       {{"d", "@dir"}},
       "latency --sim --duration 1 --svg d",
       1,
       "is a directory"},
      {"trace_missing_folder", {}, "replay --scene s.json --path p.csv --out no/such/t.csv", 1, "does not exist"},
      {"render_png_dev_full", {}, "render --scene s.json --out /dev/full --width 32 --height 32", 1, "No space left"},
      {"render_json_dir_keeps_png",
       {{"d", "@dir"}},
       "render --scene s.json --out old.png --json d",
       1,
       "is a directory",
       {"old.png"}},
      {"hid_json_dev_full",
       {},
       std::string("hid describe ") + TACTUS_SOURCE_DIR + "/tests/data/hid/boot_mouse.bin --json /dev/full",
       1,
       "No space left"},
      {"hid_json_to_stdout",
       {},
       std::string("hid describe ") + TACTUS_SOURCE_DIR + "/tests/data/hid/boot_mouse.bin --json -",
       0,
       "\"reports\""},
      {"devices_json_to_dev_null",
       {},
       "devices --sim --json /dev/null",
       0,
       "",
       {},
       [](const fs::path&, const Ran&) {
         struct stat st {};
         ASSERT_EQ(::stat("/dev/null", &st), 0);
         EXPECT_TRUE(S_ISCHR(st.st_mode)) << "/dev/null was replaced";
       }},
      {"devices_json_dash_is_json_alone",
       {},
       "devices --sim --json -",
       0,
       "",
       {},
       [](const fs::path&, const Ran& r) { EXPECT_TRUE(nlohmann::json::accept(r.out)) << r.out; }},
      // --help shows the defaults.
      {"help_defaults_render", {}, "render --help", 0, "640"},
      {"help_defaults_latency", {}, "latency --help", 0, "5"},
  };
}

INSTANTIATE_TEST_SUITE_P(Table, CliInput, ::testing::ValuesIn(rows()),
                         [](const ::testing::TestParamInfo<Row>& i) { return i.param.name; });

class CliCase : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("tactus_case_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    spit(dir_ / "s.json", kScene);
    spit(dir_ / "p.csv", kPath);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(CliCase, SymlinkToStdoutIsWrittenInPlaceAndKept) {
  fs::create_symlink("/dev/stdout", dir_ / "link.csv");
  const Ran r = sh(dir_, std::string(TACTUS_EXE) + " replay --scene s.json --path p.csv --out link.csv");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.rfind("t,device_x", 0), 0u) << "the trace went to stdout: " << r.out.substr(0, 80);
  EXPECT_TRUE(fs::is_symlink(dir_ / "link.csv"));
  EXPECT_TRUE(temp_files(dir_).empty());
}

TEST_F(CliCase, SymlinkToARegularFileReplacesItsTargetAndKeepsTheLink) {
  spit(dir_ / "target.json", kOld);
  fs::create_symlink("target.json", dir_ / "link.json");
  const Ran r = sh(dir_, std::string(TACTUS_EXE) + " replay --scene s.json --path p.csv --out t.csv --json link.json");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(dir_ / "link.json"));
  const auto j = nlohmann::json::parse(slurp(dir_ / "target.json"));
  EXPECT_GT(j["ticks"].get<int>(), 0);
  EXPECT_TRUE(temp_files(dir_).empty());
}

TEST_F(CliCase, UnwritableOutputIsRefusedBeforeTheWork) {
  if (::geteuid() == 0) GTEST_SKIP() << "root writes anywhere: no permission to refuse";
  fs::create_directories(dir_ / "ro");
  fs::permissions(dir_ / "ro", fs::perms::owner_read | fs::perms::owner_exec);
  const Ran r = sh(dir_, std::string(TACTUS_EXE) + " replay --scene s.json --path p.csv --out ro/t.csv");
  fs::permissions(dir_ / "ro", fs::perms::owner_all);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("not writable"), std::string::npos) << r.err;
}

/// What an interrupted command did: its exit status, and the milliseconds from the signal to its
/// exit (recorded as a test property, never asserted: the machines are shared and noisy).
struct Stopped {
  int status = -1;
  long stop_ms = -1;
};

/// Starts `tactus ARGS` in the background, waits (60 s at most) until `ready` holds (a shell test;
/// `$p` is the command's pid), sends SIGNAL and returns how it ended.
Stopped interrupted(const fs::path& dir, const std::string& args, const std::string& ready, const char* signal) {
  const std::string line = std::string(TACTUS_EXE) + " " + args +
                           " >out.txt 2>err.txt & p=$!; i=0; while [ $i -lt 6000 ] && ! " + ready +
                           "; do sleep 0.01; i=$((i+1)); done; t0=$(date +%s%N); kill -" + signal +
                           " $p; wait $p; s=$?; t1=$(date +%s%N); echo $s $(( (t1 - t0) / 1000000 ))";
  const Ran r = sh(dir, "sh -c '" + line + "'");
  Stopped s;
  std::istringstream in(r.out);
  in >> s.status >> s.stop_ms;
  return s;
}

/// A readiness test for interrupted(): the process is tactus itself, has its SIGINT and SIGTERM
/// handlers in place (SigCgt in /proc) and has worked on for another 0.3 s, so the signal lands
/// inside the work. The name matters: between fork and exec the child is still the shell, and a
/// `sh -c` shell catches SIGINT, so SigCgt alone can read "ready" before tactus has even started.
const std::string kHandlesSigint =
    "{ [ \"$(cat /proc/$p/comm 2>/dev/null)\" = tactus ] && "
    "[ $(( 0x$(grep SigCgt /proc/$p/status | cut -f2) & 0x4002 )) -eq 16386 ] && sleep 0.3; }";

TEST_F(CliCase, InterruptedReplayExits130AndLeavesTheOldTraceAndNoTemporaryFile) {
  // A path of 10,000 s: ten million ticks, far more than run before the signal.
  spit(dir_ / "long.csv", "t,x,y,z\n0,0,0.1,0\n10000,0,0.1,0\n");
  spit(dir_ / "old.csv", kOld);
  spit(dir_ / "old.json", kOld);
  // Once its temporary trace holds a row beyond the header, the replay is in its tick loop.
  const int status = interrupted(dir_, "replay --scene s.json --path long.csv --out old.csv --json old.json",
                                 "[ $(wc -l < old.csv.tmp 2>/dev/null || echo 0) -gt 1 ]", "INT")
                         .status;
  EXPECT_EQ(status, 130) << slurp(dir_ / "err.txt");
  EXPECT_EQ(slurp(dir_ / "old.csv"), kOld);
  EXPECT_EQ(slurp(dir_ / "old.json"), kOld);
  EXPECT_TRUE(temp_files(dir_).empty());
  EXPECT_NE(slurp(dir_ / "err.txt").find("stopped"), std::string::npos) << slurp(dir_ / "err.txt");
}

TEST_F(CliCase, TerminatedReplayExits143) {
  spit(dir_ / "long.csv", "t,x,y,z\n0,0,0.1,0\n10000,0,0.1,0\n");
  const int status = interrupted(dir_, "replay --scene s.json --path long.csv --out t.csv",
                                 "[ $(wc -l < t.csv.tmp 2>/dev/null || echo 0) -gt 1 ]", "TERM")
                         .status;
  EXPECT_EQ(status, 143) << slurp(dir_ / "err.txt");
  EXPECT_FALSE(fs::exists(dir_ / "t.csv"));
  EXPECT_TRUE(temp_files(dir_).empty());
}

TEST_F(CliCase, InterruptedDevicesWatchExits130AfterItsFirstLineAndWritesItsJson) {
  spit(dir_ / "old.json", kOld);
  // Its first output line says it is watching; the JSON of what it saw is what it must write.
  const int status =
      interrupted(dir_, "devices --sim --watch 60 --json old.json", "grep -q watching out.txt", "INT").status;
  EXPECT_EQ(status, 130) << slurp(dir_ / "err.txt");
  const auto j = nlohmann::json::parse(slurp(dir_ / "old.json"));
  EXPECT_TRUE(j.contains("events"));
  EXPECT_TRUE(temp_files(dir_).empty());
}

TEST_F(CliCase, InterruptedHidRecordWritesWhatItRecordedAndExits130) {
  spit(dir_ / "old.hid", kOld);
  // The simulated glove is recorded live, at its real rate, for up to an hour: the signal, sent
  // once the handler is in, always comes long before the duration ends, however slow the machine.
  const Stopped s =
      interrupted(dir_, "hid record --sim fivedt --live --out old.hid --duration 3600", kHandlesSigint, "INT");
  EXPECT_EQ(s.status, 130) << slurp(dir_ / "err.txt");
  const std::string capture = slurp(dir_ / "old.hid");
  EXPECT_NE(capture, kOld);
  EXPECT_EQ(capture.rfind("D: 0\n", 0), 0u) << capture.substr(0, 80);
  std::size_t events = 0;
  for (std::size_t at = capture.find("\nE: "); at != std::string::npos; at = capture.find("\nE: ", at + 1)) ++events;
  EXPECT_LT(events, 270001U) << "the recording ended at the signal, not at its duration";
  EXPECT_TRUE(temp_files(dir_).empty());
  // The capture reads back (hid replay through the input layer).
  const Ran r = sh(dir_, std::string(TACTUS_EXE) + " hid replay old.hid");
  EXPECT_EQ(r.status, 0) << r.err;
}

TEST_F(CliCase, LiveIsRefusedForARealDevice) {
  const Ran r = sh(dir_, std::string(TACTUS_EXE) + " hid record --device /dev/hidraw0 --live --out x.hid");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "x.hid"));
}

TEST_F(CliCase, OnATerminalProgressIsOneLineRedrawnInPlaceAndClearedAtTheEnd) {
  if (std::system("command -v script >/dev/null 2>&1") != 0) GTEST_SKIP() << "no script(1) to give a terminal";
  // 600,001 ticks: long enough for several redraws (at most ten a second).
  spit(dir_ / "long.csv", "t,x,y,z\n0,0,0.1,0\n600,0,0.1,0\n");
  const Ran r = sh(dir_, "script -qfec '" + std::string(TACTUS_EXE) +
                             " replay --scene s.json --path long.csv --out t.csv' /dev/null");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string& tty = r.out;  // stdout and stderr, as the terminal showed them
  const std::string draw = "\rtactus replay: ";
  std::vector<int> percents;
  std::size_t at = 0;
  std::size_t last_draw_end = 0;
  while ((at = tty.find(draw, at)) != std::string::npos) {
    const std::size_t end = tty.find("\x1b[K", at);
    ASSERT_NE(end, std::string::npos) << "each redraw clears what a longer one left";
    const std::string line = tty.substr(at, end - at);
    EXPECT_EQ(line.find('\n'), std::string::npos) << "one line, redrawn in place: " << line;
    EXPECT_NE(line.find("(Ctrl-C stops)"), std::string::npos) << line;
    const std::size_t pct = line.find('%');
    ASSERT_NE(pct, std::string::npos) << line;
    percents.push_back(std::stoi(line.substr(line.rfind(']', pct) + 1, pct - line.rfind(']', pct) - 1)));
    last_draw_end = end + 3;
    at = end;
  }
  ASSERT_GE(percents.size(), 2u) << tty;
  for (std::size_t i = 1; i < percents.size(); ++i) EXPECT_GE(percents[i], percents[i - 1]);
  // After the last redraw the line is cleared before anything else is written.
  EXPECT_EQ(tty.compare(last_draw_end, 4, "\r\x1b[K"), 0) << tty.substr(last_draw_end, 40);
  // Not on a terminal: no progress at all.
  const Ran quiet = sh(dir_, std::string(TACTUS_EXE) + " replay --scene s.json --path long.csv --out t.csv");
  ASSERT_EQ(quiet.status, 0) << quiet.err;
  EXPECT_EQ(quiet.err.find('\r'), std::string::npos) << quiet.err;
}

/// The long-running commands stop part way on SIGINT or SIGTERM: exit 130 or 143, the one-line
/// "stopped" message where the command had its handler in place, the old outputs untouched and no
/// temporary file. `stop_ms` (signal to exit) is recorded for docs/runtime.md.
struct StopCase {
  const char* name;
  const char* args;  // the command's outputs are old.json / old.png, which hold kOld beforehand
  const char* signal;
  int status;
  bool says_stopped;  // the handler is installed before the long work starts
};
// `run` and `latency` are not here: Ctrl-C is how an open-ended session ends, so they exit 0 and
// write what was asked for (cli_test.cpp's CtrlCWhileTracingLosesNothing).

class CliStop : public CliCase, public ::testing::WithParamInterface<StopCase> {};

TEST_P(CliStop, StopsPartWayAndLeavesTheOldOutputs) {
  const StopCase& c = GetParam();
  spit(dir_ / "old.json", kOld);
  spit(dir_ / "old.png", kOld);
  const Stopped s = interrupted(dir_, c.args, kHandlesSigint, c.signal);
  const std::string err = slurp(dir_ / "err.txt");
  if (err.find("EGL") != std::string::npos && s.status == 1) GTEST_SKIP() << "no EGL: " << err;
  EXPECT_EQ(s.status, c.status) << err;
  if (c.says_stopped) {
    EXPECT_NE(err.find("stopped"), std::string::npos) << err;
  }
  EXPECT_EQ(slurp(dir_ / "old.json"), kOld);
  EXPECT_EQ(slurp(dir_ / "old.png"), kOld);
  EXPECT_TRUE(temp_files(dir_).empty());
  RecordProperty("stop_ms", std::to_string(s.stop_ms));
  std::cout << c.name << ": stopped " << s.stop_ms << " ms after the signal\n";
}

INSTANTIATE_TEST_SUITE_P(
    LongCommands, CliStop,
    ::testing::Values(
        StopCase{"bench_haptics", "bench haptics --quick --json old.json", "INT", 130, true},
        StopCase{"bench_physics", "bench physics --duration 60 --json old.json", "INT", 130, true},
        StopCase{"bench_render", "bench render --models torus134754 --json old.json", "INT", 130, true},
        StopCase{"bench_render_term", "bench render --models torus134754 --json old.json", "TERM", 143, true},
        StopCase{"bottleneck", "bottleneck --json old.json", "INT", 130, true},
        StopCase{"render", "render --scene s.json --out old.png --json old.json --width 16384 --height 16384", "INT",
                 130, true}),
    [](const ::testing::TestParamInfo<StopCase>& i) { return std::string(i.param.name); });

/// Mean brightness of the image's central quarter.
double centre_brightness(const fs::path& png) {
  int w = 0, h = 0, n = 0;
  unsigned char* px = stbi_load(png.c_str(), &w, &h, &n, 3);
  if (px == nullptr) return -1.0;
  double sum = 0.0;
  int count = 0;
  for (int y = h / 4; y < 3 * h / 4; ++y)
    for (int x = w / 4; x < 3 * w / 4; ++x, ++count)
      for (int c = 0; c < 3; ++c) sum += px[(y * w + x) * 3 + c];
  stbi_image_free(px);
  return sum / (3.0 * count);
}

TEST_F(CliCase, AMirroringScaleKeepsTheObjectLit) {
  const std::string scene = R"({"camera":{"position":[0,0,0.3],"target":[0,0,0]},"ambient":[0,0,0],)"
                            R"("lights":[{"type":"point","position":[0.3,0.3,0.5],"intensity":[1,1,1]}],)"
                            R"("objects":[{"mesh":{"builtin":"sphere","radius":0.05},"transform":{"scale":SCALE},)"
                            R"("material":{"ka":[0,0,0],"kd":[0.8,0.8,0.8],"ks":[0,0,0]}}]})";
  auto with = [&](const std::string& s) {
    std::string t = scene;
    t.replace(t.find("SCALE"), 5, s);
    return t;
  };
  spit(dir_ / "pos.json", with("1"));
  spit(dir_ / "neg.json", with("-1"));
  spit(dir_ / "mirror.json", with("[-1,1,1]"));
  for (const char* name : {"pos", "neg", "mirror"}) {
    const Ran r = sh(dir_, std::string(TACTUS_EXE) + " render --scene " + name + ".json --out " + name +
                               ".png --width 64 --height 64");
    if (r.status != 0 && r.err.find("EGL") != std::string::npos) GTEST_SKIP() << "no EGL: " << r.err;
    ASSERT_EQ(r.status, 0) << r.err;
  }
  const double lit = centre_brightness(dir_ / "pos.png");
  ASSERT_GT(lit, 20.0) << "the reference sphere is lit";
  EXPECT_NEAR(centre_brightness(dir_ / "neg.png"), lit, 0.1 * lit);
  EXPECT_NEAR(centre_brightness(dir_ / "mirror.png"), lit, 0.1 * lit);
}

}  // namespace
