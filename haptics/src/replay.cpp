#include "tactus/haptics/replay.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <istream>
#include <ostream>
#include <sstream>

namespace tactus::haptics {

Result<std::vector<PathPoint>> parse_path_csv(std::istream& in, const std::string& name) {
  std::ostringstream text;
  text << in.rdbuf();
  return tactus::parse_path_csv(text.str(), name);
}

std::uint64_t replay_tick_count(const std::vector<PathPoint>& path, double rate_hz) noexcept {
  if (path.empty() || !(rate_hz > 0.0)) return 0;
  const double span = path.back().t_s - path.front().t_s;
  const double whole = std::floor(span * rate_hz + 1e-9);
  // 2^63: every double below it converts to uint64 exactly; anything else would be undefined.
  if (!(whole >= 0.0 && whole < 9.2233720368547758e18)) return UINT64_MAX;
  return static_cast<std::uint64_t>(whole) + 1;
}

const char* trace_header() noexcept {
  return "t,device_x,device_y,device_z,proxy_x,proxy_y,proxy_z,force_x,force_y,force_z,contacts,tick_ns";
}

ReplaySummary replay(HapticWorld& world, const std::vector<PathPoint>& path, double rate_hz, std::ostream& trace,
                     const ReplayOptions& options) {
  ReplaySummary s;
  trace << trace_header() << '\n';
  const std::uint64_t n = replay_tick_count(path, rate_hz);
  if (n == 0 || n == UINT64_MAX) return s;
  const double dt = 1.0 / rate_hz;
  std::vector<std::int64_t> tick_ns;
  tick_ns.reserve(static_cast<std::size_t>(n));
  // Moving objects' time runs from the first tick (0), as in a session.
  world.set_time(0.0);
  world.reset(path.front().position_m);
  std::size_t seg = 0;
  char buf[512];
  Vec3 last_pos = path.front().position_m;
  std::uint64_t done = 0;
  for (std::uint64_t i = 0; i < n; ++i) {
    if (options.progress != nullptr && options.progress_every > 0 && i % options.progress_every == 0)
      options.progress(i, n, options.progress_user);
    if (options.stop != nullptr && options.stop->load(std::memory_order_relaxed)) {
      s.stopped = true;
      break;
    }
    const double t = path.front().t_s + static_cast<double>(i) * dt;
    while (seg + 2 < path.size() && path[seg + 1].t_s <= t) ++seg;
    Vec3 pos = path[seg].position_m;
    Vec3 vel;
    if (path.size() > 1) {
      const PathPoint& a = path[seg];
      const PathPoint& b = path[seg + 1];
      const double u = std::clamp((t - a.t_s) / (b.t_s - a.t_s), 0.0, 1.0);
      pos = a.position_m + (b.position_m - a.position_m) * u;
      vel = (b.position_m - a.position_m) / (b.t_s - a.t_s);
    }
    world.set_time(static_cast<double>(i) * dt);
    if (options.before_tick != nullptr) options.before_tick(world, options.tick_user);
    const auto t0 = std::chrono::steady_clock::now();
    const TickOutput out = world.tick(pos, vel, dt);
    const auto t1 = std::chrono::steady_clock::now();
    const std::int64_t ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
    tick_ns.push_back(ns);
    if (options.after_tick != nullptr) options.after_tick(world, out, vel, dt, options.tick_user);
    world.prepare_next_tick();  // as the haptic loop does once the force is sent; not in tick_ns
    if (out.contacts > 0) ++s.contact_ticks;
    const double f = norm(out.force_n);
    if (!std::isfinite(f)) {
      ++s.nonfinite_force_ticks;
    } else {
      s.max_force_n = std::max(s.max_force_n, f);
    }
    if (options.max_force_n > 0.0 && !(f <= options.max_force_n)) ++s.over_limit_ticks;
    const double speed = i == 0 ? 0.0 : norm(pos - last_pos) / dt;
    last_pos = pos;
    s.max_speed_m_per_s = std::max(s.max_speed_m_per_s, speed);
    if (speed > options.max_speed_m_per_s) ++s.jump_ticks;
    ++done;
    const int len = std::snprintf(buf, sizeof buf, "%.9f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u,%lld\n", t,
                                  pos.x, pos.y, pos.z, out.proxy_m.x, out.proxy_m.y, out.proxy_m.z, out.force_n.x,
                                  out.force_n.y, out.force_n.z, out.contacts, static_cast<long long>(ns));
    trace.write(buf, len);
    if (options.row != nullptr)
      options.row(ReplayRow{t, pos, out.proxy_m, out.force_n, out.contacts, ns}, options.row_user);
  }
  s.ticks = done;
  if (tick_ns.empty()) return s;
  std::vector<std::int64_t> sorted = tick_ns;
  std::sort(sorted.begin(), sorted.end());
  auto q = [&](double p) {
    const auto idx = static_cast<std::size_t>(std::ceil(p * static_cast<double>(sorted.size()))) - 1;
    return sorted[std::min(idx, sorted.size() - 1)];
  };
  s.tick_ns_median = q(0.5);
  s.tick_ns_p99 = q(0.99);
  s.tick_ns_max = sorted.back();
  return s;
}

}  // namespace tactus::haptics
