#include "tactus/runtime/report.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string_view>
#include <system_error>
#include <utility>

namespace tactus::runtime {

nlohmann::json distribution_us(const Histogram& h) {
  const Percentiles p = h.summary(1000.0);
  return {{"p50", p.p50}, {"p90", p.p90},   {"p99", p.p99},    {"p999", p.p999},
          {"max", p.max}, {"mean", p.mean}, {"count", p.count}};
}

nlohmann::json session_json(const SessionReport& r) {
  nlohmann::json j;
  j["haptic_hz"] = r.haptic_hz;
  j["render_hz"] = r.render_hz;
  j["render_target_hz"] = r.render_target_hz;
  j["frames"] = r.frames;
  j["dropped_frames"] = r.dropped_frames;
  j["scheduling"] = r.grant.scheduling;
  j["realtime"] = {
      {"scheduling", r.grant.scheduling},
      {"memory_locked", r.grant.memory_locked},
      {"timer_slack_ns", r.grant.timer_slack_ns},
      {"pinned_cpu", r.grant.pinned_cpu},
      {"affinity", r.grant.affinity},
      {"cpu_dma_latency", r.cpu_latency},
      {"other_threads_moved", r.isolation.moved},
      {"other_threads_affinity", r.isolation.others},
      {"notes", r.grant.notes + (r.grant.notes.empty() || r.isolation.notes.empty() ? "" : "; ") + r.isolation.notes}};
  j["haptic_ticks"] = r.haptic.ticks;
  if (r.trace_rows > 0 || r.trace_refused > 0) j["trace"] = {{"rows", r.trace_rows}, {"refused", r.trace_refused}};
  j["haptic_missed_periods"] = r.haptic.missed;
  j["haptic_overruns"] = r.haptic.overruns;
  auto put = [&](const char* key, const Histogram& h) {
    if (h.count() > 0) j[key] = distribution_us(h);
  };
  put("haptic_period_error_us", r.haptic.period_error_ns);
  put("tick_compute_us", r.haptic.tick_compute_ns);
  if (r.bodies > 0) {
    j["physics"] = {{"bodies", r.bodies},
                    {"steps", r.physics.ticks},
                    {"hz", r.physics.achieved_hz},
                    {"missed_periods", r.physics.missed},
                    {"speeds_clamped", r.physics_speeds_clamped},
                    {"pushes_clamped", r.physics_pushes_clamped},
                    {"pushes_dropped", r.physics_pushes_dropped},
                    {"grasps", r.grasps},
                    {"releases", r.releases}};
    if (r.physics.tick_compute_ns.count() > 0) j["physics"]["step_us"] = distribution_us(r.physics.tick_compute_ns);
  }
  put("input_to_force_us", r.input_to_force_ns);
  put("motion_to_photon_us", r.motion_to_photon_ns);
  put("frame_time_us", r.frame_time_ns);
  put("render_work_us", r.render_work_ns);
  if (r.adaptive.enabled) {
    j["adaptive"] = {
        {"holding_fraction", r.adaptive.holding_fraction}, {"lod_error_px", r.adaptive.lod_error_px},
        {"resolution_scale", r.adaptive.resolution_scale}, {"min_resolution_scale", r.adaptive.min_resolution_scale},
        {"paying_error_px", r.adaptive.paying_error_px},   {"max_paying_error_px", r.adaptive.max_paying_error_px}};
  }
  j["display"] = r.display;
  j["limiter"] = {{"clamped", r.limiter_clamped},
                  {"nonfinite", r.limiter_nonfinite},
                  {"stale", r.limiter_stale},
                  {"watchdog_trips", r.watchdog_trips}};
  j["device_lost_ticks"] = r.device_lost_ticks;
  j["max_force_n"] = r.max_force_n;
  j["max_force_limit_n"] = r.max_force_limit_n;
  if (r.finger_servos) j["max_finger_force01"] = r.max_finger_force01;
  if (r.frame_png) j["frame_png"] = r.frame_png->string();
  if (!r.render_error.empty()) j["render_error"] = r.render_error;
  return j;
}

Status write_file_atomically(const std::filesystem::path& path, const std::function<void(std::FILE*)>& body) {
  // `body` formats into memory; the output layer then writes it (temporary file, fsync, rename, or
  // in place for a device) and reports any failed write.
  char* data = nullptr;
  std::size_t size = 0;
  std::FILE* mem = ::open_memstream(&data, &size);
  if (mem == nullptr) return Error{path.string() + ": out of memory", ErrorCode::internal};
  body(mem);
  std::fclose(mem);
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  Status st = write_output_file(path, std::string_view(data, size), "file");
  std::free(data);  // NOLINT(cppcoreguidelines-no-malloc): open_memstream's buffer
  return st;
}

Result<TickCsvWriter> TickCsvWriter::open(const std::filesystem::path& path) {
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  auto f = OutputFile::open(path, "trace CSV");
  if (!f) return f.error();
  f->write(
      "t,device_x,device_y,device_z,proxy_x,proxy_y,proxy_z,force_x,force_y,force_z,contacts,state,"
      "input_to_force_us,late_us,tick_us\n");
  return TickCsvWriter(std::make_unique<OutputFile>(std::move(f).value()), path);
}

TickCsvWriter::TickCsvWriter(TickCsvWriter&& o) noexcept
    : f_(std::move(o.f_)), path_(std::move(o.path_)), t0_(o.t0_), rows_(o.rows_) {}

TickCsvWriter::~TickCsvWriter() {
  if (f_ != nullptr) (void)close();
}

void TickCsvWriter::discard() noexcept {
  if (f_ == nullptr) return;
  f_->discard();
  f_.reset();
}

void TickCsvWriter::write(const TickRecord& r) {
  if (f_ == nullptr) return;
  if (t0_ < 0) t0_ = r.t_wake_ns;
  char buf[512];
  int n = std::snprintf(buf, sizeof buf, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.6g,%.6g,%.6g,%u,%d,%.3f,",
                        static_cast<double>(r.t_wake_ns - t0_) * 1e-9, r.device_m.x, r.device_m.y, r.device_m.z,
                        r.proxy_m.x, r.proxy_m.y, r.proxy_m.z, r.force_n.x, r.force_n.y, r.force_n.z, r.contacts,
                        static_cast<int>(r.state), static_cast<double>(r.t_force_ns - r.t_sample_ns) * 1e-3);
  auto room = [&] { return n < 0 ? std::size_t{0} : sizeof buf - std::min(sizeof buf, static_cast<std::size_t>(n)); };
  if (r.t_deadline_ns > 0 && room() > 0)
    n += std::snprintf(buf + n, room(), "%.3f", static_cast<double>(r.t_wake_ns - r.t_deadline_ns) * 1e-3);
  if (room() > 0)
    n += std::snprintf(buf + n, room(), ",%.3f\n", static_cast<double>(r.t_force_ns - r.t_wake_ns) * 1e-3);
  if (n > 0) f_->write(std::string_view(buf, std::min(sizeof buf - 1, static_cast<std::size_t>(n))));
  ++rows_;
}

Status TickCsvWriter::close() {
  if (f_ == nullptr) return Error{path_.string() + ": already closed", ErrorCode::internal};
  Status st = f_->commit();
  f_.reset();
  return st;
}

Status write_json_file(const std::filesystem::path& path, const nlohmann::json& j) {
  return write_file_atomically(path, [&](std::FILE* f) {
    const std::string text = j.dump(2) + "\n";
    std::fwrite(text.data(), 1, text.size(), f);
  });
}

}  // namespace tactus::runtime
