#include "tactus/sim/hid_sim_device.hpp"

#include <algorithm>

namespace tactus::sim {

using drivers::IoResult;
using drivers::IoStatus;

class SimHidDevice::Transport final : public drivers::HidTransport {
 public:
  Transport(std::shared_ptr<SimHidDevice> dev, std::uint64_t generation, std::uint64_t first_index)
      : dev_(std::move(dev)), generation_(generation), next_index_(first_index) {}

  IoResult read_input(std::span<std::uint8_t> report, std::int64_t timeout_us) noexcept override {
    return dev_->read_for(generation_, next_index_, report, timeout_us);
  }
  IoResult write_output(std::span<const std::uint8_t> report, std::int64_t) noexcept override {
    return record(report);
  }
  IoResult get_feature(std::span<std::uint8_t> /*report*/) noexcept override {
    std::lock_guard lock(dev_->mutex_);
    if (!alive()) return {IoStatus::disconnected, 0};
    return {IoStatus::error, 0};  // the simulated devices have no feature reports
  }
  IoResult send_feature(std::span<const std::uint8_t> report) noexcept override { return record(report); }
  [[nodiscard]] std::span<const std::uint8_t> report_descriptor() const noexcept override {
    return dev_->config_.descriptor;
  }
  IoStatus reopen() noexcept override {
    std::lock_guard lock(dev_->mutex_);
    if (!dev_->plugged_) return IoStatus::disconnected;
    if (dev_->denied_) return IoStatus::access;
    generation_ = dev_->generation_;
    next_index_ = dev_->current_index_locked();
    dev_->counters_.opens += 1;
    return IoStatus::ok;
  }
  [[nodiscard]] drivers::UsbId id() const noexcept override { return dev_->config_.id; }
  [[nodiscard]] std::string describe() const override { return "sim " + dev_->config_.name; }

