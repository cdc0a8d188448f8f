// A simulated HID device: a report descriptor, input reports produced at a fixed rate from the
// injected clock, and switchable faults. open() hands out HidTransport objects that speak to it
// exactly as a hidraw node would, so a driver runs unchanged against it.
//
// Faults: unplug (open transports read `disconnected` and stay dead, like a hidraw fd after the
// device left; reopen() fails until replug), stall (reads time out), garbage and short reports
// (the next N reports), permission denied on open/reopen, added latency (each report is delivered
// that much later than it was sampled).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "tactus/core/clock.hpp"
#include "tactus/core/result.hpp"
#include "tactus/drivers/hid_transport.hpp"

namespace tactus::sim {

struct SimHidConfig {
  std::string name = "sim hid";
  drivers::UsbId id;
  std::vector<std::uint8_t> descriptor;
  std::int64_t report_period_ns = 10'000'000;  // 100 Hz
  std::size_t queue_reports = 64;              // like the hidraw buffer: older reports are dropped
  /// Fills the input report sampled at `t_ns` (since the device was created).
  std::function<void(std::int64_t t_ns, std::vector<std::uint8_t>& report)> generate;
};

struct SimHidCounters {
  std::uint64_t reports_sent = 0;
  std::uint64_t reports_dropped = 0;  // overrun: the reader was too slow
  std::uint64_t outputs = 0;
  std::uint64_t opens = 0;
};

class SimHidDevice : public std::enable_shared_from_this<SimHidDevice> {
 public:
  /// Create through make(): transports keep the device alive through a shared pointer.
  [[nodiscard]] static std::shared_ptr<SimHidDevice> make(SimHidConfig config, Clock& clock);

  /// A new transport to the device: fails like hidraw when unplugged or permission is denied.
  [[nodiscard]] Result<std::unique_ptr<drivers::HidTransport>> open();

  void unplug();
  void replug();
  void set_stalled(bool stalled);
  void set_permission_denied(bool denied);
  void set_latency_ns(std::int64_t latency_ns);
  /// The next `n` reports are random bytes (of the normal length).
  void inject_garbage(int n);
  /// The next `n` reports are cut to `bytes` bytes.
  void inject_short(int n, std::size_t bytes);

  [[nodiscard]] bool plugged() const;
  [[nodiscard]] SimHidCounters counters() const;
  /// Output and feature reports the driver sent, in order.
  [[nodiscard]] std::vector<std::vector<std::uint8_t>> outputs() const;
  [[nodiscard]] const SimHidConfig& config() const noexcept { return config_; }
  [[nodiscard]] Clock& clock() const noexcept { return clock_; }

 private:
  class Transport;
  friend class Transport;
  SimHidDevice(SimHidConfig config, Clock& clock);

  // Transport calls (under mutex_).
  drivers::IoResult read_for(std::uint64_t generation, std::uint64_t& next_index, std::span<std::uint8_t> out,
                             std::int64_t timeout_us);
  drivers::IoResult deliver_locked(std::uint64_t& next_index, std::span<std::uint8_t> out);
  [[nodiscard]] std::uint64_t current_index_locked() const;

  SimHidConfig config_;
  Clock& clock_;
  std::int64_t t0_ns_;
  mutable std::mutex mutex_;
  bool plugged_ = true;
  bool stalled_ = false;
  bool denied_ = false;
  std::int64_t latency_ns_ = 0;
  int garbage_left_ = 0;
  int short_left_ = 0;
  std::size_t short_bytes_ = 0;
  std::uint64_t generation_ = 0;  // bumped by unplug: transports of an older generation are dead
  std::uint64_t rng_ = 0x9E3779B97F4A7C15ull;
  SimHidCounters counters_;
  std::vector<std::vector<std::uint8_t>> outputs_;
  std::vector<std::uint8_t> scratch_;
};

}  // namespace tactus::sim
