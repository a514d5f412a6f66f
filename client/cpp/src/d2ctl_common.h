#ifndef D2DELTA_CLIENT_CPP_SRC_D2CTL_COMMON_H_
#define D2DELTA_CLIENT_CPP_SRC_D2CTL_COMMON_H_

// Internal to d2ctl: exit codes, error and JSON output shared by its commands.

#include <google/protobuf/message.h>

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace d2delta::client::cli {

/// --json: print responses in protobuf's JSON mapping (set once by main).
inline bool g_json = false;

/// The documented exit status for a status code (see d2ctl_main.cc).
int ExitCode(const absl::Status& s);
/// Prints "d2ctl: CODE: message" to stderr; returns ExitCode(s).
int Fail(const absl::Status& s);
void PrintJson(const google::protobuf::Message& m);
/// One message per line (for streams).
void PrintJsonLine(const google::protobuf::Message& m);

/// Fails, prints JSON, or calls `print` for the text form.
template <typename Response, typename Printer>
int Show(const absl::StatusOr<Response>& r, Printer&& print) {
  if (!r.ok()) return Fail(r.status());
  if (g_json) {
    PrintJson(*r);
    return 0;
  }
  return print(*r);
}

}  // namespace d2delta::client::cli

#endif  // D2DELTA_CLIENT_CPP_SRC_D2CTL_COMMON_H_
