#include "d2delta/calibration/samples.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2delta/util/csv_table.h"
#include "d2delta/util/error_info.h"
#include "yaml_util.h"

namespace d2delta::calibration {
namespace {

constexpr char kExpectedHeader[] = "theta1_rad,theta4_rad,x_mm,y_mm[,sigma_mm]";

enum Column { kTheta1 = 0, kTheta4, kX, kY, kSigma, kColumnCount };
constexpr const char* kColumnNames[kColumnCount] = {"theta1_rad", "theta4_rad",
                                                    "x_mm", "y_mm", "sigma_mm"};

// The error listing every bad line of a samples file.
util::LineErrors SampleErrors(absl::string_view source,
                              const SampleReadOptions& options) {
  util::LineErrorsOptions o;
  o.max_listed = options.max_listed_errors;
  o.error_field = "samples";
  return util::LineErrors(source, o);
}

// Checks one parsed sample's values; appends each problem to `errors`.
// @return true when there was none.
bool CheckSample(const Sample& s, bool sigma_present, int line,
                 absl::string_view label, util::LineErrors* errors) {
  bool ok = true;
  const struct {
    const char* name;
    double value;
    bool check;
  } values[] = {{"theta1_rad", s.joints.theta1_rad, true},
                {"theta4_rad", s.joints.theta4_rad, true},
                {"x_mm", s.measured.x_mm, s.measured_valid},
                {"y_mm", s.measured.y_mm, s.measured_valid}};
  for (const auto& v : values) {
    if (v.check && !std::isfinite(v.value)) {
      errors->Add(
          line, absl::StrCat(label, v.name, " = ", v.value, " is not finite"));
      ok = false;
    }
  }
  if (sigma_present && !(std::isfinite(s.sigma_mm) && s.sigma_mm > 0.0)) {
    errors->Add(line, absl::StrCat(label, "sigma_mm = ", s.sigma_mm,
                                   " must be finite and > 0 (or left out for "
                                   "the default)"));
    ok = false;
  }
  return ok;
}

std::string FormatNumber(double v) { return absl::StrFormat("%.17g", v); }

}  // namespace

absl::StatusOr<std::vector<Sample>> ParseSamplesCsv(
    absl::string_view text, absl::string_view source,
    const SampleReadOptions& options) {
  const util::CsvTable table = util::SplitCsv(text);
  if (table.header_line == 0) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(
            source, ": no header row (expected ", kExpectedHeader, ")")),
        util::kReasonInvalidValue, "samples");
  }
  util::LineErrors errors = SampleErrors(source, options);
  int column_of[kColumnCount] = {-1, -1, -1, -1, -1};
  const int field_count = static_cast<int>(table.header.size());
  bool header_ok = true;
  for (int c = 0; c < field_count; ++c) {
    const std::string& name = table.header[c];
    int which = -1;
    for (int k = 0; k < kColumnCount; ++k) {
      if (name == kColumnNames[k]) which = k;
    }
    if (which < 0) {
      errors.Add(table.header_line, absl::StrCat("unknown column '", name,
                                                 "' in the header (expected ",
                                                 kExpectedHeader, ")"));
      header_ok = false;
    } else if (column_of[which] >= 0) {
      errors.Add(
          table.header_line,
          absl::StrCat("column '", name, "' appears twice in the header"));
      header_ok = false;
    } else {
      column_of[which] = c;
    }
  }
  for (int k = 0; k < kSigma; ++k) {
    if (column_of[k] < 0 && header_ok) {
      errors.Add(table.header_line,
                 absl::StrCat("the header lacks column '", kColumnNames[k],
                              "' (expected ", kExpectedHeader, ")"));
      header_ok = false;
    }
  }
  if (!header_ok) return errors.ToStatus();

  std::vector<Sample> samples;
  for (const util::CsvRow& row : table.rows) {
    const int line = row.line;
    if (static_cast<int>(row.fields.size()) != field_count) {
      errors.Add(line, absl::StrCat("expected ", field_count, " fields, found ",
                                    row.fields.size()));
      continue;
    }
    Sample s;
    s.line = line;
    double value[kColumnCount] = {0.0, 0.0, 0.0, 0.0, 0.0};
    bool empty[kColumnCount] = {false, false, false, false, true};
    bool row_ok = true;
    for (int k = 0; k < kColumnCount; ++k) {
      if (column_of[k] < 0) continue;
      const absl::string_view f = row.fields[column_of[k]];
      empty[k] = f.empty();
      if (f.empty()) continue;
      if (!absl::SimpleAtod(f, &value[k])) {
        errors.Add(line, absl::StrCat(kColumnNames[k], " = '", f,
                                      "' is not a number"));
        row_ok = false;
      }
    }
    for (const int k : {kTheta1, kTheta4}) {
      if (empty[k]) {
        errors.Add(line, absl::StrCat(kColumnNames[k], " is empty"));
        row_ok = false;
      }
    }
    if (empty[kX] && empty[kY]) {
      if (!options.allow_unmeasured) {
        errors.Add(line, "x_mm and y_mm are empty (pose not measured yet?)");
        row_ok = false;
      }
    } else {
      for (const int k : {kX, kY}) {
        if (empty[k]) {
          errors.Add(line, absl::StrCat(kColumnNames[k], " is empty"));
          row_ok = false;
        }
      }
    }
    if (!row_ok) continue;
    s.joints = {value[kTheta1], value[kTheta4]};
    s.measured = {value[kX], value[kY]};
    s.measured_valid = !(empty[kX] && empty[kY]);
    s.sigma_mm = empty[kSigma] ? 0.0 : value[kSigma];
    if (CheckSample(s, !empty[kSigma], line, "", &errors)) {
      samples.push_back(s);
    }
  }
  if (!errors.empty()) return errors.ToStatus();
  if (samples.empty()) {
    return util::WithErrorInfo(absl::InvalidArgumentError(absl::StrCat(
                                   source, ": no samples after the header")),
                               util::kReasonInvalidValue, "samples");
  }
  return samples;
}

