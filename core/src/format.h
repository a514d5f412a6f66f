#ifndef D2DELTA_CORE_SRC_FORMAT_H_
#define D2DELTA_CORE_SRC_FORMAT_H_

// Internal: number formatting for error messages, one style everywhere.

#include <string>

#include "absl/strings/str_format.h"

namespace d2delta::core::internal {

/// Six significant digits: "0.785398", "120.5", "1e-07".
inline std::string Num(double value) { return absl::StrFormat("%.6g", value); }

}  // namespace d2delta::core::internal

#endif  // D2DELTA_CORE_SRC_FORMAT_H_
