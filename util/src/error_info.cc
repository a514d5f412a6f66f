#include "d2delta/util/error_info.h"

#include "absl/strings/cord.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"

namespace d2delta::util {
namespace {

constexpr char kReasonUrl[] = "type.d2delta.dev/d2delta.core.ErrorReason";
constexpr char kFieldUrl[] = "type.d2delta.dev/d2delta.core.ErrorField";
constexpr char kMetadataUrlPrefix[] =
    "type.d2delta.dev/d2delta.core.ErrorMetadata/";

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

absl::Status WithErrorMetadata(absl::Status status, absl::string_view key,
                               absl::string_view value) {
  if (status.ok()) return status;
  status.SetPayload(absl::StrCat(kMetadataUrlPrefix, key), absl::Cord(value));
  return status;
}

absl::Status Error(
    absl::Status status, const std::string& reason,
    std::initializer_list<std::pair<absl::string_view, std::string>> metadata,
    const std::string& field) {
  status = WithErrorInfo(std::move(status), reason, field);
  for (const auto& [key, value] : metadata) {
    status = WithErrorMetadata(std::move(status), key, value);
  }
  return status;
}

absl::Status WithMessage(const absl::Status& status,
                         absl::string_view message) {
  if (status.ok()) return status;
  absl::Status out(status.code(), message);
  status.ForEachPayload([&](absl::string_view url, const absl::Cord& value) {
    out.SetPayload(url, value);
  });
  return out;
}

std::map<std::string, std::string> ErrorMetadata(const absl::Status& status) {
  std::map<std::string, std::string> out;
  status.ForEachPayload([&](absl::string_view url, const absl::Cord& value) {
    if (absl::ConsumePrefix(&url, kMetadataUrlPrefix)) {
      out[std::string(url)] = std::string(value);
    }
  });
  return out;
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
  if (field.empty()) {
    // An error about the whole value (a point beyond reach, joints that do
    // not assemble): the value passed down is the field.
    if (ErrorReason(status).empty()) return status;
    return WithErrorInfo(status, ErrorReason(status), std::string(prefix));
  }
  const std::string path = absl::StrCat(prefix, ".", field);
  std::string message(status.message());
  if (absl::StartsWith(message, field)) {
    message = absl::StrCat(prefix, ".", message);
  }
  absl::Status out(status.code(), message);
  out = WithErrorInfo(out, ErrorReason(status), path);
  for (const auto& [key, value] : ErrorMetadata(status)) {
    out = WithErrorMetadata(std::move(out), key, value);
  }
  return out;
}

}  // namespace d2delta::util
