#ifndef D2DELTA_CONFIG_YAML_YAML_MESSAGE_H_
#define D2DELTA_CONFIG_YAML_YAML_MESSAGE_H_

/// @file
/// YAML configuration text into a protobuf message of the config schema:
/// YAML -> JSON -> JsonStringToMessage, unknown keys and wrong types
/// rejected. The server reads its file with it, and each backend its own
/// section (docs/backends.md).

#include <google/protobuf/duration.pb.h>
#include <google/protobuf/message.h>

#include <cstdint>
#include <map>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace d2delta::config_yaml {

/// Parses YAML text into any config-schema message (an empty text leaves
/// `out` cleared). Scalars for string fields stay the text as written (a
/// hash of all digits, a device named 0). `source` names the text in
/// messages ("d2deltad.yaml", "d2deltad.yaml: modbus").
/// @return INVALID_ARGUMENT with source, line/key and reason.
absl::Status ParseYamlInto(absl::string_view yaml, absl::string_view source,
                           google::protobuf::Message* out);

/// As ParseYamlInto, but the top-level keys that `out`'s message has no
/// field for and whose value is a mapping are not parsed: they come back in
/// `sections` as YAML text by key (a backend's own section).
absl::Status ParseYamlSplittingSections(
    absl::string_view yaml, absl::string_view source,
    google::protobuf::Message* out,
    std::map<std::string, std::string>* sections);

/// INVALID_ARGUMENT "SOURCE: SECTION.FIELD: MESSAGE" with the key as the
/// error's field (ErrorInfo INVALID_VALUE), from a status naming FIELD
/// through util::WithErrorInfo ("SOURCE: SECTION: MESSAGE" when it names
/// none). SECTION is the key path of the part being read ("motion",
/// "modbus.registers").
absl::Status KeyError(absl::string_view source, absl::string_view section,
                      const absl::Status& status);

/// INVALID_ARGUMENT naming `field`, for KeyError.
absl::Status BadValue(absl::string_view field, absl::string_view message);

/// A Duration in nanoseconds.
int64_t DurationNs(const google::protobuf::Duration& d);

}  // namespace d2delta::config_yaml

#endif  // D2DELTA_CONFIG_YAML_YAML_MESSAGE_H_
