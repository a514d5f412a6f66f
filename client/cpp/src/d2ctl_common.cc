#include "d2ctl_common.h"

#include <google/protobuf/util/json_util.h>

#include <cstdio>
#include <iostream>

#include "absl/strings/str_cat.h"
#include "d2delta/util/error_info.h"

namespace d2delta::client::cli {

int ExitCode(const absl::Status& s) {
  switch (s.code()) {
    case absl::StatusCode::kOk:
      return 0;
    case absl::StatusCode::kInvalidArgument:
      return 2;
    case absl::StatusCode::kOutOfRange:
    case absl::StatusCode::kFailedPrecondition:
      return 3;
    case absl::StatusCode::kUnavailable:
    case absl::StatusCode::kDeadlineExceeded:
      return 4;
    default:
      return 5;
  }
}

int Fail(const absl::Status& s) {
  std::fflush(stdout);  // what was printed before comes first
  // The server's reason and facts, for scripts that grep for them:
  // "... (reason LEASE_HELD; holder=alice)".
  std::string reason;
  if (const std::string name = util::ErrorReason(s); !name.empty()) {
    reason = absl::StrCat(" (reason ", name);
    if (const std::string field = util::ErrorField(s); !field.empty()) {
      absl::StrAppend(&reason, "; field=", field);
    }
    for (const auto& [key, value] : util::ErrorMetadata(s)) {
      if (!value.empty()) absl::StrAppend(&reason, "; ", key, "=", value);
    }
    absl::StrAppend(&reason, ")");
  }
  std::fprintf(stderr, "d2ctl: %s: %s%s\n",
               absl::StatusCodeToString(s.code()).c_str(),
               std::string(s.message()).c_str(), reason.c_str());
  return ExitCode(s);
}

void PrintJson(const google::protobuf::Message& m) {
  std::string out;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;
  (void)google::protobuf::util::MessageToJsonString(m, &out, options);
  std::cout << out;
}

void PrintJsonLine(const google::protobuf::Message& m) {
  std::string out;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  (void)google::protobuf::util::MessageToJsonString(m, &out, options);
  std::cout << out << std::endl;
}

}  // namespace d2delta::client::cli
