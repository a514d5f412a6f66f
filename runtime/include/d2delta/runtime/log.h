#ifndef D2DELTA_RUNTIME_LOG_H_
#define D2DELTA_RUNTIME_LOG_H_

/// @file
/// A small structured logger: one line per event on stderr,
/// "2026-12-13T12:00:00.123Z info  event key=value ...". Thread-safe; the
/// level is set once at start.

#include <atomic>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace d2delta::runtime {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3 };

/// "debug", "info", "warning", "error". @return INVALID_ARGUMENT otherwise.
absl::StatusOr<LogLevel> ParseLogLevel(absl::string_view text);

class Logger {
 public:
  explicit Logger(LogLevel level = LogLevel::kInfo) : level_(level) {}

  bool Enabled(LogLevel level) const { return level >= level_.load(); }
  void set_level(LogLevel level) { level_.store(level); }

  /// Writes "<time> <level> <event> <fields>" if `level` is enabled.
  void Log(LogLevel level, absl::string_view event,
           absl::string_view fields = "") const;
  void Info(absl::string_view event, absl::string_view fields = "") const {
    Log(LogLevel::kInfo, event, fields);
  }
  void Debug(absl::string_view event, absl::string_view fields = "") const {
    Log(LogLevel::kDebug, event, fields);
  }
  void Warning(absl::string_view event, absl::string_view fields = "") const {
    Log(LogLevel::kWarning, event, fields);
  }
  void Error(absl::string_view event, absl::string_view fields = "") const {
    Log(LogLevel::kError, event, fields);
  }

 private:
  std::atomic<LogLevel> level_;
};

}  // namespace d2delta::runtime

#endif  // D2DELTA_RUNTIME_LOG_H_
