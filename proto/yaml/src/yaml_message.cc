#include "d2delta/config_yaml/yaml_message.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/util/json_util.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "absl/strings/str_cat.h"
#include "d2delta/util/error_info.h"
#include "d2delta/util/json_text.h"

namespace d2delta::config_yaml {
namespace {

// A plain (unquoted) YAML scalar as JSON: numbers and booleans bare, the rest
// as strings. Quoted scalars stay strings.
std::string ScalarToJson(const YAML::Node& n) {
  const std::string& v = n.Scalar();
  if (n.Tag() == "!") return util::JsonQuote(v);
  if (v == "true" || v == "false") return v;
  if (v == "null" || v == "~") return "null";
  char* end = nullptr;
  errno = 0;
  const double d = std::strtod(v.c_str(), &end);
  if (!v.empty() && end == v.c_str() + v.size() && errno == 0 &&
      std::isfinite(d)) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", d);
    return buf;
  }
  return util::JsonQuote(v);
}

std::string ToJson(const YAML::Node& n,
                   const google::protobuf::Descriptor* message);

// The value of a string field: scalars exactly as written.
std::string TextToJson(const YAML::Node& n) {
  if (n.IsScalar()) return util::JsonQuote(n.Scalar());
  if (!n.IsSequence()) return ToJson(n, nullptr);
  std::string out = "[";
  for (size_t i = 0; i < n.size(); ++i) {
    if (i) out += ",";
    out += TextToJson(n[i]);
  }
  return out + "]";
}

// `message`: the schema of `n` when known (a map for that message), so that
// a scalar for a string field stays the text as written (a hash of all
// digits, a device named 0) instead of becoming a number.
std::string ToJson(const YAML::Node& n,
                   const google::protobuf::Descriptor* message) {
  switch (n.Type()) {
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      return "null";
    case YAML::NodeType::Scalar:
      return ScalarToJson(n);
    case YAML::NodeType::Sequence: {
      std::string out = "[";
      for (size_t i = 0; i < n.size(); ++i) {
        if (i) out += ",";
        out += ToJson(n[i], message);
      }
      return out + "]";
    }
    case YAML::NodeType::Map: {
      std::string out = "{";
      bool first = true;
      for (const auto& kv : n) {
        if (!first) out += ",";
        first = false;
        const std::string key = kv.first.as<std::string>();
        const google::protobuf::FieldDescriptor* field = nullptr;
        if (message != nullptr) {
          field = message->FindFieldByName(key);
          if (field == nullptr) field = message->FindFieldByCamelcaseName(key);
        }
        const bool text =
            field != nullptr &&
            field->type() == google::protobuf::FieldDescriptor::TYPE_STRING;
        const std::string value =
            text ? TextToJson(kv.second)
                 : ToJson(kv.second,
                          field != nullptr ? field->message_type() : nullptr);
        out += util::JsonQuote(key) + ":" + value;
      }
      return out + "}";
    }
  }
  return "null";
}

}  // namespace

absl::Status ParseYamlSplittingSections(
    absl::string_view yaml, absl::string_view source,
    google::protobuf::Message* out,
    std::map<std::string, std::string>* sections) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml));
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ":", e.mark.line + 1, ":", e.mark.column + 1,
                     ": not valid YAML: ", e.msg));
  }
  out->Clear();
  if (root.IsNull()) return absl::OkStatus();  // an empty text: all defaults
  if (!root.IsMap()) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": the top level must be a mapping of keys"));
  }
  const google::protobuf::Descriptor* message = out->GetDescriptor();
  if (sections != nullptr) {
    YAML::Node rest(YAML::NodeType::Map);
    for (const auto& kv : root) {
      const std::string key = kv.first.as<std::string>();
      const bool known = message->FindFieldByName(key) != nullptr ||
                         message->FindFieldByCamelcaseName(key) != nullptr;
      if (!known && kv.second.IsMap()) {
        (*sections)[key] = YAML::Dump(kv.second);
      } else {
        rest[kv.first] = kv.second;
      }
    }
    root = rest;
  }
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(
      ToJson(root, message), out, options);
  if (!status.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": ", std::string(status.message())));
  }
  return absl::OkStatus();
}

absl::Status ParseYamlInto(absl::string_view yaml, absl::string_view source,
                           google::protobuf::Message* out) {
  return ParseYamlSplittingSections(yaml, source, out, nullptr);
}

absl::Status KeyError(absl::string_view source, absl::string_view section,
                      const absl::Status& status) {
  const std::string field = util::ErrorField(status);
  const std::string key =
      field.empty() ? std::string(section) : absl::StrCat(section, ".", field);
  return util::WithErrorInfo(absl::InvalidArgumentError(absl::StrCat(
                                 source, ": ", key, ": ", status.message())),
                             util::kReasonInvalidValue, key);
}

absl::Status BadValue(absl::string_view field, absl::string_view message) {
  return util::WithErrorInfo(absl::InvalidArgumentError(message),
                             util::kReasonInvalidValue, std::string(field));
}

int64_t DurationNs(const google::protobuf::Duration& d) {
  return d.seconds() * 1'000'000'000 + d.nanos();
}

}  // namespace d2delta::config_yaml
