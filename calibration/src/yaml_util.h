#ifndef D2DELTA_CALIBRATION_SRC_YAML_UTIL_H_
#define D2DELTA_CALIBRATION_SRC_YAML_UTIL_H_

// Internal: reading YAML (the fit config) with yaml-cpp, with strict numbers
// and line numbers. JSON is read by a JSON parser (samples_json.cc).

#include <yaml-cpp/yaml.h>

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace d2delta::calibration::internal {

/// Parses `text`. @return INVALID_ARGUMENT "source:line:column: message".
absl::StatusOr<YAML::Node> ParseYamlText(absl::string_view text,
                                         absl::string_view source);

/// 1-based line of a node in its text, or 0 if unknown.
int LineOf(const YAML::Node& node);

/// "source:line" (or just "source" when the line is unknown).
std::string Where(absl::string_view source, const YAML::Node& node);

/// A scalar's text as a double, strictly (the whole text is a number; JSON's
/// null reads as NaN when `null_is_nan`). @return false otherwise.
bool ScalarToDouble(const YAML::Node& node, double* value,
                    bool null_is_nan = false);

/// Reads `node[key]` into *value when present. The number must be finite
/// unless `null_is_nan` (then null reads as NaN).
/// @return INVALID_ARGUMENT "source:line: key = 'text' is not a number".
absl::Status ReadDouble(const YAML::Node& map, const char* key,
                        absl::string_view source, double* value,
                        bool null_is_nan = false);
/// Same for an int (whole number).
absl::Status ReadInt(const YAML::Node& map, const char* key,
                     absl::string_view source, int* value);
/// Same for a bool (true/false).
absl::Status ReadBool(const YAML::Node& map, const char* key,
                      absl::string_view source, bool* value);
/// Same for a string scalar.
absl::Status ReadString(const YAML::Node& map, const char* key,
                        absl::string_view source, std::string* value);

/// Every key of the map `node` is one of `allowed` (a null-terminated
/// list). @return INVALID_ARGUMENT naming the unknown key and its line.
absl::Status CheckKeys(const YAML::Node& node, const char* const* allowed,
                       absl::string_view source, absl::string_view what);

}  // namespace d2delta::calibration::internal

#endif  // D2DELTA_CALIBRATION_SRC_YAML_UTIL_H_
