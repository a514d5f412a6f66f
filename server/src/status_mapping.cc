#include "d2delta/server/status_mapping.h"

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "d2delta/util/error_info.h"
#include "d2delta/v1/error_reason.pb.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace d2delta::server {
namespace {

// The reason for a status that carries none (or one that is not in
// d2delta.v1.ErrorReason): a generic value of the enum by code, never the
// code's bare name (docs/api.md "Errors": which calls can still meet one).
const char* FallbackReason(absl::StatusCode code) {
  switch (code) {
    case absl::StatusCode::kInvalidArgument:
      return util::kReasonInvalidValue;
    case absl::StatusCode::kOutOfRange:
      return util::kReasonLimitExceeded;
    case absl::StatusCode::kFailedPrecondition:
      return util::kReasonBackendRefused;
    case absl::StatusCode::kNotFound:
      return util::kReasonUnknownId;
    case absl::StatusCode::kAlreadyExists:
      return util::kReasonNameTaken;
    case absl::StatusCode::kResourceExhausted:
      return util::kReasonResourceLimit;
    case absl::StatusCode::kDeadlineExceeded:
      return util::kReasonDeadlinePassed;
    case absl::StatusCode::kCancelled:
      return util::kReasonCallerCancelled;
    case absl::StatusCode::kAborted:
      return util::kReasonInterrupted;
    case absl::StatusCode::kUnavailable:
      return util::kReasonShuttingDown;
    case absl::StatusCode::kUnauthenticated:
      return util::kReasonTokenInvalid;
    case absl::StatusCode::kPermissionDenied:
      return util::kReasonRoleInsufficient;
    default:
      return util::kReasonInternalError;
  }
}

}  // namespace

bool IsErrorReason(absl::string_view reason) {
  v1::ErrorReason value;
  return !reason.empty() &&
         v1::ErrorReason_Parse(absl::StrCat("ERROR_REASON_", reason), &value) &&
         value != v1::ERROR_REASON_UNSPECIFIED;
}

google::rpc::Status ToRpcStatus(const absl::Status& status) {
  google::rpc::Status details;
  if (status.ok()) return details;
  const std::string message(status.message());
  const std::string field = util::ErrorField(status);
  std::string reason = util::ErrorReason(status);
  if (!IsErrorReason(reason)) reason = FallbackReason(status.code());
  details.set_code(static_cast<int>(status.code()));
  details.set_message(message);
  google::rpc::ErrorInfo info;
  info.set_reason(reason);
  info.set_domain(kErrorDomain);
  for (const auto& [key, value] : util::ErrorMetadata(status)) {
    (*info.mutable_metadata())[key] = value;
  }
  if (!field.empty()) (*info.mutable_metadata())["field"] = field;
  details.add_details()->PackFrom(info);
  if (status.code() == absl::StatusCode::kInvalidArgument && !field.empty()) {
    google::rpc::BadRequest bad;
    auto* violation = bad.add_field_violations();
    violation->set_field(field);
    violation->set_description(message);
    details.add_details()->PackFrom(bad);
  }
  return details;
}

grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()),
                      std::string(status.message()),
                      ToRpcStatus(status).SerializeAsString());
}

}  // namespace d2delta::server
