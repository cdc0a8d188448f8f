#include "tactus/runtime/latency.hpp"

#include "tactus/core/clock.hpp"
#include "tactus/runtime/report.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

namespace tactus::runtime {
namespace {

std::string read_first_line(const char* path) {
  std::ifstream f(path);
  std::string line;
  std::getline(f, line);
  return line;
}

/// The mode a PREEMPT_DYNAMIC kernel runs in, and where it was read: debugfs names the choices
/// with the active one in parentheses; without debugfs, a `preempt=` boot parameter, else the
/// kernel's own boot line "Dynamic Preempt: MODE" in its log (readable by root; bounded read).
std::string dynamic_preempt_mode() {
  const std::string dbg = read_first_line("/sys/kernel/debug/sched/preempt");
  if (const auto l = dbg.find('('), r = dbg.find(')'); l != std::string::npos && r != std::string::npos && r > l) {
    return dbg.substr(l + 1, r - l - 1) + ", debugfs";
  }
  std::istringstream cmdline(read_first_line("/proc/cmdline"));
  for (std::string word; cmdline >> word;) {
    if (word.rfind("preempt=", 0) == 0) return word.substr(8) + ", boot parameter";
  }
  const int fd = open("/dev/kmsg", O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return {};
  std::string mode;
  std::array<char, 8192> rec{};
  for (int i = 0; i < 100000 && mode.empty(); ++i) {
    const ssize_t n = read(fd, rec.data(), rec.size() - 1);
    if (n < 0 && errno == EPIPE) continue;  // a record was overwritten while reading: go on
    if (n <= 0) break;                      // EAGAIN: the end of the log
    const std::string_view text(rec.data(), static_cast<std::size_t>(n));
    const auto at = text.find("Dynamic Preempt: ");
    if (at == std::string_view::npos) continue;
    std::string_view rest = text.substr(at + 17);
    rest = rest.substr(0, rest.find_first_of("\n\r "));
    mode = std::string(rest) + ", kernel log";
  }
  close(fd);
  return mode;
}

}  // namespace

Environment read_environment(const RealtimeGrant& grant) {
  Environment e;
  e.scheduling = grant.scheduling;
  e.timer_slack_ns = grant.timer_slack_ns;
  e.affinity = grant.affinity;
  e.memory_locked = grant.memory_locked;
  utsname u{};
  if (uname(&u) == 0) e.kernel = std::string(u.release) + " " + u.version;
  const std::string v = e.kernel;
  if (v.find("PREEMPT_RT") != std::string::npos || v.find("PREEMPT RT") != std::string::npos) {
    e.preemption = "PREEMPT_RT";
  } else if (v.find("PREEMPT_DYNAMIC") != std::string::npos) {
    const std::string mode = dynamic_preempt_mode();
    e.preemption = "PREEMPT_DYNAMIC (" + (mode.empty() ? std::string("mode unknown") : mode) + ")";
  } else if (v.find("PREEMPT") != std::string::npos) {
    e.preemption = "PREEMPT";
  } else {
    e.preemption = "none or voluntary (no PREEMPT in uname)";
  }
  e.clocksource = read_first_line("/sys/devices/system/clocksource/clocksource0/current_clocksource");
  e.cpus = static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN));
  const std::string isolated = read_first_line("/sys/devices/system/cpu/isolated");
  const std::string nohz = read_first_line("/sys/devices/system/cpu/nohz_full");
  e.isolated_cpus = isolated.empty() ? "none" : isolated;
  e.nohz_full_cpus = nohz.empty() || nohz == "(null)" ? "none" : nohz;
  if (grant.pinned_cpu >= 0) {
    const auto iso = parse_cpu_list(isolated);
    const bool isolated_cpu = iso && std::find(iso->begin(), iso->end(), grant.pinned_cpu) != iso->end();
    if (!isolated_cpu) {
      e.pinning_note = "CPU " + std::to_string(grant.pinned_cpu) +
                       " is not isolated (no isolcpus=): other processes and kernel work still run there, and a "
                       "pinned thread cannot move away from them";
      if (e.preemption.find("none") != std::string::npos || e.preemption.find("voluntary") != std::string::npos)
        e.pinning_note += "; on this kernel without full preemption an unpinned haptic thread may wake sooner";
    }
  }
  return e;
}

