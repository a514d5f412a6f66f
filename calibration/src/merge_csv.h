#ifndef D2DELTA_CALIBRATION_SRC_MERGE_CSV_H_
#define D2DELTA_CALIBRATION_SRC_MERGE_CSV_H_

// Internal to merge.cc: the CSV layer of `d2calib merge` (d2delta/
// calibration/merge.h) on top of csv_table.h: the list of problems (file,
// line, rule) and the reading of single cells.

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "d2delta/util/csv_table.h"

namespace d2delta::calibration::internal {

/// INVALID_ARGUMENT with the calibration's ErrorInfo (field "merge").
absl::Status InvalidMergeInput(const std::string& message);

/// Every problem of both files and of the join; one error lists them.
class Problems {
 public:
  explicit Problems(int max_listed);
  /// "SOURCE:LINE: [RULE] MESSAGE" (no ":LINE" when line is 0); each
  /// counts.
  void Add(absl::string_view source, int line, absl::string_view rule,
           const std::string& message);
  int count() const { return errors_.count(); }
  /// "merge: N problems, nothing merged:\n  ...\n  ... and K more
  /// problems" (INVALID_ARGUMENT, ErrorInfo field "merge").
  absl::Status ToStatus() const { return errors_.ToStatus(); }

 private:
  util::LineErrors errors_;
};

/// How merge reads its files: util::SplitCsv, fields unquoted ("X" -> X).
util::CsvTable SplitMergeCsv(absl::string_view text);

/// The position of `name` in the header, or -1.
int ColumnOf(const util::CsvTable& t, const std::string& name);

/// False (and a field-count problem) when `row` has not the header's
/// number of fields.
bool FieldCountOk(absl::string_view source, const util::CsvTable& t,
                  const util::CsvRow& row, Problems* problems);

/// Reads the cells of one row (of the right size), adding a problem for
/// each bad one; ok() says whether there was none.
class CellReader {
 public:
  CellReader(absl::string_view source, const util::CsvRow& row,
             Problems* problems)
      : source_(source), row_(row), problems_(problems) {}
  bool ok() const { return ok_; }
  /// "" for a column the header lacks (col < 0).
  absl::string_view Field(int col) const {
    return col < 0 ? absl::string_view() : absl::string_view(row_.fields[col]);
  }
  /// Adds a problem of this row.
  void Fail(absl::string_view rule, const std::string& message);
  /// A required finite number (rules empty, number, not-finite).
  double Number(int col, absl::string_view name);
  /// An optional sigma: 0 when empty, else finite and > 0 (rule sigma).
  double Sigma(int col, absl::string_view name);
  /// A required integer, >= 1 if `positive` (rules empty, index).
  int64_t Index(int col, absl::string_view name, bool positive);
  /// A time stamp (ParseTimestamp); an empty one is a problem only when
  /// `required`. @return whether `t` was set.
  bool Time(int col, absl::string_view name, bool required, absl::Time* t);

 private:
  absl::string_view source_;
  const util::CsvRow& row_;
  Problems* problems_;
  bool ok_ = true;
};

}  // namespace d2delta::calibration::internal

#endif  // D2DELTA_CALIBRATION_SRC_MERGE_CSV_H_
