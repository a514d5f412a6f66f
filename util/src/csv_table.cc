#include "d2delta/util/csv_table.h"

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "d2delta/util/error_info.h"

namespace d2delta::util {
namespace {

std::vector<std::string> SplitFields(absl::string_view raw,
                                     const CsvSplitOptions& options) {
  std::vector<std::string> fields;
  for (absl::string_view f : absl::StrSplit(raw, ',')) {
    f = absl::StripAsciiWhitespace(f);
    if (options.unquote && f.size() >= 2 && f.front() == '"' &&
        f.back() == '"') {
      f = absl::StripAsciiWhitespace(f.substr(1, f.size() - 2));
    }
    fields.emplace_back(f);
  }
  return fields;
}

}  // namespace

CsvTable SplitCsv(absl::string_view text, const CsvSplitOptions& options) {
  if (absl::StartsWith(text, "\xEF\xBB\xBF")) text.remove_prefix(3);  // BOM
  CsvTable table;
  int line = 0;
  for (absl::string_view raw : absl::StrSplit(text, '\n')) {
    ++line;
    if (absl::EndsWith(raw, "\r")) raw.remove_suffix(1);
    const absl::string_view stripped = absl::StripAsciiWhitespace(raw);
    if (stripped.empty() || stripped[0] == '#') continue;
    if (table.header_line == 0) {
      table.header_line = line;
      table.header = SplitFields(raw, options);
    } else {
      table.rows.push_back({line, SplitFields(raw, options)});
    }
  }
  return table;
}

LineErrors::LineErrors(absl::string_view source,
                       const LineErrorsOptions& options)
    : source_(source), options_(options) {
  options_.max_listed = std::max(options_.max_listed, 0);
}

void LineErrors::Add(int line, absl::string_view message) {
  if (line <= 0) {
    AddEntry(message);
    return;
  }
  if (line != last_line_) ++count_;
  last_line_ = line;
  Append(absl::StrCat("line ", line, ": ", message));
}

void LineErrors::AddEntry(absl::string_view entry) {
  ++count_;
  last_line_ = 0;
  Append(std::string(entry));
}

void LineErrors::Append(std::string entry) {
  if (count_ <= options_.max_listed) listed_.push_back(std::move(entry));
}

absl::Status LineErrors::ToStatus() const {
  const auto noun = [this](int n) -> const std::string& {
    return n == 1 ? options_.singular : options_.plural;
  };
  std::string text = absl::StrCat(source_, ": ", count_, " ", noun(count_),
                                  ", ", options_.outcome, ":");
  for (const std::string& l : listed_) absl::StrAppend(&text, "\n  ", l);
  const int more = count_ - options_.max_listed;
  if (more > 0)
    absl::StrAppend(&text, "\n  ... and ", more, " more ", noun(more));
  absl::Status status = absl::InvalidArgumentError(text);
  if (options_.error_field.empty()) return status;
  return WithErrorInfo(std::move(status), kReasonInvalidValue,
                       options_.error_field);
}

}  // namespace d2delta::util