std::optional<std::vector<int>> parse_cpu_list(std::string_view list) {
  std::vector<int> cpus;
  while (!list.empty() && (list.back() == '\n' || list.back() == ' ')) list.remove_suffix(1);
  if (list.empty()) return cpus;
  auto number = [](std::string_view t, int& out) {
    if (t.empty() || t.size() > 5) return false;
    out = 0;
    for (const char c : t) {
      if (c < '0' || c > '9') return false;
      out = out * 10 + (c - '0');
    }
    return true;
  };
  for (std::size_t start = 0; start <= list.size();) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    const std::string_view item = list.substr(start, comma - start);
    const std::size_t dash = item.find('-');
    int lo = 0, hi = 0;
    if (dash == std::string_view::npos) {
      if (!number(item, lo)) return std::nullopt;
      hi = lo;
    } else if (!number(item.substr(0, dash), lo) || !number(item.substr(dash + 1), hi) || hi < lo) {
      return std::nullopt;
    }
    for (int c = lo; c <= hi; ++c) cpus.push_back(c);
    start = comma + 1;
  }
  return cpus;
}

std::optional<double> motion_aligned_delay_ns(const std::vector<TickRecord>& ticks, AlignAt at) {
  // Usable ticks: device ok and a ground truth present.
  std::vector<const TickRecord*> t;
  t.reserve(ticks.size());
  for (const auto& r : ticks)
    if (r.state == DeviceState::ok && !(r.true_device_m == Vec3{})) t.push_back(&r);
  if (t.size() < 200) return std::nullopt;
  // The measured side: each sample once, at the chosen stamp.
  struct Measured {
    double t_ns;
    Vec3 p;
  };
  std::vector<Measured> m;
  m.reserve(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    const TickRecord& r = *t[i];
    if (at == AlignAt::force) {
      m.push_back({static_cast<double>(r.t_force_ns), r.device_m});
    } else if (r.t_sample_ns > 0 && (i == 0 || r.t_sample_ns != t[i - 1]->t_sample_ns)) {
      m.push_back({static_cast<double>(r.t_sample_ns), r.device_m});
    }
  }
  if (m.size() < 200) return std::nullopt;
  // Truth as a function of time (t_force is when it was read), linearly interpolated.
  auto truth_at = [&](double time_ns, std::size_t& hint) -> std::optional<Vec3> {
    if (time_ns < static_cast<double>(t.front()->t_force_ns) || time_ns > static_cast<double>(t.back()->t_force_ns))
      return std::nullopt;
    while (hint + 1 < t.size() && static_cast<double>(t[hint + 1]->t_force_ns) < time_ns) ++hint;
    while (hint > 0 && static_cast<double>(t[hint]->t_force_ns) > time_ns) --hint;
    const auto* a = t[hint];
    const auto* b = t[std::min(hint + 1, t.size() - 1)];
    const double span = static_cast<double>(b->t_force_ns - a->t_force_ns);
    const double u = span > 0 ? (time_ns - static_cast<double>(a->t_force_ns)) / span : 0.0;
    return a->true_device_m + (b->true_device_m - a->true_device_m) * u;
  };
  // The mean squared distance between the first `used` measured positions and the truth shifted
  // by the delay.
  auto cost = [&](double delay_ns, std::size_t used) {
    double sse = 0.0;
    std::size_t n = 0, hint = 0;
    for (std::size_t i = 0; i < used; ++i) {
      const Measured& x = m[i];
      const auto p = truth_at(x.t_ns - delay_ns, hint);
      if (!p) continue;
      const Vec3 d = x.p - *p;
      sse += dot(d, d);
      ++n;
    }
    return n > 100 ? sse / static_cast<double>(n) : INFINITY;
  };
  // Coarse scan 0..30 ms in 20 µs steps over the first 20 s of samples (the delay is one for the
  // run; 1500 steps over a 10-minute log took 8 s), then golden-section refinement around the
  // best over all of them.
  std::size_t coarse_used = 0;
  while (coarse_used < m.size() && m[coarse_used].t_ns - m.front().t_ns <= 20e9) ++coarse_used;
  double best = 0.0, best_cost = INFINITY;
  for (double d = 0.0; d <= 30e6; d += 20e3) {
    const double c = cost(d, coarse_used);
    if (c < best_cost) {
      best_cost = c;
      best = d;
    }
  }
  if (!std::isfinite(best_cost)) return std::nullopt;
  double lo = std::max(0.0, best - 40e3), hi = best + 40e3;
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double c1 = cost(x1, m.size()), c2 = cost(x2, m.size());
  for (int i = 0; i < 40; ++i) {
    if (c1 < c2) {
      hi = x2;
      x2 = x1;
      c2 = c1;
      x1 = hi - g * (hi - lo);
      c1 = cost(x1, m.size());
    } else {
      lo = x1;
      x1 = x2;
      c1 = c2;
      x2 = lo + g * (hi - lo);
      c2 = cost(x2, m.size());
    }
  }
  return (lo + hi) / 2.0;
}

