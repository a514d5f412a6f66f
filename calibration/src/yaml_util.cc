#include "yaml_util.h"

#include <cmath>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "d2delta/util/error_info.h"

namespace d2delta::calibration::internal {
namespace {

absl::Status Bad(absl::string_view source, const YAML::Node& node,
                 absl::string_view message, absl::string_view field) {
  return util::WithErrorInfo(absl::InvalidArgumentError(absl::StrCat(
                                 Where(source, node), ": ", message)),
                             util::kReasonInvalidValue, std::string(field));
}

}  // namespace

absl::StatusOr<YAML::Node> ParseYamlText(absl::string_view text,
                                         absl::string_view source) {
  try {
    return YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(
            source, ":", e.mark.line + 1, ":", e.mark.column + 1, ": ", e.msg)),
        util::kReasonInvalidValue);
  }
}

int LineOf(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.is_null() ? 0 : mark.line + 1;
}

std::string Where(absl::string_view source, const YAML::Node& node) {
  const int line = LineOf(node);
  return line > 0 ? absl::StrCat(source, ":", line) : std::string(source);
}

bool ScalarToDouble(const YAML::Node& node, double* value, bool null_is_nan) {
  if (null_is_nan && node.IsNull()) {
    *value = std::nan("");
    return true;
  }
  if (!node.IsScalar()) return false;
  return absl::SimpleAtod(node.Scalar(), value);
}

absl::Status ReadDouble(const YAML::Node& map, const char* key,
                        absl::string_view source, double* value,
                        bool null_is_nan) {
  const YAML::Node n = map[key];
  if (!n.IsDefined()) return absl::OkStatus();
  double v = 0.0;
  if (!ScalarToDouble(n, &v, null_is_nan)) {
    return Bad(
        source, n,
        absl::StrCat(key, " = '", n.IsScalar() ? n.Scalar() : "(not a scalar)",
                     "' is not a number"),
        key);
  }
  if (!std::isfinite(v) && !(null_is_nan && n.IsNull())) {
    return Bad(source, n,
               absl::StrCat(key, " = ", n.Scalar(), " is not finite"), key);
  }
  *value = v;
  return absl::OkStatus();
}

absl::Status ReadInt(const YAML::Node& map, const char* key,
                     absl::string_view source, int* value) {
  const YAML::Node n = map[key];
  if (!n.IsDefined()) return absl::OkStatus();
  int v = 0;
  if (!n.IsScalar() || !absl::SimpleAtoi(n.Scalar(), &v)) {
    return Bad(
        source, n,
        absl::StrCat(key, " = '", n.IsScalar() ? n.Scalar() : "(not a scalar)",
                     "' is not a whole number"),
        key);
  }
  *value = v;
  return absl::OkStatus();
}

absl::Status ReadBool(const YAML::Node& map, const char* key,
                      absl::string_view source, bool* value) {
  const YAML::Node n = map[key];
  if (!n.IsDefined()) return absl::OkStatus();
  if (n.IsScalar() && (n.Scalar() == "true" || n.Scalar() == "false")) {
    *value = n.Scalar() == "true";
    return absl::OkStatus();
  }
  return Bad(
      source, n,
      absl::StrCat(key, " = '", n.IsScalar() ? n.Scalar() : "(not a scalar)",
                   "' is not true or false"),
      key);
}

absl::Status ReadString(const YAML::Node& map, const char* key,
                        absl::string_view source, std::string* value) {
  const YAML::Node n = map[key];
  if (!n.IsDefined()) return absl::OkStatus();
  if (!n.IsScalar()) {
    return Bad(source, n, absl::StrCat(key, " must be a string"), key);
  }
  *value = n.Scalar();
  return absl::OkStatus();
}

absl::Status CheckKeys(const YAML::Node& node, const char* const* allowed,
                       absl::string_view source, absl::string_view what) {
  if (!node.IsMap()) {
    return Bad(source, node, absl::StrCat(what, " must be a mapping (object)"),
               what);
  }
  for (const auto& kv : node) {
    const std::string key = kv.first.Scalar();
    bool known = false;
    std::vector<std::string> names;
    for (const char* const* a = allowed; *a != nullptr; ++a) {
      names.push_back(*a);
      if (key == *a) known = true;
    }
    if (!known) {
      return Bad(source, kv.first,
                 absl::StrCat("unknown key '", key, "' in ", what,
                              " (known: ", absl::StrJoin(names, ", "), ")"),
                 key);
    }
  }
  return absl::OkStatus();
}

}  // namespace d2delta::calibration::internal
