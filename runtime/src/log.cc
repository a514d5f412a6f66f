#include "d2delta/runtime/log.h"

#include <cstdio>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"

namespace d2delta::runtime {

absl::StatusOr<LogLevel> ParseLogLevel(absl::string_view text) {
  if (text == "debug") return LogLevel::kDebug;
  if (text == "info") return LogLevel::kInfo;
  if (text == "warning") return LogLevel::kWarning;
  if (text == "error") return LogLevel::kError;
  return absl::InvalidArgumentError(absl::StrCat(
      "log_level = \"", text, "\" is not one of debug, info, warning, error"));
}

void Logger::Log(LogLevel level, absl::string_view event,
                 absl::string_view fields) const {
  if (!Enabled(level)) return;
  static constexpr const char* kNames[] = {"debug", "info ", "warn ", "error"};
  const std::string line =
      absl::StrCat(absl::FormatTime("%Y-%m-%dT%H:%M:%E3SZ", absl::Now(),
                                    absl::UTCTimeZone()),
                   " ", kNames[static_cast<int>(level)], " ", event,
                   fields.empty() ? "" : " ", fields, "\n");
  // One fwrite per line: lines from different threads do not interleave.
  std::fwrite(line.data(), 1, line.size(), stderr);
}

}  // namespace d2delta::runtime
