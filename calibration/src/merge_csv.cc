#include "merge_csv.h"

#include <cmath>
#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "d2delta/calibration/merge.h"
#include "d2delta/util/error_info.h"

namespace d2delta::calibration {
namespace internal {
absl::Status InvalidMergeInput(const std::string& message) {
  return util::WithErrorInfo(absl::InvalidArgumentError(message),
                             util::kReasonInvalidValue, "merge");
}

namespace {

util::LineErrorsOptions ProblemsOptions(int max_listed) {
  util::LineErrorsOptions o;
  o.max_listed = max_listed;
  o.singular = "problem";
  o.plural = "problems";
  o.outcome = "nothing merged";
  o.error_field = "merge";
  return o;
}

}  // namespace

Problems::Problems(int max_listed)
    : errors_("merge", ProblemsOptions(max_listed)) {}

void Problems::Add(absl::string_view source, int line, absl::string_view rule,
                   const std::string& message) {
  errors_.AddEntry(
      line > 0 ? absl::StrCat(source, ":", line, ": [", rule, "] ", message)
               : absl::StrCat(source, ": [", rule, "] ", message));
}

util::CsvTable SplitMergeCsv(absl::string_view text) {
  util::CsvSplitOptions options;
  options.unquote = true;
  return util::SplitCsv(text, options);
}

int ColumnOf(const util::CsvTable& t, const std::string& name) {
  for (size_t c = 0; c < t.header.size(); ++c) {
    if (t.header[c] == name) return static_cast<int>(c);
  }
  return -1;
}

bool FieldCountOk(absl::string_view source, const util::CsvTable& t,
                  const util::CsvRow& row, Problems* problems) {
  if (row.fields.size() == t.header.size()) return true;
  problems->Add(
      source, row.line, "field-count",
      absl::StrCat("expected ", t.header.size(),
                   " fields (as the header), found ", row.fields.size()));
  return false;
}

void CellReader::Fail(absl::string_view rule, const std::string& message) {
  problems_->Add(source_, row_.line, rule, message);
  ok_ = false;
}

double CellReader::Number(int col, absl::string_view name) {
  const absl::string_view f = Field(col);
  double v = 0.0;
  if (f.empty()) {
    Fail("empty", absl::StrCat(name, " is empty"));
  } else if (!absl::SimpleAtod(f, &v)) {
    Fail("number", absl::StrCat(name, " = '", f, "' is not a number"));
  } else if (!std::isfinite(v)) {
    Fail("not-finite", absl::StrCat(name, " = '", f, "' is not finite"));
  }
  return v;
}

double CellReader::Sigma(int col, absl::string_view name) {
  const absl::string_view f = Field(col);
  double v = 0.0;
  if (f.empty()) return 0.0;
  if (!absl::SimpleAtod(f, &v) || !std::isfinite(v) || v <= 0.0) {
    Fail("sigma", absl::StrCat(name, " = '", f,
                               "' must be a finite number > 0 (or empty for "
                               "the default)"));
  }
  return v;
}

int64_t CellReader::Index(int col, absl::string_view name, bool positive) {
  const absl::string_view f = Field(col);
  int64_t v = 0;
  if (f.empty()) {
    Fail("empty", absl::StrCat(name, " is empty"));
  } else if (!absl::SimpleAtoi(f, &v) || (positive && v < 1)) {
    Fail("index", absl::StrCat(name, " = '", f, "' is not a ",
                               positive ? "positive " : "", "integer"));
  }
  return v;
}

bool CellReader::Time(int col, absl::string_view name, bool required,
                      absl::Time* t) {
  const absl::string_view f = Field(col);
  if (f.empty()) {
    if (required) Fail("empty", absl::StrCat(name, " is empty"));
    return false;
  }
  absl::StatusOr<absl::Time> parsed = ParseTimestamp(f);
  if (!parsed.ok()) {
    Fail("time", absl::StrCat(name, ": ", parsed.status().message()));
    return false;
  }
  *t = *parsed;
  return true;
}

}  // namespace internal

namespace {

// "[-]SECONDS[.FRACTION]" exactly (a double would turn 1772360102.030
// into .029999...); false for anything else (exponents: SimpleAtod).
bool ParseDecimalSeconds(absl::string_view s, absl::Time* t) {
  const bool negative = absl::ConsumePrefix(&s, "-");
  const size_t dot = s.find('.');
  const absl::string_view whole = s.substr(0, dot);
  const absl::string_view fraction =
      dot == absl::string_view::npos ? "" : s.substr(dot + 1);
  if (whole.empty() || whole.size() > 15 || fraction.size() > 9) return false;
  for (absl::string_view part : {whole, fraction}) {
    for (char ch : part) {
      if (!absl::ascii_isdigit(static_cast<unsigned char>(ch))) return false;
    }
  }
  int64_t seconds = 0, nanos = 0;
  if (!absl::SimpleAtoi(whole, &seconds)) return false;
  for (size_t i = 0; i < 9; ++i) {
    nanos = nanos * 10 + (i < fraction.size() ? fraction[i] - '0' : 0);
  }
  const absl::Duration d = absl::Seconds(seconds) + absl::Nanoseconds(nanos);
  *t = absl::UnixEpoch() + (negative ? -d : d);
  return true;
}

}  // namespace

// Declared in merge.h.
absl::StatusOr<absl::Time> ParseTimestamp(absl::string_view text) {
  const std::string s(absl::StripAsciiWhitespace(text));
  double seconds = 0.0;
  if (absl::Time t; ParseDecimalSeconds(s, &t)) return t;
  if (absl::SimpleAtod(s, &seconds)) {
    if (std::isfinite(seconds)) {
      return absl::UnixEpoch() + absl::Seconds(seconds);
    }
  } else {
    std::string rfc = s;
    if (rfc.size() > 10 && rfc[10] == ' ') rfc[10] = 'T';
    absl::Time t;
    std::string error;
    if (absl::ParseTime(absl::RFC3339_full, rfc, &t, &error)) return t;
  }
  return internal::InvalidMergeInput(
      absl::StrCat("'", s,
                   "' is not a time (RFC 3339 with an offset, e.g. "
                   "2026-03-01T10:15:02.250Z, or unix seconds)"));
}

}  // namespace d2delta::calibration