PhysicalLatency physical_sample_latency(const SessionReport& r) {
  PhysicalLatency out;
  const auto d = motion_aligned_delay_ns(r.ticks, AlignAt::sample);
  if (!d) return out;
  out.age_at_force_ns = motion_aligned_delay_ns(r.ticks, AlignAt::force);
  out.transport_delay_ns = std::max(0.0, *d);
  const auto delay = static_cast<std::int64_t>(std::llround(*out.transport_delay_ns));
  // Each sample once, at the tick that used it first (as the loop's own histogram counts it).
  Histogram to_force;
  std::int64_t previous_sample = -1;
  for (const auto& t : r.ticks) {
    const bool fresh = t.t_sample_ns != previous_sample;
    previous_sample = t.t_sample_ns;
    if (fresh && t.state == DeviceState::ok && t.t_sample_ns > 0 && t.t_force_ns - t.t_sample_ns < 1'000'000'000)
      to_force.record(t.t_force_ns - t.t_sample_ns + delay);
  }
  Histogram to_photon;
  for (const auto& fr : r.frames_log)
    if (fr.snapshot_seq > 0 && fr.device_ok) to_photon.record(fr.t_presented_ns - fr.t_sample_ns + delay);
  // The logs held every tick and every frame the loops measured: the logged latencies. Else the
  // loops' own distributions of the whole run, shifted.
  out.from_log = r.ticks.size() == r.haptic.ticks && to_photon.count() == r.motion_to_photon_ns.count();
  if (out.from_log) {
    out.input_to_force_ns = to_force;
    out.motion_to_photon_ns = to_photon;
  } else {
    out.input_to_force_ns = r.input_to_force_ns.shifted(delay);
    out.motion_to_photon_ns = r.motion_to_photon_ns.shifted(delay);
  }
  return out;
}

namespace {

/// Parses cyclictest's histogram: "BUCKET_US COUNT" lines; '#' lines are comments, among them
/// "# Histogram Overflows: N" (wake-ups past the last bucket) and "# Max Latencies: US". The
/// overflows are counted at the last bucket, the longest of them at the maximum.
void parse_cyclictest_histogram(const std::string& out, int buckets, Histogram& h) {
  std::istringstream in(out);
  long overflows = 0, max_us = 0;
  for (std::string line; std::getline(in, line);) {
    long us = 0, count = 0;
    if (std::sscanf(line.c_str(), "# Histogram Overflows: %ld", &count) == 1) {
      overflows = count;
    } else if (std::sscanf(line.c_str(), "# Max Latencies: %ld", &us) == 1) {
      max_us = us;
    } else if (!line.empty() && line[0] != '#' && std::sscanf(line.c_str(), "%ld %ld", &us, &count) == 2 && us >= 0) {
      for (long i = 0; i < count; ++i) h.record(us * 1000);
    }
  }
  for (long i = 0; i < overflows; ++i) {
    const long us = i == 0 && max_us >= buckets ? max_us : buckets;
    h.record(static_cast<std::int64_t>(us) * 1000);
  }
}

constexpr int kCyclictestBuckets = 10000;  // -h: µs buckets, 10 ms
constexpr double kOpenEndedS = 600.0;      // cyclictest's own bound beside an open-ended session

}  // namespace

Cyclictest::~Cyclictest() {
  if (pid_ > 0) (void)finish(true);
}

void Cyclictest::start(double duration_s, int interval_us, int priority) {
  if (pid_ > 0) (void)finish(true);
  res_ = {};
  duration_s_ = duration_s > 0 ? duration_s : kOpenEndedS;
  // An open-ended session stops it; should this process die first, it still ends by itself after
  // kOpenEndedS (the open-ended session's trace holds as long).
  const double run_s = duration_s > 0 ? duration_s : kOpenEndedS;
  const long loops = std::max(1L, std::lround(run_s * 1e6 / interval_us));
  // -q quiet (the histogram at the end), -m mlockall, -t1 one thread, -h histogram in µs buckets.
  // Priority 0: an ordinary thread (SCHED_OTHER, no mlockall), as our loop is under --no-rt.
  std::vector<std::string> args = {"cyclictest", "-q"};
  if (priority > 0) {
    args.insert(args.end(), {"-m", "-t1", "-p" + std::to_string(priority)});
  } else {
    args.insert(args.end(), {"-t1", "-p0", "--policy=other"});
  }
  args.insert(args.end(), {"-i" + std::to_string(interval_us), "-l" + std::to_string(loops),
                           "-h" + std::to_string(kCyclictestBuckets)});
  for (const auto& a : args) res_.command += (res_.command.empty() ? "" : " ") + a;
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    res_.error = std::string("cannot start cyclictest: pipe: ") + std::strerror(errno);
    return;
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&fa, fds[1], STDERR_FILENO);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, "cyclictest", &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    res_.error = rc == ENOENT ? "cyclictest not found (install rt-tests)"
                              : std::string("cannot start cyclictest: ") + std::strerror(rc);
    return;
  }
  pid_ = pid;
  fd_ = fds[0];
}