 private:
  bool alive() const noexcept { return dev_->plugged_ && generation_ == dev_->generation_; }
  IoResult record(std::span<const std::uint8_t> report) noexcept {
    std::lock_guard lock(dev_->mutex_);
    if (!alive()) return {IoStatus::disconnected, 0};
    try {
      dev_->outputs_.emplace_back(report.begin(), report.end());
    } catch (const std::bad_alloc&) {
      return {IoStatus::error, 0};
    }
    dev_->counters_.outputs += 1;
    return {IoStatus::ok, report.size()};
  }
  std::shared_ptr<SimHidDevice> dev_;
  std::uint64_t generation_;
  std::uint64_t next_index_;
};

std::shared_ptr<SimHidDevice> SimHidDevice::make(SimHidConfig config, Clock& clock) {
  return std::shared_ptr<SimHidDevice>(new SimHidDevice(std::move(config), clock));
}

SimHidDevice::SimHidDevice(SimHidConfig config, Clock& clock)
    : config_(std::move(config)), clock_(clock), t0_ns_(clock.now_ns()) {
  if (config_.report_period_ns <= 0) config_.report_period_ns = 1'000'000;
  if (config_.queue_reports == 0) config_.queue_reports = 1;
}

std::uint64_t SimHidDevice::current_index_locked() const {
  const std::int64_t since = clock_.now_ns() - latency_ns_ - t0_ns_;
  return since < 0 ? 0 : static_cast<std::uint64_t>(since / config_.report_period_ns) + 1;
}

Result<std::unique_ptr<drivers::HidTransport>> SimHidDevice::open() {
  std::lock_guard lock(mutex_);
  if (!plugged_) return Error{"sim " + config_.name + ": no such device (unplugged)"};
  if (denied_) return Error{"sim " + config_.name + ": permission denied (install the udev rules)"};
  counters_.opens += 1;
  return std::unique_ptr<drivers::HidTransport>(new Transport(shared_from_this(), generation_, current_index_locked()));
}

IoResult SimHidDevice::read_for(std::uint64_t generation, std::uint64_t& next_index, std::span<std::uint8_t> out,
                                std::int64_t timeout_us) {
  // Report k is sampled at t0 + k·period and delivered `latency` later.
  const auto due_of = [&](std::uint64_t k) {
    return t0_ns_ + static_cast<std::int64_t>(k) * config_.report_period_ns + latency_ns_;
  };
  std::int64_t deadline = 0;
  {
    std::lock_guard lock(mutex_);
    if (!plugged_ || generation != generation_) return {IoStatus::disconnected, 0};
    const std::int64_t now = clock_.now_ns();
    if (!stalled_ && due_of(next_index) <= now) return deliver_locked(next_index, out);
    deadline = now + std::max<std::int64_t>(timeout_us, 0) * 1000;
    if (!stalled_) deadline = std::min(deadline, due_of(next_index));
  }
  clock_.sleep_until_ns(deadline);
  std::lock_guard lock(mutex_);
  if (!plugged_ || generation != generation_) return {IoStatus::disconnected, 0};
  if (stalled_ || due_of(next_index) > clock_.now_ns()) return {IoStatus::timeout, 0};
  return deliver_locked(next_index, out);
}

IoResult SimHidDevice::deliver_locked(std::uint64_t& next_index, std::span<std::uint8_t> out) {
  // Overrun: keep only the newest queue_reports reports, as the kernel buffer would.
  const std::uint64_t newest = current_index_locked() - 1;
  if (newest >= next_index + config_.queue_reports) {
    const std::uint64_t skip = newest - next_index - config_.queue_reports + 1;
    counters_.reports_dropped += skip;
    next_index += skip;
  }
  const std::int64_t t_sample = static_cast<std::int64_t>(next_index) * config_.report_period_ns;
  scratch_.clear();
  if (config_.generate) config_.generate(t_sample, scratch_);
  next_index += 1;
  if (garbage_left_ > 0) {
    garbage_left_ -= 1;
    for (auto& b : scratch_) {
      rng_ ^= rng_ << 13;
      rng_ ^= rng_ >> 7;
      rng_ ^= rng_ << 17;
      b = static_cast<std::uint8_t>(rng_ >> 24);
    }
  } else if (short_left_ > 0) {
    short_left_ -= 1;
    scratch_.resize(std::min(scratch_.size(), short_bytes_));
  }
  const std::size_t n = std::min(out.size(), scratch_.size());
  std::copy_n(scratch_.begin(), n, out.begin());
  counters_.reports_sent += 1;
  return {IoStatus::ok, n};
}

void SimHidDevice::unplug() {
  std::lock_guard lock(mutex_);
  plugged_ = false;
  generation_ += 1;
}

void SimHidDevice::replug() {
  std::lock_guard lock(mutex_);
  plugged_ = true;
}

void SimHidDevice::set_stalled(bool stalled) {
  std::lock_guard lock(mutex_);
  stalled_ = stalled;
}

void SimHidDevice::set_permission_denied(bool denied) {
  std::lock_guard lock(mutex_);
  denied_ = denied;
}

void SimHidDevice::set_latency_ns(std::int64_t latency_ns) {
  std::lock_guard lock(mutex_);
  latency_ns_ = std::max<std::int64_t>(latency_ns, 0);
}

void SimHidDevice::inject_garbage(int n) {
  std::lock_guard lock(mutex_);
  garbage_left_ = std::max(n, 0);
}

void SimHidDevice::inject_short(int n, std::size_t bytes) {
  std::lock_guard lock(mutex_);
  short_left_ = std::max(n, 0);
  short_bytes_ = bytes;
}

bool SimHidDevice::plugged() const {
  std::lock_guard lock(mutex_);
  return plugged_;
}

SimHidCounters SimHidDevice::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

std::vector<std::vector<std::uint8_t>> SimHidDevice::outputs() const {
  std::lock_guard lock(mutex_);
  return outputs_;
}

}  // namespace tactus::sim