absl::StatusOr<std::vector<Sample>> ParseSamplesJson(
    absl::string_view text, absl::string_view source,
    const SampleReadOptions& options) {
  absl::StatusOr<YAML::Node> root = internal::ParseYamlText(text, source);
  if (!root.ok()) return root.status();
  YAML::Node list = *root;
  if (root->IsMap()) {
    static const char* const kTop[] = {"samples", nullptr};
    if (absl::Status s = internal::CheckKeys(*root, kTop, source, "the file");
        !s.ok()) {
      return s;
    }
    list = (*root)["samples"];
  }
  if (!list.IsSequence()) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(
            internal::Where(source, list),
            ": expected an array of samples or {\"samples\": [...]}")),
        util::kReasonInvalidValue, "samples");
  }
  util::LineErrors errors = SampleErrors(source, options);
  std::vector<Sample> samples;
  static const char* const kKeys[] = {"theta1_rad", "theta4_rad", "x_mm",
                                      "y_mm",       "sigma_mm",   nullptr};
  for (size_t i = 0; i < list.size(); ++i) {
    const YAML::Node item = list[i];
    const int line = internal::LineOf(item);
    const std::string label =
        absl::StrCat("sample ", i, line > 0 ? "" : " (line unknown)");
    if (!item.IsMap()) {
      errors.Add(line, absl::StrCat(label, ": not an object"));
      continue;
    }
    bool ok = true;
    for (const auto& kv : item) {
      bool known = false;
      for (const char* const* k = kKeys; *k != nullptr; ++k) {
        known = known || kv.first.Scalar() == *k;
      }
      if (!known) {
        errors.Add(line, absl::StrCat(label, ": unknown key '",
                                      kv.first.Scalar(), "'"));
        ok = false;
      }
    }
    double value[kColumnCount] = {0.0, 0.0, 0.0, 0.0, 0.0};
    bool present[kColumnCount] = {false, false, false, false, false};
    for (int k = 0; k < kColumnCount; ++k) {
      const YAML::Node n = item[kColumnNames[k]];
      if (!n.IsDefined() || n.IsNull()) continue;
      present[k] = true;
      if (!internal::ScalarToDouble(n, &value[k])) {
        errors.Add(line,
                   absl::StrCat(label, ": ", kColumnNames[k], " = '",
                                n.IsScalar() ? n.Scalar() : "(not a number)",
                                "' is not a number"));
        ok = false;
      }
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
    s.joints = {value[kTheta1], value[kTheta4]};
    s.measured = {value[kX], value[kY]};
    s.measured_valid = !unmeasured;
    s.sigma_mm = present[kSigma] ? value[kSigma] : 0.0;
    if (CheckSample(s, present[kSigma], line, absl::StrCat(label, ": "),
                    &errors)) {
      samples.push_back(s);
    }
  }
  if (!errors.empty()) return errors.ToStatus();
  if (samples.empty()) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat(source, ": no samples")),
        util::kReasonInvalidValue, "samples");
  }
  return samples;
}

absl::Status ReadTextFile(const std::string& path, std::string* text) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return util::WithErrorInfo(
        absl::NotFoundError(absl::StrCat("cannot open '", path, "'")),
        util::kReasonInvalidValue, "path");
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  *text = buffer.str();
  return absl::OkStatus();
}

absl::StatusOr<std::vector<Sample>> ReadSamplesFile(
    const std::string& path, const SampleReadOptions& options) {
  std::string text;
  if (absl::Status s = ReadTextFile(path, &text); !s.ok()) return s;
  if (absl::EndsWithIgnoreCase(path, ".json")) {
    return ParseSamplesJson(text, path, options);
  }
  return ParseSamplesCsv(text, path, options);
}

std::string SamplesToCsv(const std::vector<Sample>& samples) {
  std::string out = "theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm\n";
  for (const Sample& s : samples) {
    absl::StrAppend(&out, FormatNumber(s.joints.theta1_rad), ",",
                    FormatNumber(s.joints.theta4_rad), ",");
    if (s.measured_valid) {
      absl::StrAppend(&out, FormatNumber(s.measured.x_mm), ",",
                      FormatNumber(s.measured.y_mm), ",");
    } else {
      absl::StrAppend(&out, ",,");
    }
    if (s.sigma_mm > 0.0) absl::StrAppend(&out, FormatNumber(s.sigma_mm));
    absl::StrAppend(&out, "\n");
  }
  return out;
}

}  // namespace d2delta::calibration
