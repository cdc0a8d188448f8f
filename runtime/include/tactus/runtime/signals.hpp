// Ctrl-C and SIGTERM end a session cleanly: the handler only sets a flag; the session stops its
// loops, zeroes the force and writes every requested output before exiting.
#pragma once

#include <atomic>

namespace tactus::runtime {

/// Installs SIGINT/SIGTERM handlers (once) and returns the flag they set.
const std::atomic<bool>& install_stop_signals();
/// Which signal stopped us (0 = none).
int stop_signal() noexcept;

}  // namespace tactus::runtime
