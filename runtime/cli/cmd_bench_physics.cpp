// tactus bench physics: the physics step per body count (1, 10, 100) and the haptic tick beside 10
// rigid bodies against the static one (the engine: tactus/bench/physics.hpp), as a table and JSON.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "progress.hpp"
#include "tactus/bench/physics.hpp"
#include "tactus/core/output_file.hpp"
#include "tactus/runtime/signals.hpp"

namespace tactus::cli {
namespace {

using physics::StepRow;
using physics::TickRow;
using physics::Times;

nlohmann::json quantiles(const Times& t) { return {{"median", t.q(0.5)}, {"p99", t.q(0.99)}, {"max", t.q(1.0)}}; }

struct Args {
  bool quick = false;
  double duration_s = 10.0;
  std::string json;
};

int fail(const std::string& what) {
  std::cerr << "tactus bench physics: " << what << "\n";
  return 1;
}

int run(const Args& a, bool duration_given) {
  const double duration = a.quick && !duration_given ? 2.0 : a.duration_s;
  if (!(duration > 0.0) || !std::isfinite(duration) || duration > 3600.0)
    return fail("--duration must be in (0, 3600] seconds");
  if (!a.json.empty()) {
    if (auto st = check_output_path(a.json, "JSON"); !st) return fail(st.error().message);
  }
  const std::atomic<bool>& stop = runtime::install_stop_signals();
  const int steps = static_cast<int>(duration * 1000.0);
  std::vector<StepRow> step_rows;
  std::vector<TickRow> tick_rows;
  // Every row, the step costs then the ticks; a stop ends it with nothing written.
  std::optional<Error> failed;
  auto take = [&failed](auto result, auto& rows) {
    if (!result) {
      failed = result.error();
      return false;
    }
    rows.push_back(std::move(result).value());
    return true;
  };
  for (int n : {1, 10, 100}) {
    if (!take(physics::bench_step(n, steps, stop), step_rows)) break;
  }
  for (int n : {0, 10}) {
    if (failed || !take(physics::bench_tick(n, duration, stop), tick_rows)) break;
  }
  if (failed && failed->code == ErrorCode::cancelled) {
    std::cerr << "tactus bench physics: stopped; nothing written\n";
    return stopped_exit_code();
  }
  if (failed) return fail(failed->message);
  std::printf("Physics step (Bullet 3.24, double, 1 ms), 2 cm boxes resting on a floor, %d steps:\n", steps);
  std::printf("  %7s %12s %12s %12s\n", "bodies", "median us", "p99 us", "max us");
  for (const auto& r : step_rows)
    std::printf("  %7d %12.1f %12.1f %12.1f\n", r.bodies, r.step.q(0.5), r.step.q(0.99), r.step.q(1.0));
  std::printf("Haptic tick on the scripted torus path (%.1f s), bodies on a floor beside the torus:\n", duration);
  std::printf("  %7s %10s %12s %12s %16s %16s\n", "bodies", "triangles", "tick med us", "tick p99 us",
              "+prepare med us", "+prepare p99 us");
  for (const auto& r : tick_rows) {
    std::printf("  %7d %10zu %12.2f %12.2f %16.2f %16.2f\n", r.bodies, r.triangles, r.tick.q(0.5), r.tick.q(0.99),
                r.total.q(0.5), r.total.q(0.99));
  }
  if (!a.json.empty()) {
    nlohmann::json j;
    j["duration_s"] = duration;
    j["step"] = nlohmann::json::array();
    for (const auto& r : step_rows) j["step"].push_back({{"bodies", r.bodies}, {"us", quantiles(r.step)}});
    j["tick"] = nlohmann::json::array();
    for (const auto& r : tick_rows) {
      j["tick"].push_back({{"bodies", r.bodies},
                           {"triangles", r.triangles},
                           {"contact_ticks", r.contact_ticks},
                           {"tick_us", quantiles(r.tick)},
                           {"tick_and_prepare_us", quantiles(r.total)}});
    }
    if (auto st = write_output_file(a.json, j.dump(2) + "\n", "JSON"); !st) return fail(st.error().message);
  }
  return 0;
}

}  // namespace

void add_bench_physics_command(CLI::App& bench, int& exit_code) {
  auto args = std::make_shared<Args>();
  auto* sub = bench.add_subcommand("physics", "Rigid bodies: physics step per body count, haptic tick beside them");
  sub->add_flag("--quick", args->quick, "Short run: 2 s of steps and ticks per row");
  auto* dur = sub->add_option("--duration", args->duration_s, "Seconds of 1 kHz steps and ticks per row")
                  ->capture_default_str();
  sub->add_option("--json", args->json, "Write the results as JSON");
  sub->callback([args, dur, &exit_code] { exit_code = run(*args, dur->count() > 0); });
}

}  // namespace tactus::cli
