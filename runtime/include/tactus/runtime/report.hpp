// Machine-readable reports of a session (DESIGN.md's `--json` contract for run and latency).
#pragma once

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <functional>

#include "tactus/core/result.hpp"
#include "tactus/core/stats.hpp"
#include "tactus/runtime/session.hpp"

namespace tactus::runtime {

/// {"p50","p90","p99","p999","max","count"} in microseconds.
nlohmann::json distribution_us(const Histogram& h_ns);

/// The session as JSON: haptic_hz, render_hz, frames, scheduling, and the distributions the run
/// could measure (absent, never zero, when it could not).
nlohmann::json session_json(const SessionReport& r);

/// Writes a file through `body` to a temporary name, then renames it into place, so a reader (or a
/// run interrupted half-way) never leaves a half-written file under the real name.
[[nodiscard]] Status write_file_atomically(const std::filesystem::path& path, const std::function<void(std::FILE*)>& body);

/// Per-tick trace: t_s,device_x,…,force_z,contacts,state,input_to_force_us (to a temporary name,
/// then renamed).
[[nodiscard]] Status write_tick_csv(const std::filesystem::path& path, const std::vector<TickRecord>& ticks);

/// Writes JSON to a file: to a temporary name first, then renamed, so a reader never sees half.
[[nodiscard]] Status write_json_file(const std::filesystem::path& path, const nlohmann::json& j);

}  // namespace tactus::runtime
