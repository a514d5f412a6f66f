#include "d2delta/runtime/audit_log.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <utility>

#include "absl/strings/str_cat.h"
#include "d2delta/util/json_text.h"

namespace d2delta::runtime {

using util::JsonQuote;

bool AuditLog::Options::IsValid(std::string* why) const {
  std::string reason;
  if (path.empty()) {
    reason = "audit: path is empty";
  } else if (max_file_bytes < 4096) {
    reason = absl::StrCat("audit.max_file_bytes = ", max_file_bytes,
                          " must be >= 4096");
  } else if (files_kept < 1 || files_kept > 100) {
    reason =
        absl::StrCat("audit.files_kept = ", files_kept, " must be in [1, 100]");
  }
  if (why != nullptr) *why = reason;
  return reason.empty();
}

absl::StatusOr<std::unique_ptr<AuditLog>> AuditLog::Open(
    const Options& options) {
  std::string why;
  if (!options.IsValid(&why)) return absl::InvalidArgumentError(why);
  std::unique_ptr<AuditLog> log(new AuditLog(options));
  std::lock_guard<std::mutex> lock(log->mu_);
  if (absl::Status s = log->OpenFileLocked(); !s.ok()) return s;
  return log;
}

AuditLog::~AuditLog() {
  if (fd_ >= 0) ::close(fd_);
}

absl::Status AuditLog::OpenFileLocked() {
  fd_ = ::open(options_.path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC,
               0640);
  if (fd_ < 0) {
    return absl::FailedPreconditionError(
        absl::StrCat("audit log \"", options_.path,
                     "\" cannot be opened: ", std::strerror(errno)));
  }
  struct stat st {};
  size_ = ::fstat(fd_, &st) == 0 ? st.st_size : 0;
  return absl::OkStatus();
}

absl::Status AuditLog::RotateLocked() {
  ::close(fd_);
  fd_ = -1;
  // audit.log.(k) -> .(k+1), the oldest dropped; audit.log -> .1.
  const std::string oldest =
      absl::StrCat(options_.path, ".", options_.files_kept);
  std::remove(oldest.c_str());
  for (int k = options_.files_kept - 1; k >= 1; --k) {
    const std::string from = absl::StrCat(options_.path, ".", k);
    const std::string to = absl::StrCat(options_.path, ".", k + 1);
    std::rename(from.c_str(), to.c_str());  // missing ones: nothing to do
  }
  std::rename(options_.path.c_str(), absl::StrCat(options_.path, ".1").c_str());
  return OpenFileLocked();
}

std::string AuditLog::Format(const AuditEntry& e) {
  return absl::StrCat("{\"time\":",
                      util::JsonQuote(absl::FormatTime(
                          "%Y-%m-%dT%H:%M:%E6SZ", e.time, absl::UTCTimeZone())),
                      ",\"caller\":", util::JsonQuote(e.caller),
                      ",\"peer\":", util::JsonQuote(e.peer),
                      ",\"method\":", util::JsonQuote(e.method), ",\"code\":",
                      util::JsonQuote(absl::StatusCodeToString(e.code)),
                      ",\"message\":", util::JsonQuote(e.message),
                      ",\"request\":", util::JsonQuote(e.request),
                      ",\"response\":", util::JsonQuote(e.response), "}");
}

absl::Status AuditLog::Record(const AuditEntry& entry) {
  const std::string line = Format(entry) + "\n";
  std::lock_guard<std::mutex> lock(mu_);
  absl::Status status;
  if (fd_ < 0) status = OpenFileLocked();
  if (status.ok()) {
    const ssize_t n = ::write(fd_, line.data(), line.size());
    if (n != static_cast<ssize_t>(line.size())) {
      status = absl::DataLossError(absl::StrCat(
          "audit log \"", options_.path,
          "\": write failed: ", n < 0 ? std::strerror(errno) : "short write"));
    } else {
      size_ += n;
      ++lines_;
      if (size_ >= options_.max_file_bytes) status = RotateLocked();
    }
  }
  if (!status.ok()) ++errors_;
  return status;
}

int64_t AuditLog::lines_written() const {
  std::lock_guard<std::mutex> lock(mu_);
  return lines_;
}

int64_t AuditLog::write_errors() const {
  std::lock_guard<std::mutex> lock(mu_);
  return errors_;
}

}  // namespace d2delta::runtime
