#ifndef D2DELTA_UTIL_SHA256_H_
#define D2DELTA_UTIL_SHA256_H_

/// @file
/// SHA-256 as lowercase hex: how bearer tokens are stored (the server's
/// tokens file, `d2ctl token`).

#include <string>

#include "absl/strings/string_view.h"

namespace d2delta::util {

/// Lowercase hex of `bytes` (two digits per byte).
std::string HexLower(absl::string_view bytes);

/// The SHA-256 digest of `bytes` as 64 lowercase hex digits.
std::string Sha256Hex(absl::string_view bytes);

}  // namespace d2delta::util

#endif  // D2DELTA_UTIL_SHA256_H_
