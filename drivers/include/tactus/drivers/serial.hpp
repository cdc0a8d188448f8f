// termios backend of SerialTransport: raw 8N1, no flow control, non-blocking with poll() timeouts.
#pragma once

#include <memory>
#include <string>

#include "tactus/core/result.hpp"
#include "tactus/drivers/transport.hpp"

namespace tactus::drivers {

/// Opens a tty (/dev/ttyUSB0, /dev/ttyACM0, a pty slave) at `baud` (a standard rate). On EACCES
/// the message says how to get access (the udev rule, or the dialout group).
[[nodiscard]] Result<std::unique_ptr<SerialTransport>> open_serial(const std::string& path, int baud);

}  // namespace tactus::drivers
