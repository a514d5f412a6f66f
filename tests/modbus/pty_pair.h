#ifndef D2DELTA_TESTS_MODBUS_PTY_PAIR_H_
#define D2DELTA_TESTS_MODBUS_PTY_PAIR_H_

// A connected pair of pseudo-terminals from `socat -d -d pty,raw,echo=0
// pty,raw,echo=0`, for Modbus RTU tests without hardware: what one end
// writes the other reads. The two /dev/pts paths are parsed from socat's
// stderr; the socat process (ours) is killed by its pid on destruction.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

extern char** environ;

namespace d2delta::modbus::test_util {

class PtyPair {
 public:
  /// nullptr if socat is not installed or did not start within `timeout`;
  /// `why` says which.
  static std::unique_ptr<PtyPair> Start(
      std::string* why,
      std::chrono::milliseconds timeout = std::chrono::milliseconds(20000)) {
    if (access("/usr/bin/socat", X_OK) != 0 &&
        access("/bin/socat", X_OK) != 0 &&
        access("/usr/local/bin/socat", X_OK) != 0) {
      *why = "socat is not installed";
      return nullptr;
    }
    int err_pipe[2];
    if (pipe2(err_pipe, O_CLOEXEC) != 0) {
      *why = std::string("pipe: ") + std::strerror(errno);
      return nullptr;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, err_pipe[1], STDERR_FILENO);
    const char* argv[] = {"socat",          "-d",   "-d", "pty,raw,echo=0",
                          "pty,raw,echo=0", nullptr};
    pid_t pid = -1;
    const int rc = posix_spawnp(&pid, "socat", &actions, nullptr,
                                const_cast<char* const*>(argv), environ);
    posix_spawn_file_actions_destroy(&actions);
    close(err_pipe[1]);
    if (rc != 0) {
      close(err_pipe[0]);
      *why = std::string("cannot start socat: ") + std::strerror(rc);
      return nullptr;
    }
    std::unique_ptr<PtyPair> pair(new PtyPair(pid, err_pipe[0]));
    // "... N PTY is /dev/pts/3" twice, then "starting data transfer loop".
    std::string text;
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (pair->paths_.size() < 2 ||
           text.find("starting data transfer loop") == std::string::npos) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        *why = "socat did not report its ptys in time: " + text;
        return nullptr;
      }
      pollfd p{err_pipe[0], POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char buf[512];
      const ssize_t n = read(err_pipe[0], buf, sizeof(buf));
      if (n <= 0) {
        *why = "socat exited: " + text;
        return nullptr;
      }
      text.append(buf, static_cast<size_t>(n));
      pair->paths_.clear();
      for (size_t at = text.find("PTY is "); at != std::string::npos;
           at = text.find("PTY is ", at + 1)) {
        const size_t start = at + 7;
        const size_t end = text.find_first_of("\r\n", start);
        if (end == std::string::npos) break;
        pair->paths_.push_back(text.substr(start, end - start));
      }
    }
    return pair;
  }

  ~PtyPair() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      int status = 0;
      waitpid(pid_, &status, 0);
    }
    if (err_fd_ >= 0) close(err_fd_);
  }

  const std::string& first() const { return paths_[0]; }
  const std::string& second() const { return paths_[1]; }

 private:
  PtyPair(pid_t pid, int err_fd) : pid_(pid), err_fd_(err_fd) {}

  pid_t pid_;
  int err_fd_;
  std::vector<std::string> paths_;
};

}  // namespace d2delta::modbus::test_util

#endif  // D2DELTA_TESTS_MODBUS_PTY_PAIR_H_
