#ifndef D2DELTA_RUNTIME_AUDIT_LOG_H_
#define D2DELTA_RUNTIME_AUDIT_LOG_H_

/// @file
/// The audit trail (docs/security.md): one JSON line per call that changes
/// the robot or its data (every method whose least role is operator or
/// admin, and Stop), whatever its result, denials included. Who, what, the
/// result. Persisted in the state directory (audit.log) and rotated by size
/// (audit.log.1 ... audit.log.N, newest first).

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"

namespace d2delta::runtime {

struct AuditEntry {
  absl::Time time;
  /// The caller's name ("anonymous" without authentication; "(none)" or
  /// "(unknown token)" when refused before it was known).
  std::string caller;
  std::string peer;
  /// "d2delta.v1.MotionService/MoveLinear".
  std::string method;
  absl::StatusCode code = absl::StatusCode::kOk;
  /// The error message when not OK.
  std::string message;
  /// Short text forms of the request and response (truncated).
  std::string request;
  std::string response;
};

class AuditLog {
 public:
  struct Options {
    /// The file written; rotated ones get ".1", ".2", ...
    std::string path;
    /// A file is rotated once it reaches this size.
    int64_t max_file_bytes = 10 << 20;
    /// Rotated files kept besides the current one.
    int files_kept = 5;
    /// @return false with the reason in `why` (may be null).
    bool IsValid(std::string* why) const;
  };

  /// Opens (appends to) options.path. @return INVALID_ARGUMENT for invalid
  /// options, FAILED_PRECONDITION if the file cannot be opened.
  static absl::StatusOr<std::unique_ptr<AuditLog>> Open(const Options& options);
  ~AuditLog();
  AuditLog(const AuditLog&) = delete;
  AuditLog& operator=(const AuditLog&) = delete;

  /// Appends one line (a single write, so lines never interleave) and
  /// rotates when the file is full. Thread-safe. A failed write is counted
  /// and returned; the call being audited is not affected by it.
  absl::Status Record(const AuditEntry& entry);

  /// The line Record writes for `entry`, without the newline.
  static std::string Format(const AuditEntry& entry);

  int64_t lines_written() const;
  int64_t write_errors() const;

 private:
  explicit AuditLog(Options options) : options_(std::move(options)) {}
  absl::Status OpenFileLocked();
  absl::Status RotateLocked();

  const Options options_;
  mutable std::mutex mu_;
  int fd_ = -1;         // guarded by mu_
  int64_t size_ = 0;    // guarded by mu_
  int64_t lines_ = 0;   // guarded by mu_
  int64_t errors_ = 0;  // guarded by mu_
};

}  // namespace d2delta::runtime

#endif  // D2DELTA_RUNTIME_AUDIT_LOG_H_
