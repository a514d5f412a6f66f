#ifndef D2DELTA_CALIBRATION_SAMPLES_H_
#define D2DELTA_CALIBRATION_SAMPLES_H_

/// @file
/// Calibration samples (measured joint angles and measured tool position) and
/// their readers. A reader either returns every sample or an error listing
/// every bad line: nothing is ever fitted from a half-read file.
///
/// CSV: a header row naming the columns theta1_rad, theta4_rad, x_mm, y_mm
/// and optionally sigma_mm (in any order, each once), then one sample per
/// row. Blank lines and lines starting with '#' are skipped. No quoting.
/// An empty sigma_mm means "use the default". JSON: an array of objects with
/// the same keys, or an object {"samples": [...]}.

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "d2delta/core/types.h"

namespace d2delta::calibration {

/// One measurement.
struct Sample {
  /// Joint angles as the backend reports them (theta_joint; the model adds
  /// its offsets).
  core::JointAngles joints;
  /// Measured tool point o, in the measuring device's frame (mm).
  core::Point2Mm measured;
  /// Standard deviation of each measured coordinate; 0 means the default of
  /// CalibrationOptions.
  double sigma_mm = 0.0;
  /// 1-based line of the sample in its file (0 if not from a file).
  int line = 0;
  /// False for a pose still to be measured (read with allow_unmeasured).
  bool measured_valid = true;
};

struct SampleReadOptions {
  /// Accept rows whose x_mm and y_mm are both empty (poses from
  /// `d2calib suggest` not measured yet); they get measured_valid = false.
  bool allow_unmeasured = false;
  /// At most this many bad lines are listed in the error (the count is
  /// always complete).
  int max_listed_errors = 20;
};

/// Parses CSV text. `source` names it in messages ("samples.csv").
/// @return the samples, or INVALID_ARGUMENT listing the bad lines
///   ("samples.csv: 2 bad lines, nothing read:\n  line 4: x_mm = 'abc' is
///   not a number\n  ...").
absl::StatusOr<std::vector<Sample>> ParseSamplesCsv(
    absl::string_view text, absl::string_view source,
    const SampleReadOptions& options = {});

/// Parses JSON text (see the file comment). @return as ParseSamplesCsv; line
///   numbers are those of each sample's object.
absl::StatusOr<std::vector<Sample>> ParseSamplesJson(
    absl::string_view text, absl::string_view source,
    const SampleReadOptions& options = {});

/// Reads a file: JSON if its name ends in ".json", else CSV.
/// @return NOT_FOUND if it cannot be opened, else as the parsers.
absl::StatusOr<std::vector<Sample>> ReadSamplesFile(
    const std::string& path, const SampleReadOptions& options = {});

/// CSV text with the full header (theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm),
/// numbers with 17 significant digits; unmeasured positions and default
/// sigmas as empty fields.
std::string SamplesToCsv(const std::vector<Sample>& samples);

/// Reads a whole file into `text`. @return NOT_FOUND naming the path.
absl::Status ReadTextFile(const std::string& path, std::string* text);

}  // namespace d2delta::calibration

#endif  // D2DELTA_CALIBRATION_SAMPLES_H_
