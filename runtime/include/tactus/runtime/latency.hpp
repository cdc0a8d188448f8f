// Latency analysis for `tactus latency`: the environment the loops actually ran in, the transport
// delay of a simulated device recovered from its ground truth, cyclictest for comparison, and the
// report formats (table, JSON, per-sample CSV, trace-event timeline, SVG histogram).
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string_view>
#include <string>
#include <vector>

#include "tactus/core/result.hpp"
#include "tactus/core/stats.hpp"
#include "tactus/runtime/session.hpp"

namespace tactus::runtime {

struct Environment {
  std::string scheduling;       // granted to the haptic thread
  long timer_slack_ns = -1;
  std::string affinity;
  bool memory_locked = false;
  std::string kernel;           // uname -r -v
  std::string preemption;       // PREEMPT_RT, PREEMPT_DYNAMIC (mode), PREEMPT, voluntary, none
  std::string clocksource;      // /sys/devices/system/clocksource/clocksource0/current_clocksource
  int cpus = 0;
  std::string isolated_cpus;    // /sys/devices/system/cpu/isolated (isolcpus=), "none" when empty
  std::string nohz_full_cpus;   // /sys/devices/system/cpu/nohz_full, "none" when empty or absent
  /// With a pinned haptic thread on a CPU the kernel does not keep free of other processes: what
  /// that means on this kernel (empty otherwise).
  std::string pinning_note;
};

/// The CPUs of a kernel CPU list ("0-3,6"); nullopt when it is not one ("" is the empty list).
[[nodiscard]] std::optional<std::vector<int>> parse_cpu_list(std::string_view list);

[[nodiscard]] Environment read_environment(const RealtimeGrant& grant);

/// Which stamp of a tick the device position is aligned at.
enum class AlignAt : std::uint8_t {
  force,   // t_force: the age of a sample when its force is written (transport + wait + compute)
  sample,  // t_sample: the age of a sample when it reached the host (the transport's own delay)
};

/// The delay D (ns) for which the sampled device positions best match the ground truth shifted by
/// D: device(t_i) ≈ truth(t_i − D), with t_i the tick's force or sample stamp (each sample counted
/// once). The truth is the trajectory the simulated device really followed, stamped at t_force.
/// Empty when the ticks carry no truth or no motion.
[[nodiscard]] std::optional<double> motion_aligned_delay_ns(const std::vector<TickRecord>& ticks,
                                                            AlignAt at = AlignAt::force);

/// Input-to-force and motion-to-photon from the physical sample of a simulated device: its
/// samples are stamped when their bytes reach the host, and the ground truth tells how old they
/// already were then (the transport delay, motion-aligned at the arrival stamps).
struct PhysicalLatency {
  std::optional<double> transport_delay_ns;  // empty: no truth, no motion (then nothing below)
  std::optional<double> age_at_force_ns;     // the same alignment at the force stamps
  Histogram input_to_force_ns;               // each fresh sample of a device that was ok, once
  Histogram motion_to_photon_ns;             // each frame that showed the device's motion
  /// The tick log held the whole run: both distributions are the logged latencies plus the
  /// delay. Else (a run longer than the log) they are the loop's own whole-run distributions
  /// shifted by the delay, each quantile never below its true value and at most one bucket of
  /// each histogram above it (~3 % in all);
  /// the delay is measured over the logged part.
  bool from_log = true;
};

/// Empty distributions (and no delay) when the ticks carry no ground truth.
[[nodiscard]] PhysicalLatency physical_sample_latency(const SessionReport& r);

struct CyclictestResult {
  Histogram latency_ns;  // wake-up latency
  std::string command;
  std::string error;
};

/// cyclictest (rt-tests) as a child process: one thread at SCHED_FIFO `priority` (0: SCHED_OTHER), woken every
/// `interval_us`, its wake-up latency as a histogram in µs up to 10 ms (longer ones counted at
/// 10 ms). `start` returns at once, so it can run beside our own loops; `finish` waits for it to
/// end by itself or, with `stop_now`, ends it with SIGINT (after which cyclictest prints what it
/// measured), and parses the histogram. The child inherits the CPU mask of the calling thread.
class Cyclictest {
 public:
  Cyclictest() = default;
  Cyclictest(const Cyclictest&) = delete;
  Cyclictest& operator=(const Cyclictest&) = delete;
  ~Cyclictest();

  /// `duration_s` 0: until finish(true).
  void start(double duration_s, int interval_us, int priority);
  [[nodiscard]] CyclictestResult finish(bool stop_now);
  [[nodiscard]] bool running() const noexcept { return pid_ > 0; }

 private:
  int pid_ = -1;
  int fd_ = -1;
  double duration_s_ = 0.0;
  CyclictestResult res_;
};

/// Runs cyclictest for `duration_s` (alone: start, then finish without stopping it).
[[nodiscard]] CyclictestResult run_cyclictest(double duration_s, int interval_us, int priority);

/// Chrome/Perfetto trace-event JSON: haptic ticks and frames as complete events. A frame's
/// motion-to-photon runs from its sample's arrival stamp plus `sample_delay_ns` (a simulated
/// device's transport delay: then from the physical sample, as the report's).
[[nodiscard]] Status write_trace_events(const std::filesystem::path& path, const SessionReport& r,
                                        double sample_delay_ns = 0.0);
/// SVG histograms (log-scaled counts), one panel per measured distribution: haptic period error
/// (with `cyclictest`'s wake-up latency drawn over it when given), tick compute, input-to-force,
/// motion-to-photon and frame time, each with its p50, p99 and budget marked.
[[nodiscard]] Status write_histogram_svg(const std::filesystem::path& path, const SessionReport& r,
                                         const Histogram* cyclictest = nullptr);

}  // namespace tactus::runtime
