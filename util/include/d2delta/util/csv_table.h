#ifndef D2DELTA_UTIL_CSV_TABLE_H_
#define D2DELTA_UTIL_CSV_TABLE_H_

/// @file
/// The CSV layer shared by the readers of samples (samples.h), of capture
/// and device files (merge.h) and of d2ctl's poses: a text split into its
/// header and rows, each with its line number, and the one error that
/// lists every bad line ("nothing is read from a half-good file").

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace d2delta::util {

/// One data row of a CsvTable.
struct CsvRow {
  /// 1-based line of the row in the text.
  int line = 0;
  /// The row's fields, trimmed (see SplitCsv).
  std::vector<std::string> fields;
};

/// A CSV text split into its header and data rows (SplitCsv).
struct CsvTable {
  /// 1-based line of the header; 0 when the text has none (it is empty or
  /// all blank lines and comments).
  int header_line = 0;
  /// The header's fields, trimmed like a row's.
  std::vector<std::string> header;
  /// The rows after the header, in order. Their field counts are as found
  /// (not checked against the header).
  std::vector<CsvRow> rows;
};

/// How SplitCsv reads a field.
struct CsvSplitOptions {
  /// Drop one pair of double quotes around a field and trim again
  /// (` "X" ` -> `X`). There are no escapes and no commas inside quotes:
  /// this is for files that quote every field, not real CSV quoting.
  bool unquote = false;
};

/// Splits `text` into lines and fields. A UTF-8 byte order mark at the
/// start and a '\r' at the end of a line (CRLF) are dropped. Lines that are
/// empty, all ASCII whitespace or whose first non-blank character is '#'
/// are skipped (they keep their numbers: the lines counted are the text's).
/// The first other line is the header, the rest are rows. Fields are split
/// on every ',' and trimmed of ASCII whitespace; an empty field stays ("").
CsvTable SplitCsv(absl::string_view text, const CsvSplitOptions& options = {});

/// How a LineErrors words its error (see ToStatus).
struct LineErrorsOptions {
  /// At most this many entries are listed; the count is always complete.
  int max_listed = 20;
  /// What is counted, for one and for several ("1 bad line",
  /// "... and 3 more bad lines").
  std::string singular = "bad line";
  std::string plural = "bad lines";
  /// What did not happen because of them.
  std::string outcome = "nothing read";
  /// Not empty: the error carries WithErrorInfo(INVALID_VALUE, this
  /// field).
  std::string error_field;
};

/// Collects the problems found in a text and builds the one
/// INVALID_ARGUMENT that lists them:
///
///     samples.csv: 2 bad lines, nothing read:
///       line 3: theta4_rad = 'zz' is not a number
///       line 4: expected 4 fields, found 2
///
/// and, beyond max_listed, a last "  ... and 25 more bad lines".
class LineErrors {
 public:
  /// `source` names the text ("samples.csv", "merge").
  explicit LineErrors(absl::string_view source,
                      const LineErrorsOptions& options = {});

  /// Adds a problem of line `line` ("line 4: MESSAGE"). Problems of one line
  /// added one after the other count as one bad line (readers go through
  /// the lines in order). A line <= 0 (unknown) is as AddEntry(message).
  void Add(int line, absl::string_view message);
  /// Adds an entry listed as given and counted on its own.
  void AddEntry(absl::string_view entry);

  /// True when nothing was added.
  bool empty() const { return count_ == 0; }
  /// Bad lines (and entries) so far.
  int count() const { return count_; }

  /// "SOURCE: N bad lines, nothing read:" with the listed entries, one per
  /// line, indented by two spaces, then "... and K more bad lines" if some
  /// were left out (singular forms for 1). INVALID_ARGUMENT, with the
  /// ErrorInfo of `error_field` if set. Only meaningful when !empty().
  absl::Status ToStatus() const;

 private:
  void Append(std::string entry);

  std::string source_;
  LineErrorsOptions options_;
  int count_ = 0;
  int last_line_ = 0;  ///< line of the last Add; 0 after an entry
  std::vector<std::string> listed_;
};

}  // namespace d2delta::util

#endif  // D2DELTA_UTIL_CSV_TABLE_H_
