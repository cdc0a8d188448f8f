// tactus replay: the haptic loop offline (no sleeping, deterministic) along a device path, one
// trace row per tick with its compute time. See DESIGN.md for the contract.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "progress.hpp"
#include "tactus/core/output_file.hpp"
#include "tactus/core/path_csv.hpp"
#include "tactus/core/scene.hpp"
#include "tactus/haptics/replay.hpp"
#include "tactus/haptics/world.hpp"
#include "tactus/runtime/body_coupling.hpp"
#include "tactus/runtime/signals.hpp"

namespace tactus::cli {
namespace {

struct ReplayArgs {
  std::string scene;
  std::string path;
  std::string out;
  std::string json;
  double rate_hz = 1000.0;
  double max_force_n = 8.9;  // the simulated device's (a Novint Falcon's) continuous limit
  double max_speed_m_per_s = 10.0;
};

constexpr std::uint64_t kMaxTicks = 100'000'000;

int fail(const std::string& what) {
  std::cerr << "tactus replay: " << what << "\n";
  return 1;
}

void show_progress(std::uint64_t done, std::uint64_t total, void* user) {
  static_cast<Progress*>(user)->update(static_cast<double>(done) / static_cast<double>(total),
                                       std::to_string(done) + " of " + std::to_string(total) + " ticks");
}

int run_replay(const ReplayArgs& a) {
  if (!(a.rate_hz > 0.0) || !std::isfinite(a.rate_hz)) return fail("--rate must be a positive number of Hz");
  // Every output is checked before the work: a JSON that cannot be written must not cost a replay
  // and then the old trace.
  if (auto st = check_output_path(a.out, "trace CSV"); !st) return fail(st.error().message);
  if (!a.json.empty()) {
    if (auto st = check_output_path(a.json, "JSON summary"); !st) return fail(st.error().message);
  }
  auto scene = load_scene(a.scene);
  if (!scene.ok()) return fail(scene.error().message);
  for (const auto& w : scene->warnings) std::cerr << "tactus replay: warning: " << a.scene << ": " << w << "\n";
  auto path = load_path_csv(a.path);
  if (!path.ok()) return fail(path.error().message);
  // replay_tick_count saturates instead of casting an out-of-range double: the cap sees every span.
  const std::uint64_t ticks = haptics::replay_tick_count(*path, a.rate_hz);
  if (ticks > kMaxTicks) {
    std::ostringstream os;
    os << a.path << ": the path spans " << (path->back().t_s - path->front().t_s) << " s, "
       << (ticks == UINT64_MAX ? std::string("too many") : std::to_string(ticks)) << " ticks at " << a.rate_hz
       << " Hz, more than " << kMaxTicks;
    return fail(os.str());
  }
  auto bodies = runtime::ReplayBodies::make(*scene, a.rate_hz);
  if (!bodies.ok()) return fail(bodies.error().message);
  haptics::WorldOptions opts;
  opts.rate_hz = a.rate_hz;
  opts.rigid_bodies = *bodies != nullptr;
  auto world = haptics::HapticWorld::build(*scene, opts);
  if (!world.ok()) return fail(world.error().message);
  auto trace = OutputFile::open(a.out, "trace CSV");
  if (!trace) return fail(trace.error().message);
  Progress progress("tactus replay: " + std::to_string(ticks) + " ticks");
  haptics::ReplayOptions ro;
  ro.max_force_n = a.max_force_n;
  ro.max_speed_m_per_s = a.max_speed_m_per_s;
  ro.stop = &runtime::install_stop_signals();
  ro.progress = show_progress;
  ro.progress_user = &progress;
  ro.progress_every = 20'000;
  if (*bodies) (*bodies)->attach(ro);
  const haptics::ReplaySummary s = haptics::replay(*world, *path, a.rate_hz, trace->stream(), ro);
  progress.finish();
  if (s.stopped) {
    // The old trace and JSON stay as they were; the temporary file goes with `trace`.
    trace->discard();
    std::cerr << "tactus replay: stopped after " << s.ticks << " of " << ticks
              << " ticks; nothing written (the old outputs are untouched)\n";
    return stopped_exit_code();
  }
  std::string json_text;
  if (!a.json.empty()) {
    nlohmann::json j;
    j["ticks"] = s.ticks;
    j["contact_ticks"] = s.contact_ticks;
    j["max_force"] = s.max_force_n;  // finite: a non-finite force is counted, not kept
    j["tick_ns"] = {{"median", s.tick_ns_median}, {"p99", s.tick_ns_p99}, {"max", s.tick_ns_max}};
    j["rate_hz"] = a.rate_hz;
    j["proxy_radius_m"] = world->proxy_radius_m();
    j["force_limit_n"] = a.max_force_n;
    j["over_limit_ticks"] = s.over_limit_ticks;
    j["nonfinite_force_ticks"] = s.nonfinite_force_ticks;
    j["jump_speed_limit_m_per_s"] = a.max_speed_m_per_s;
    j["jump_ticks"] = s.jump_ticks;
    j["max_device_speed_m_per_s"] = s.max_speed_m_per_s;
    j["objects"] = nlohmann::json::array();
    for (const auto& o : world->objects()) j["objects"].push_back(o.name);
    auto warnings = world->warnings();
    for (const auto& w : scene->warnings) warnings.push_back(w);
    j["warnings"] = warnings;
    json_text = j.dump(2) + "\n";
  }
  // Both outputs are written and synced before either replaces its old file: a failed write of
  // either (a full disk, /dev/full) leaves both old files as they were.
  if (auto st = trace->finish(); !st) return fail(st.error().message);
  std::optional<OutputFile> json_out;
  if (!a.json.empty()) {
    auto js = OutputFile::open(a.json, "JSON summary");
    if (!js) return fail(js.error().message);
    js->write(json_text);
    if (auto st = js->finish(); !st) return fail(st.error().message);
    json_out.emplace(std::move(js).value());
  }
  if (auto st = trace->commit(); !st) return fail(st.error().message);
  if (json_out) {
    if (auto st = json_out->commit(); !st) return fail(st.error().message);
  }
  std::cout << "replayed " << s.ticks << " ticks (" << s.contact_ticks << " in contact), max force " << s.max_force_n
            << " N, tick median " << s.tick_ns_median << " ns, p99 " << s.tick_ns_p99 << " ns\n";
  if (s.over_limit_ticks > 0 || s.nonfinite_force_ticks > 0) {
    std::cerr << "tactus replay: warning: the force exceeded the " << a.max_force_n << " N limit (--max-force) in "
              << s.over_limit_ticks << " ticks (max " << s.max_force_n << " N";
    if (s.nonfinite_force_ticks > 0) std::cerr << ", " << s.nonfinite_force_ticks << " ticks not finite";
    std::cerr << "); a device would clamp it: is a stiffness too high?\n";
  }
  if (s.jump_ticks > 0) {
    std::cerr << "tactus replay: warning: the device moved faster than " << a.max_speed_m_per_s
              << " m/s (--max-speed, faster than a hand moves) in " << s.jump_ticks << " ticks (fastest "
              << s.max_speed_m_per_s << " m/s): a jump in the path?\n";
  }
  return 0;
}

}  // namespace

void add_replay_command(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<ReplayArgs>();
  auto* sub = app.add_subcommand("replay", "Run the haptic loop offline along a device path (deterministic)");
  sub->add_option("--scene", args->scene, "Scene file (JSON)")->required();
  sub->add_option("--path", args->path, "Device path CSV with a header row and columns t,x,y,z (s, m)")->required();
  sub->add_option("--out", args->out, "Trace CSV to write, one row per tick")->required();
  sub->add_option("--rate", args->rate_hz, "Tick rate in Hz")->capture_default_str()->check(CLI::Range(1.0, 1e6));
  sub->add_option("--max-force", args->max_force_n,
                  "Force limit of the device, N: ticks above it are counted and reported (the simulated Falcon's)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  sub->add_option("--max-speed", args->max_speed_m_per_s,
                  "Device speed between two ticks past which a move is counted as a jump, m/s")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  sub->add_option("--json", args->json, "Write a JSON summary (ticks, contact_ticks, max_force, tick_ns)");
  sub->callback([args, &exit_code] { exit_code = run_replay(*args); });
}

}  // namespace tactus::cli
