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
#include "sample_check.h"

namespace d2delta::calibration {
namespace {

using internal::CheckSample;
using internal::kColumnCount;
using internal::kColumnNames;
using internal::kSigma;
using internal::kTheta1;
using internal::kTheta4;
using internal::kX;
using internal::kY;
using internal::SampleErrors;

constexpr char kExpectedHeader[] = "theta1_rad,theta4_rad,x_mm,y_mm[,sigma_mm]";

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