CyclictestResult Cyclictest::finish(bool stop_now) {
  if (pid_ <= 0) return std::move(res_);
  const std::int64_t t0 = MonotonicClock::instance().now_ns();
  // Without stop_now: its own duration plus a grace, then it is stopped; after SIGINT, 3 s to
  // print its histogram, then SIGKILL.
  std::int64_t deadline = stop_now ? t0 : t0 + static_cast<std::int64_t>((duration_s_ + 10.0) * 1e9);
  bool interrupted = false, killed = false, eof = false;
  std::string out;
  std::array<char, 65536> buf{};
  for (;;) {
    const std::int64_t now = MonotonicClock::instance().now_ns();
    if (now >= deadline) {
      if (!interrupted) {
        kill(pid_, SIGINT);
        interrupted = true;
        deadline = now + 3'000'000'000;
      } else if (!killed) {
        kill(pid_, SIGKILL);
        killed = true;
        deadline = now + 3'000'000'000;
      } else {
        break;
      }
    }
    pollfd pfd{fd_, POLLIN, 0};
    const int wait_ms = static_cast<int>(std::clamp<std::int64_t>((deadline - now) / 1'000'000 + 1, 1, 1000));
    const int pr = poll(&pfd, 1, wait_ms);
    if (pr < 0 && errno != EINTR) break;
    if (pr <= 0) continue;
    const ssize_t n = read(fd_, buf.data(), buf.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;  // a read error
    if (n == 0) {      // EOF: cyclictest closed its output (it is exiting)
      eof = true;
      break;
    }
    out.append(buf.data(), static_cast<std::size_t>(n));
  }
  close(fd_);
  fd_ = -1;
  int status = 0;
  if (!eof && !killed) {  // a read error: do not leave it running
    kill(pid_, SIGKILL);
    killed = true;
  }
  // Reaped within 3 s of closing its output, else killed and given 3 s more (bounded either way).
  std::int64_t reap_by = MonotonicClock::instance().now_ns() + 3'000'000'000;
  for (;;) {
    const pid_t w = waitpid(pid_, &status, WNOHANG);
    if (w == pid_ || (w < 0 && errno != EINTR)) break;
    if (const std::int64_t now = MonotonicClock::instance().now_ns(); now >= reap_by) {
      if (killed) break;
      kill(pid_, SIGKILL);
      killed = true;
      reap_by = now + 3'000'000'000;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  pid_ = -1;
  parse_cyclictest_histogram(out, kCyclictestBuckets, res_.latency_ns);
  if (res_.latency_ns.count() == 0) {
    // What it said, on one line.
    std::string said;
    for (const char c : out.substr(0, 200)) {
      if (c != '\n' && c != '\r') {
        said += c;
      } else if (!said.empty() && said.back() != ' ') {
        said += "; ";
      }
    }
    while (!said.empty() && (said.back() == ' ' || said.back() == ';')) said.pop_back();
    const bool failed = !WIFEXITED(status) || WEXITSTATUS(status) != 0;
    if (killed) {
      res_.error = "cyclictest did not end on SIGINT and was killed";
    } else if (failed) {
      res_.error = "cyclictest failed" + (said.empty() ? std::string() : ": " + said);
    } else {
      res_.error = "cyclictest printed no histogram";
    }
  }
  return std::move(res_);
}

CyclictestResult run_cyclictest(double duration_s, int interval_us, int priority) {
  Cyclictest c;
  c.start(duration_s, interval_us, priority);
  return c.finish(false);
}

Status write_trace_events(const std::filesystem::path& path, const SessionReport& r, double sample_delay_ns) {
  return write_file_atomically(path, [&](std::FILE* f) {
  // Time zero: the first event of either loop (the render loop starts before the haptic one).
  std::int64_t t0 = INT64_MAX;
  if (!r.ticks.empty()) t0 = r.ticks.front().t_wake_ns;
  if (!r.frames_log.empty()) t0 = std::min(t0, r.frames_log.front().t_start_ns);
  if (t0 == INT64_MAX) t0 = 0;
  std::fputs("{\"displayTimeUnit\":\"ns\",\"traceEvents\":[\n", f);
  std::fprintf(f, "{\"name\":\"thread_name\",\"ph\":\"M\",\"pid\":1,\"tid\":1,\"args\":{\"name\":\"haptic 1 kHz\"}},\n");
  std::fprintf(f, "{\"name\":\"thread_name\",\"ph\":\"M\",\"pid\":1,\"tid\":2,\"args\":{\"name\":\"render\"}}");
  for (const auto& t : r.ticks) {
    std::fprintf(f, ",\n{\"name\":\"tick\",\"ph\":\"X\",\"pid\":1,\"tid\":1,\"ts\":%.3f,\"dur\":%.3f,\"args\":{\"contacts\":%u,\"force_n\":%.4f,\"late_us\":%.3f}}",
                 static_cast<double>(t.t_wake_ns - t0) / 1e3, static_cast<double>(t.t_force_ns - t.t_wake_ns) / 1e3,
                 t.contacts, norm(t.force_n),
                 t.t_deadline_ns > 0 ? static_cast<double>(t.t_wake_ns - t.t_deadline_ns) / 1e3 : 0.0);
  }
  for (const auto& fr : r.frames_log) {
    std::fprintf(f, ",\n{\"name\":\"frame\",\"ph\":\"X\",\"pid\":1,\"tid\":2,\"ts\":%.3f,\"dur\":%.3f,\"args\":{\"snapshot\":%llu",
                 static_cast<double>(fr.t_start_ns - t0) / 1e3, static_cast<double>(fr.t_presented_ns - fr.t_start_ns) / 1e3,
                 static_cast<unsigned long long>(fr.snapshot_seq));
    // A frame drawn before the first snapshot, or while the device is not ok, shows no motion.
    if (fr.snapshot_seq > 0 && fr.device_ok)
      std::fprintf(f, ",\"motion_to_photon_us\":%.1f",
                   (static_cast<double>(fr.t_presented_ns - fr.t_sample_ns) + sample_delay_ns) / 1e3);
    std::fputs("}}", f);
  }
  std::fputs("\n]}\n", f);
  });
}

Status write_histogram_svg(const std::filesystem::path& path, const SessionReport& r, const Histogram* cyclictest) {
  // One panel per measured distribution: 100 bins from 0 to the p99.9 (rounded up; what lies past
  // it is counted in the last bin), counts on a log scale, p50 and p99 marked, the budget where it
  // falls inside, and cyclictest's wake-up latency drawn over our period error when it ran.
  struct Panel {
    const char* title;
    const Histogram* h;
    double unit_ns;
    const char* unit;
    double budget;  // in the panel's unit; 0: none drawn
    const char* budget_label;
    const Histogram* overlay;
    const char* overlay_label;
  };
  // The frame budgets: periods of the rate the render loop paced itself to.
  const double frame_hz = r.render_target_hz > 0 ? r.render_target_hz : r.render_hz;
  const double frame_ms = frame_hz > 0 ? 1e3 / frame_hz : 0.0;
  const Panel all[] = {
      {"haptic period error", &r.haptic.period_error_ns, 1e3, "µs", 0.0, "", cyclictest, "cyclictest wake-up"},
      {"haptic tick compute", &r.haptic.tick_compute_ns, 1e3, "µs", 0.0, "", nullptr, ""},
      {"input to force", &r.input_to_force_ns, 1e3, "µs", 1200.0, "budget 1.2 ms", nullptr, ""},
      {"motion to photon", &r.motion_to_photon_ns, 1e6, "ms", 1.5 * frame_ms, "budget 1.5 frames", nullptr, ""},
      {"frame time", &r.frame_time_ns, 1e6, "ms", frame_ms, "one frame", nullptr, ""},
  };
  std::vector<const Panel*> panels;
  for (const Panel& p : all)
    if (p.h->count() > 0) panels.push_back(&p);
  constexpr int W = 720, H = 240, bins = 100;
  constexpr double left = 60.0, plot_w = W - 80.0, plot_h = H - 80.0;
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H * std::max<std::size_t>(1, panels.size())
      << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  if (panels.empty()) svg << "<text x=\"20\" y=\"40\">nothing was measured</text>\n";
  auto binned = [&](const Histogram& h, double unit_ns, double top) {
    std::vector<std::uint64_t> counts(bins, 0);
    for (int b = 0; b < Histogram::kBuckets; ++b) {
      const std::uint64_t c = h.bucket_count(b);
      if (c == 0) continue;
      const double v = std::min(static_cast<double>(Histogram::bucket_upper(b)), static_cast<double>(h.max())) / unit_ns;
      const int bin = std::clamp(static_cast<int>(v / top * bins), 0, bins - 1);
      counts[static_cast<std::size_t>(bin)] += c;
    }
    return counts;
  };
  for (std::size_t pi = 0; pi < panels.size(); ++pi) {
    const Panel& p = *panels[pi];
    const Histogram& h = *p.h;
    const bool overlay = p.overlay != nullptr && p.overlay->count() > 0;
    const double y0 = static_cast<double>(pi) * H, base = y0 + 36 + plot_h;
    double top = h.quantile(0.999) / p.unit_ns;
    if (overlay) top = std::max(top, p.overlay->quantile(0.999) / p.unit_ns);
    if (p.budget > 0 && p.budget < 4 * top) top = std::max(top, p.budget * 1.05);  // show the budget
    // Round up to 1, 2 or 5 × 10^k.
    const double mag = std::pow(10.0, std::floor(std::log10(std::max(top, 1e-3))));
    top = top <= mag ? mag : top <= 2 * mag ? 2 * mag : top <= 5 * mag ? 5 * mag : 10 * mag;
    const auto counts = binned(h, p.unit_ns, top);
    const auto over = overlay ? binned(*p.overlay, p.unit_ns, top) : std::vector<std::uint64_t>{};
    double maxc = static_cast<double>(*std::max_element(counts.begin(), counts.end()));
    if (overlay) maxc = std::max(maxc, static_cast<double>(*std::max_element(over.begin(), over.end())));
    auto bar_h = [&](std::uint64_t c) {
      return c == 0 ? 0.0 : plot_h * std::log10(1.0 + static_cast<double>(c)) / std::log10(1.0 + std::max(1.0, maxc));
    };
    auto x_of = [&](double v) { return left + plot_w * std::min(v, top) / top; };
    const int digits = p.unit_ns >= 1e6 ? 2 : 1;
    auto num = [&](double v) {
      std::array<char, 32> b{};
      std::snprintf(b.data(), b.size(), "%.*f", digits, v);
      return std::string(b.data());
    };
    svg << "<text x=\"" << left << "\" y=\"" << y0 + 18 << "\">" << p.title << " (" << p.unit << "): p50 "
        << num(h.quantile(0.5) / p.unit_ns) << ", p99 " << num(h.quantile(0.99) / p.unit_ns) << ", p99.9 "
        << num(h.quantile(0.999) / p.unit_ns) << ", max " << num(static_cast<double>(h.max()) / p.unit_ns)
        << " (n=" << h.count() << ")</text>\n";
    for (int i = 0; i < bins; ++i) {
      const double hgt = bar_h(counts[static_cast<std::size_t>(i)]);
      if (hgt <= 0) continue;
      svg << "<rect x=\"" << left + plot_w * i / bins << "\" y=\"" << base - hgt << "\" width=\"" << plot_w / bins - 1
          << "\" height=\"" << hgt << "\" fill=\"#3a6ea5\"/>\n";
    }
    if (overlay) {
      svg << "<polyline fill=\"none\" stroke=\"#e07b00\" stroke-width=\"1.5\" points=\"";
      for (int i = 0; i < bins; ++i) {
        const double y = base - bar_h(over[static_cast<std::size_t>(i)]);
        svg << left + plot_w * i / bins << "," << y << " " << left + plot_w * (i + 1) / bins << "," << y << " ";
      }
      const Percentiles c = p.overlay->summary(p.unit_ns);
      svg << "\"/>\n<text x=\"" << left << "\" y=\"" << y0 + 32 << "\" fill=\"#e07b00\">" << p.overlay_label
          << ": p50 " << num(c.p50) << ", p99 " << num(c.p99) << ", p99.9 " << num(c.p999) << ", max " << num(c.max)
          << " (n=" << c.count << ")</text>\n";
    }
    auto marker = [&](double v, const char* colour, const std::string& label, double dy) {
      if (v < 0 || v > top) return;
      svg << "<line x1=\"" << x_of(v) << "\" y1=\"" << base - plot_h << "\" x2=\"" << x_of(v) << "\" y2=\"" << base
          << "\" stroke=\"" << colour << "\" stroke-dasharray=\"4 3\"/>\n<text x=\"" << x_of(v) + 3 << "\" y=\""
          << base - plot_h + dy << "\" fill=\"" << colour << "\">" << label << "</text>\n";
    };
    marker(h.quantile(0.5) / p.unit_ns, "#555555", "p50", 12);
    marker(h.quantile(0.99) / p.unit_ns, "#555555", "p99", 26);
    if (p.budget > 0) marker(p.budget, "#c0392b", p.budget_label, 40);
    svg << "<line x1=\"" << left << "\" y1=\"" << base << "\" x2=\"" << left + plot_w << "\" y2=\"" << base
        << "\" stroke=\"black\"/>\n";
    for (int k = 0; k <= 5; ++k) {
      std::array<char, 32> b{};
      std::snprintf(b.data(), b.size(), "%g", top * k / 5);
      svg << "<text x=\"" << left + plot_w * k / 5 - 10 << "\" y=\"" << base + 16 << "\">" << b.data()
          << (k == 5 ? "+" : "") << "</text>\n";
    }
    svg << "<text x=\"4\" y=\"" << base - plot_h + 10 << "\">log n</text>\n";
  }
  svg << "</svg>\n";
  const std::string text = svg.str();
  return write_file_atomically(path, [&](std::FILE* f) { std::fwrite(text.data(), 1, text.size(), f); });
}

}  // namespace tactus::runtime
