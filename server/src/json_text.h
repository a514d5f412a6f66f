#ifndef D2DELTA_SERVER_SRC_JSON_TEXT_H_
#define D2DELTA_SERVER_SRC_JSON_TEXT_H_

// Internal: `s` as a JSON string literal (quotes, backslashes and control
// characters escaped). For the YAML -> JSON config path and the audit log.

#include <string>

#include "absl/strings/string_view.h"

namespace d2delta::server::internal {

std::string JsonQuote(absl::string_view s);

}  // namespace d2delta::server::internal

#endif  // D2DELTA_SERVER_SRC_JSON_TEXT_H_
