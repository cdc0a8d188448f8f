// A private X server for the window tests: Xvfb started on a display number it picks itself
// (-displayfd), killed when the test process ends (and by the kernel if the process dies first).
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>

namespace tactus::render::test {

/// The Xvfb executable on PATH, if any.
inline std::optional<std::string> find_xvfb() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) continue;
    const std::string candidate = dir + "/Xvfb";
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return std::nullopt;
}

class XvfbServer {
 public:
  XvfbServer() = default;
  XvfbServer(const XvfbServer&) = delete;
  XvfbServer& operator=(const XvfbServer&) = delete;
  ~XvfbServer() { stop(); }

  /// Starts `binary` with a 1024×768×24 screen and waits (at most `timeout`) for it to report its
  /// display. On success DISPLAY names it. Returns an empty string or the reason it failed.
  std::string start(const std::string& binary, std::chrono::milliseconds timeout = std::chrono::seconds(15)) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) return "pipe2 failed";
    char log_template[] = "/tmp/tactus-xvfb-XXXXXX";
    const int log_fd = ::mkostemp(log_template, O_CLOEXEC);
    if (log_fd < 0) return "cannot create the Xvfb log file";
    log_path_ = log_template;
    const std::string fd_arg = std::to_string(fds[1]);
    const pid_t pid = ::fork();
    if (pid < 0) return "fork failed";
    if (pid == 0) {
      // Child: die with the test process; keep the display pipe open across exec.
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      ::fcntl(fds[1], F_SETFD, 0);
      ::dup2(log_fd, STDOUT_FILENO);
      ::dup2(log_fd, STDERR_FILENO);
      ::execl(binary.c_str(), binary.c_str(), "-displayfd", fd_arg.c_str(), "-nolisten", "tcp", "-noreset", "-screen",
              "0", "1024x768x24", static_cast<char*>(nullptr));
      ::_exit(127);
    }
    pid_ = pid;
    ::close(fds[1]);
    ::close(log_fd);
    std::string number;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        ::close(fds[0]);
        const std::string why =
            "Xvfb did not report a display within " + std::to_string(timeout.count()) + " ms" + log_tail();
        stop();
        return why;
      }
      pollfd p{fds[0], POLLIN, 0};
      const int r = ::poll(&p, 1, static_cast<int>(left.count()));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) continue;
      char c = 0;
      const ssize_t n = ::read(fds[0], &c, 1);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {  // EOF: Xvfb exited before reporting a display
        ::close(fds[0]);
        const std::string why = "Xvfb exited before it reported a display" + log_tail();
        stop();
        return why;
      }
      if (c == '\n') break;
      number.push_back(c);
    }
    ::close(fds[0]);
    if (number.empty()) return "Xvfb reported an empty display number";
    display_ = ":" + number;
    ::setenv("DISPLAY", display_.c_str(), 1);
    ::unsetenv("WAYLAND_DISPLAY");
    ::setenv("LIBGL_ALWAYS_SOFTWARE", "1", 0);
    return {};
  }

  void stop() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      int status = 0;
      for (int i = 0; i < 200; ++i) {  // up to 2 s, then SIGKILL
        if (::waitpid(pid_, &status, WNOHANG) == pid_) {
          pid_ = -1;
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      if (pid_ > 0) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        pid_ = -1;
      }
    }
    if (!log_path_.empty()) {
      ::unlink(log_path_.c_str());
      log_path_.clear();
    }
  }

  [[nodiscard]] const std::string& display() const noexcept { return display_; }

 private:
  [[nodiscard]] std::string log_tail() const {
    std::ifstream in(log_path_);
    std::stringstream ss;
    ss << in.rdbuf();
    std::string s = ss.str();
    if (s.size() > 600) s = s.substr(s.size() - 600);
    return s.empty() ? std::string{} : ": " + s;
  }

  pid_t pid_ = -1;
  std::string display_;
  std::string log_path_;
};

}  // namespace tactus::render::test
