#ifndef D2DELTA_SERVER_STATUS_MAPPING_H_
#define D2DELTA_SERVER_STATUS_MAPPING_H_

/// @file
/// The one place where core errors become gRPC statuses. The code is kept
/// (absl and gRPC share the numbering); the message is kept; the details
/// (grpc-status-details-bin, a google.rpc.Status) carry a google.rpc.ErrorInfo
/// (reason from the util/error_info.h payload, one of d2delta.v1.ErrorReason;
/// domain "d2delta.v1"; metadata "field" and the facts) and, for
/// INVALID_ARGUMENT, a google.rpc.BadRequest with the request field path.

#include <grpcpp/support/status.h>

#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "d2delta/util/error_info.h"
#include "google/rpc/status.pb.h"

namespace d2delta::server {

inline constexpr char kErrorDomain[] = "d2delta.v1";

// The adapters' names for the request-field errors (d2delta/util).
using util::InvalidField;
using util::WithFieldPrefix;

/// Whether `reason` names a value of d2delta.v1.ErrorReason (without its
/// "ERROR_REASON_" prefix; UNSPECIFIED is none).
bool IsErrorReason(absl::string_view reason);

/// absl::Status -> grpc::Status with rich details: ErrorInfo.reason is the
/// status's reason if it is one of d2delta.v1.ErrorReason, else a generic
/// value of the enum chosen by code; its metadata are the status's.

grpc::Status ToGrpcStatus(const absl::Status& status);

/// The google.rpc.Status that ToGrpcStatus puts in the details, for error
/// fields inside messages (a calibration job's error). OK gives code 0.
google::rpc::Status ToRpcStatus(const absl::Status& status);

}  // namespace d2delta::server

#endif  // D2DELTA_SERVER_STATUS_MAPPING_H_
