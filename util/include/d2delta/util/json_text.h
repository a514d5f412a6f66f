#ifndef D2DELTA_UTIL_JSON_TEXT_H_
#define D2DELTA_UTIL_JSON_TEXT_H_

/// @file
/// JSON string literals, for the few places that write JSON by hand (the
/// calibration report, the server's audit trail and its YAML -> JSON config
/// path) rather than through protobuf's JSON printer.

#include <string>

#include "absl/strings/string_view.h"

namespace d2delta::util {

/// `text` as a JSON string literal: in double quotes, with `"` and `\`
/// escaped, `\n`, `\t` and `\r` as their short escapes, the other control
/// characters (below U+0020) as `\u00XX`, and every other byte as it is (so
/// UTF-8 passes through; the caller is responsible for its validity).
std::string JsonQuote(absl::string_view text);

}  // namespace d2delta::util

#endif  // D2DELTA_UTIL_JSON_TEXT_H_
