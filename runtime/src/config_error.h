#ifndef D2DELTA_RUNTIME_SRC_CONFIG_ERROR_H_
#define D2DELTA_RUNTIME_SRC_CONFIG_ERROR_H_

// Internal: the one form of a configuration error, "SOURCE: KEY: REASON",
// INVALID_ARGUMENT with reason INVALID_VALUE and the key as its field.

#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "d2delta/util/error_info.h"

namespace d2delta::runtime {

inline absl::Status ConfigError(absl::string_view source, absl::string_view key,
                                absl::string_view reason) {
  return util::WithErrorInfo(
      absl::InvalidArgumentError(absl::StrCat(source, ": ", key, ": ", reason)),
      util::kReasonInvalidValue, std::string(key));
}

}  // namespace d2delta::runtime

#endif  // D2DELTA_RUNTIME_SRC_CONFIG_ERROR_H_
