// The HID transport: what a HID driver sees of its device. The real backend wraps hidapi (hidraw);
// sim/hid implements the same interface byte for byte, and ReplayHidTransport plays a capture.
// No hidapi type appears here.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tactus/core/result.hpp"
#include "tactus/drivers/transport.hpp"

namespace tactus::drivers {

/// A HID device: input/output/feature reports plus its report descriptor. Reports are passed as
/// on the wire: when the descriptor uses report IDs the first byte is the ID; otherwise there is
/// no ID byte on input, and output/feature buffers start with a 0 byte (hidapi's convention).
class HidTransport {
 public:
  virtual ~HidTransport() = default;
  HidTransport() = default;
  HidTransport(const HidTransport&) = delete;
  HidTransport& operator=(const HidTransport&) = delete;

  /// Reads the next input report into `report`, waiting at most `timeout_us`. `bytes` is the
  /// report's length; a report longer than the buffer is truncated to it (status ok).
  virtual IoResult read_input(std::span<std::uint8_t> report, std::int64_t timeout_us) noexcept = 0;
  /// Sends an output report (first byte the report ID, or 0).
  virtual IoResult write_output(std::span<const std::uint8_t> report, std::int64_t timeout_us) noexcept = 0;
  /// Reads a feature report; the caller puts the report ID (or 0) in report[0].
  virtual IoResult get_feature(std::span<std::uint8_t> report) noexcept = 0;
  /// Sends a feature report (first byte the report ID, or 0).
  virtual IoResult send_feature(std::span<const std::uint8_t> report) noexcept = 0;
  /// The raw report descriptor (empty when the backend could not read it).
  [[nodiscard]] virtual std::span<const std::uint8_t> report_descriptor() const noexcept = 0;
  /// Opens the device again after `disconnected` (replug). ok when it is back.
  virtual IoStatus reopen() noexcept = 0;
  [[nodiscard]] virtual UsbId id() const noexcept = 0;
  /// Human-readable location ("/dev/hidraw3", "sim 5dt"), for messages.
  [[nodiscard]] virtual std::string describe() const = 0;
};

/// One HID interface found by enumeration.
struct HidDeviceInfo {
  std::string path;  // /dev/hidrawN
  UsbId id;
  std::string serial;
  std::string manufacturer;
  std::string product;
  int interface_number = -1;
  std::uint16_t usage_page = 0;
  std::uint16_t usage = 0;
};

/// Every HID interface hidapi sees, optionally filtered by vendor/product (0 = any).
[[nodiscard]] Result<std::vector<HidDeviceInfo>> enumerate_hid(std::uint16_t vendor_id = 0,
                                                               std::uint16_t product_id = 0);

/// Reads a hidraw node's report descriptor from sysfs
/// (/sys/class/hidraw/hidrawN/device/report_descriptor). `sysfs_root` is for tests.
[[nodiscard]] Result<std::vector<std::uint8_t>> read_hidraw_descriptor(const std::string& hidraw_path,
                                                                       const std::string& sysfs_root = "/sys");

/// The hidapi (hidraw) backend. Move-only; closes the device when destroyed.
class HidrawTransport final : public HidTransport {
 public:
  /// Opens /dev/hidrawN. Permission problems give an error that names the node and the fix.
  [[nodiscard]] static Result<std::unique_ptr<HidrawTransport>> open(const std::string& path);
  /// Opens the first interface with this vendor/product (and serial, when not empty).
  [[nodiscard]] static Result<std::unique_ptr<HidrawTransport>> open(UsbId id, const std::string& serial = {});

  ~HidrawTransport() override;
  HidrawTransport(HidrawTransport&& other) noexcept;
  HidrawTransport& operator=(HidrawTransport&& other) noexcept;

  IoResult read_input(std::span<std::uint8_t> report, std::int64_t timeout_us) noexcept override;
  IoResult write_output(std::span<const std::uint8_t> report, std::int64_t timeout_us) noexcept override;
  IoResult get_feature(std::span<std::uint8_t> report) noexcept override;
  IoResult send_feature(std::span<const std::uint8_t> report) noexcept override;
  [[nodiscard]] std::span<const std::uint8_t> report_descriptor() const noexcept override { return descriptor_; }
  IoStatus reopen() noexcept override;
  [[nodiscard]] UsbId id() const noexcept override { return id_; }
  [[nodiscard]] std::string describe() const override { return path_; }

  /// Gives up ownership of the hidapi handle (returned as an opaque pointer) without closing it.
  [[nodiscard]] void* release() noexcept;

 private:
  HidrawTransport(void* handle, std::string path, UsbId id, std::vector<std::uint8_t> descriptor) noexcept;
  void close() noexcept;
  void* handle_ = nullptr;  // hid_device*, kept opaque so no hidapi type leaks
  std::string path_;
  UsbId id_;
  std::vector<std::uint8_t> descriptor_;
};

}  // namespace tactus::drivers
