// The JSON samples reader (d2delta/calibration/samples.h), on jsoncpp: a
// strict JSON parser (no comments, trailing commas, special floats or
// duplicate keys) that keeps each value's byte offset, so every bad sample
// is reported with its line as the CSV reader's are.

#include <json/json.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "d2delta/calibration/samples.h"
#include "d2delta/util/error_info.h"
#include "sample_check.h"

namespace d2delta::calibration {
namespace {

using internal::kColumnCount;
using internal::kColumnNames;
using internal::kSigma;
using internal::kX;
using internal::kY;

absl::Status InvalidSamples(const std::string& message) {
  return util::WithErrorInfo(absl::InvalidArgumentError(message),
                             util::kReasonInvalidValue, "samples");
}

// 1-based line of a byte offset into the text.
class LineIndex {
 public:
  explicit LineIndex(absl::string_view text) {
    for (size_t i = 0; i < text.size(); ++i) {
      if (text[i] == '\n') newlines_.push_back(i);
    }
  }
  int LineOf(const Json::Value& value) const {
    const auto offset = static_cast<size_t>(value.getOffsetStart());
    return 1 + static_cast<int>(std::lower_bound(newlines_.begin(),
                                                 newlines_.end(), offset) -
                                newlines_.begin());
  }

 private:
  std::vector<size_t> newlines_;
};

// jsoncpp's first error "* Line L, Column C\n  MESSAGE\n..." as
// "source:L:C: MESSAGE".
std::string SyntaxError(absl::string_view source, const std::string& errors) {
  int line = 0;
  int column = 0;
  if (std::sscanf(errors.c_str(), "* Line %d, Column %d", &line, &column) !=
      2) {
    return absl::StrCat(source, ": ", errors);
  }
  const size_t start = errors.find('\n');
  std::string message =
      start == std::string::npos ? errors : errors.substr(start + 1);
  message = message.substr(0, message.find('\n'));
  message.erase(0, message.find_first_not_of(' '));
  return absl::StrCat(source, ":", line, ":", column, ": ", message);
}

// The value's text for an error: a string as written, else its JSON.
std::string Shown(const Json::Value& value) {
  if (value.isString()) return value.asString();
  if (value.isArray() || value.isObject()) return "(not a number)";
  Json::StreamWriterBuilder w;
  w["indentation"] = "";
  return Json::writeString(w, value);
}

}  // namespace

absl::StatusOr<std::vector<Sample>> ParseSamplesJson(
    absl::string_view text, absl::string_view source,
    const SampleReadOptions& options) {
  // A UTF-8 BOM is accepted, as by the CSV reader; dropped here so that
  // jsoncpp's offsets are offsets into `text`.
  absl::ConsumePrefix(&text, "\xEF\xBB\xBF");
  Json::CharReaderBuilder builder;
  Json::CharReaderBuilder::strictMode(&builder.settings_);
  const std::unique_ptr<Json::CharReader> reader(builder.newCharReader());
  Json::Value root;
  std::string parse_errors;
  bool parsed = false;
  try {
    parsed = reader->parse(text.data(), text.data() + text.size(), &root,
                           &parse_errors);
  } catch (const Json::Exception& e) {  // nesting beyond its stack limit
    return InvalidSamples(absl::StrCat(source, ": ", e.what()));
  }
  if (!parsed) return InvalidSamples(SyntaxError(source, parse_errors));
  const LineIndex lines(text);
  Json::Value list = root;
  if (root.isObject()) {
    for (const std::string& key : root.getMemberNames()) {
      if (key != "samples") {
        return InvalidSamples(absl::StrCat(source, ":", lines.LineOf(root[key]),
                                           ": unknown key '", key,
                                           "' in the file (known: samples)"));
      }
    }
    list = root["samples"];
  }
  if (!list.isArray()) {
    return InvalidSamples(
        absl::StrCat(source, ":", lines.LineOf(list),
                     ": expected an array of samples or {\"samples\": [...]}"));
  }
  util::LineErrors errors = internal::SampleErrors(source, options);
  std::vector<Sample> samples;
  for (Json::ArrayIndex i = 0; i < list.size(); ++i) {
    const Json::Value& item = list[i];
    const int line = lines.LineOf(item);
    const std::string label = absl::StrCat("sample ", i);
    if (!item.isObject()) {
      errors.Add(line, absl::StrCat(label, ": not an object"));
      continue;
    }
    bool ok = true;
    for (const std::string& key : item.getMemberNames()) {
      if (std::find(std::begin(kColumnNames), std::end(kColumnNames), key) ==
          std::end(kColumnNames)) {
        errors.Add(line, absl::StrCat(label, ": unknown key '", key, "'"));
        ok = false;
      }
    }
    double value[kColumnCount] = {0.0, 0.0, 0.0, 0.0, 0.0};
    bool present[kColumnCount] = {false, false, false, false, false};
    for (int k = 0; k < kColumnCount; ++k) {
      const Json::Value* n = item.find(
          kColumnNames[k],
          kColumnNames[k] + std::char_traits<char>::length(kColumnNames[k]));
      if (n == nullptr || n->isNull()) continue;  // null: left out
      present[k] = true;
      if (!n->isNumeric()) {  // a quoted number is a string: not a number
        errors.Add(line, absl::StrCat(label, ": ", kColumnNames[k], " = '",
                                      Shown(*n), "' is not a number"));
        ok = false;
        continue;
      }
      value[k] = n->asDouble();
    }
    const bool unmeasured = !present[kX] && !present[kY];
    for (int k = 0; k < kSigma; ++k) {
      if (present[k]) continue;
      if (options.allow_unmeasured && unmeasured && (k == kX || k == kY))
        continue;
      errors.Add(line,
                 absl::StrCat(label, ": ", kColumnNames[k], " is missing"));
      ok = false;
    }
    if (!ok) continue;
    Sample s;
    s.line = line;
    s.joints = {value[internal::kTheta1], value[internal::kTheta4]};
    s.measured = {value[kX], value[kY]};
    s.measured_valid = !unmeasured;
    s.sigma_mm = present[kSigma] ? value[kSigma] : 0.0;
    if (internal::CheckSample(s, present[kSigma], line,
                              absl::StrCat(label, ": "), &errors)) {
      samples.push_back(s);
    }
  }
  if (!errors.empty()) return errors.ToStatus();
  if (samples.empty()) {
    return InvalidSamples(absl::StrCat(source, ": no samples"));
  }
  return samples;
}

}  // namespace d2delta::calibration
