#include "d2delta/util/error_info.h"

#include "absl/strings/cord.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"

namespace d2delta::util {
namespace {

constexpr char kReasonUrl[] = "type.d2delta.dev/d2delta.core.ErrorReason";
constexpr char kFieldUrl[] = "type.d2delta.dev/d2delta.core.ErrorField";

std::string Payload(const absl::Status& status, const char* url) {
  const auto p = status.GetPayload(url);
  return p.has_value() ? std::string(*p) : std::string();
}

}  // namespace

absl::Status WithErrorInfo(absl::Status status, const std::string& reason,
                           const std::string& field) {
  if (status.ok()) return status;
  status.SetPayload(kReasonUrl, absl::Cord(reason));
  if (!field.empty()) status.SetPayload(kFieldUrl, absl::Cord(field));
  return status;
}

std::string ErrorReason(const absl::Status& status) {
  return Payload(status, kReasonUrl);
}

std::string ErrorField(const absl::Status& status) {
  return Payload(status, kFieldUrl);
}

absl::Status InvalidField(absl::string_view path, absl::string_view message) {
  return WithErrorInfo(absl::InvalidArgumentError(message), kReasonInvalidValue,
                       std::string(path));
}

absl::Status WithFieldPrefix(absl::Status status, absl::string_view prefix) {
  if (status.ok() || prefix.empty()) return status;
  const std::string field = ErrorField(status);
  if (field.empty()) return status;
  const std::string path = absl::StrCat(prefix, ".", field);
  std::string message(status.message());
  if (absl::StartsWith(message, field)) {
    message = absl::StrCat(prefix, ".", message);
  }
  absl::Status out(status.code(), message);
  return WithErrorInfo(out, ErrorReason(status), path);
}

}  // namespace d2delta::util
