#include "d2delta/util/error_info.h"

#include "absl/strings/cord.h"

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

}  // namespace d2delta::util
