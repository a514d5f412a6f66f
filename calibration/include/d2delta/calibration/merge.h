#ifndef D2DELTA_CALIBRATION_MERGE_H_
#define D2DELTA_CALIBRATION_MERGE_H_

/// @file
/// Joins a capture file (`d2ctl calibrate capture`: the joint angles the
/// backend reported at each pose, positions still empty) with the measuring
/// device's export (the measured tool positions) into calibration samples,
/// after checking both files for gaps. Either every capture row finds
/// exactly one device row and the result is complete, or the error lists
/// every problem (file, line, rule) and nothing is merged.
///
/// Capture CSV (strict, the format d2ctl writes): header
/// `index,time,theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm` (any order; index,
/// theta1_rad and theta4_rad required, time required to join by time; no
/// other columns); index a positive integer, unique, without gaps; the
/// position columns empty.
///
/// Device CSV (an export: columns it does not use are ignored): the columns
/// named by DeviceColumns; x and y in mm, in the device's frame; sigma
/// optional (empty: the default); index or time to join on.
///
/// Both files: blank lines and lines starting with '#' are skipped; CRLF and
/// a UTF-8 BOM are accepted; a field in double quotes loses them (no commas
/// inside). Times are RFC 3339 with a UTC offset
/// (`2026-03-01T10:15:02.250Z`, a space for the T allowed) or unix seconds
/// (`1772360102.25`).
///
/// Rules, as named in the messages: header, field-count, empty, number,
/// not-finite, index, time, sigma, filled (a capture position column is not
/// empty), duplicate-index, missing-index (a gap in the capture's indices),
/// no-device-row, no-capture-row, beyond-tolerance (joining by time: no
/// device row close enough), ambiguous-time (two candidates, or one device
/// row claimed by two capture rows).

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "d2delta/calibration/samples.h"

namespace d2delta::calibration {

/// How a capture row finds its device row.
enum class MergeKey {
  kIndex,  ///< Equal pose index.
  kTime,   ///< The only device time stamp within the tolerance.
};

/// Column names in the device export.
struct DeviceColumns {
  std::string index = "index";
  std::string time = "time";
  std::string x = "x_mm";
  std::string y = "y_mm";
  /// Used when the header has it; "" never.
  std::string sigma = "sigma_mm";
};

struct MergeOptions {
  MergeKey key = MergeKey::kIndex;
  /// Joining by time: largest |device time - capture time|.
  absl::Duration time_tolerance = absl::Milliseconds(50);
  DeviceColumns device;
  /// Accept device rows that no capture row claims (a device logging
  /// continuously); by default they are a no-capture-row error.
  bool allow_extra_device_rows = false;
  /// At most this many problems are listed (the count is complete).
  int max_listed_errors = 20;
};

/// "x=X,y=Y,sigma=U,index=Point,time=Stamp" (any subset; keys index, time,
/// x, y, sigma) -> `columns`. @return INVALID_ARGUMENT for an unknown key,
/// a repeated key, an empty name or a pair without '='.
absl::Status ParseDeviceColumns(absl::string_view spec, DeviceColumns* columns);

/// RFC 3339 with an offset ("Z", "+01:00"; fractional seconds; 'T', 't' or
/// ' ' between date and time) or finite unix seconds. @return
/// INVALID_ARGUMENT saying which forms are accepted.
absl::StatusOr<absl::Time> ParseTimestamp(absl::string_view text);

/// Joins the capture text with the device text (sources name them in
/// messages). @return the samples in the capture's row order (joints from
/// the capture, position and sigma from the device; `line` is the sample's
/// line in SamplesToCsv's output), or INVALID_ARGUMENT:
///   "merge: 2 problems, nothing merged:
///     capture.csv:5: [duplicate-index] index 4 again (first at line 4)
///     device.csv:9: [no-capture-row] index 12: no capture row has it"
absl::StatusOr<std::vector<Sample>> MergeCaptureCsv(
    absl::string_view capture_text, absl::string_view capture_source,
    absl::string_view device_text, absl::string_view device_source,
    const MergeOptions& options = {});

/// Reads both files and merges them. @return NOT_FOUND for a file that
/// cannot be opened, else as MergeCaptureCsv.
absl::StatusOr<std::vector<Sample>> MergeCaptureFiles(
    const std::string& capture_path, const std::string& device_path,
    const MergeOptions& options = {});

}  // namespace d2delta::calibration

#endif  // D2DELTA_CALIBRATION_MERGE_H_
