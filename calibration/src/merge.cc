#include "d2delta/calibration/merge.h"

#include <cstdint>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "merge_csv.h"

namespace d2delta::calibration {
namespace {

using internal::CellReader;
using internal::ColumnOf;
using internal::FieldCountOk;
using internal::Problems;
using internal::SplitMergeCsv;

std::string TimeText(absl::Time t) {
  return absl::FormatTime("%Y-%m-%dT%H:%M:%E3SZ", t, absl::UTCTimeZone());
}

std::string FormatOffset(absl::Duration d) {
  return absl::StrFormat("%+.1f ms", absl::ToDoubleMilliseconds(d));
}

// One good row of each file.
struct CaptureRow {
  int line = 0;
  int64_t index = 0;
  bool has_time = false;
  absl::Time time;
  core::JointAngles joints;
};
struct DeviceRow {
  int line = 0;
  int64_t index = 0;
  absl::Time time;
  core::Point2Mm position;
  double sigma_mm = 0.0;
};

std::vector<CaptureRow> ReadCapture(absl::string_view text,
                                    absl::string_view source, MergeKey key,
                                    Problems* problems) {
  static const char* const kColumns[] = {
      "index", "time", "theta1_rad", "theta4_rad", "x_mm", "y_mm", "sigma_mm"};
  constexpr char kHeader[] =
      "index,time,theta1_rad,theta4_rad,x_mm,y_mm,sigma_mm";
  const util::CsvTable t = SplitMergeCsv(text);
  std::vector<CaptureRow> rows;
  if (t.header_line == 0) {
    problems->Add(source, 0, "header",
                  absl::StrCat("no header row (expected ", kHeader, ")"));
    return rows;
  }
  bool header_ok = true;
  for (size_t c = 0; c < t.header.size(); ++c) {
    const std::string& name = t.header[c];
    bool known = false;
    for (const char* k : kColumns) known = known || name == k;
    if (!known) {
      problems->Add(source, t.header_line, "header",
                    absl::StrCat("unknown column '", name, "' (a capture has ",
                                 kHeader, ")"));
      header_ok = false;
    } else if (ColumnOf(t, name) != static_cast<int>(c)) {
      problems->Add(source, t.header_line, "header",
                    absl::StrCat("column '", name, "' appears twice"));
      header_ok = false;
    }
  }
  std::vector<std::string> required = {"index", "theta1_rad", "theta4_rad"};
  if (key == MergeKey::kTime) required.push_back("time");
  for (const std::string& name : required) {
    if (ColumnOf(t, name) < 0) {
      problems->Add(
          source, t.header_line, "header",
          absl::StrCat("the header lacks column '", name, "'",
                       name == "time" ? " (needed to join by time)" : ""));
      header_ok = false;
    }
  }
  if (!header_ok) return rows;
  if (t.rows.empty()) {
    problems->Add(source, 0, "empty", "no rows after the header");
    return rows;
  }
  const int index_col = ColumnOf(t, "index"), time_col = ColumnOf(t, "time");
  const int t1_col = ColumnOf(t, "theta1_rad"),
            t4_col = ColumnOf(t, "theta4_rad");
  for (const util::CsvRow& r : t.rows) {
    if (!FieldCountOk(source, t, r, problems)) continue;
    CellReader cells(source, r, problems);
    CaptureRow row;
    row.line = r.line;
    row.index = cells.Index(index_col, "index", /*positive=*/true);
    row.has_time =
        cells.Time(time_col, "time", key == MergeKey::kTime, &row.time);
    row.joints.theta1_rad = cells.Number(t1_col, "theta1_rad");
    row.joints.theta4_rad = cells.Number(t4_col, "theta4_rad");
    for (const char* name : {"x_mm", "y_mm", "sigma_mm"}) {
      const absl::string_view f = cells.Field(ColumnOf(t, name));
      if (!f.empty()) {
        cells.Fail("filled", absl::StrCat(name, " = '", f,
                                          "': a capture's position columns "
                                          "must be empty (merge fills them "
                                          "from the device)"));
      }
    }
    if (cells.ok()) rows.push_back(row);
  }
  return rows;
}

std::vector<DeviceRow> ReadDevice(absl::string_view text,
                                  absl::string_view source,
                                  const MergeOptions& options,
                                  Problems* problems) {
  const DeviceColumns& names = options.device;
  const util::CsvTable t = SplitMergeCsv(text);
  std::vector<DeviceRow> rows;
  if (t.header_line == 0) {
    problems->Add(source, 0, "header", "no header row");
    return rows;
  }
  const std::string& key_name =
      options.key == MergeKey::kIndex ? names.index : names.time;
  bool header_ok = true;
  // The columns used must each be there once; the others are ignored.
  const struct {
    const char* role;
    const std::string& name;
    bool required;
  } used[] = {
      {options.key == MergeKey::kIndex ? "index" : "time", key_name, true},
      {"x", names.x, true},
      {"y", names.y, true},
      {"sigma", names.sigma, false}};
  for (const auto& u : used) {
    int count = 0;
    for (const std::string& h : t.header) count += h == u.name ? 1 : 0;
    if (count > 1) {
      problems->Add(source, t.header_line, "header",
                    absl::StrCat("column '", u.name, "' (", u.role,
                                 ") appears ", count, " times"));
      header_ok = false;
    } else if (count == 0 && u.required) {
      problems->Add(
          source, t.header_line, "header",
          absl::StrCat("no column '", u.name, "' for ", u.role,
                       " (columns: ", absl::StrJoin(t.header, ","), ")"));
      header_ok = false;
    }
  }
  if (!header_ok) return rows;
  if (t.rows.empty()) {
    problems->Add(source, 0, "empty", "no rows after the header");
    return rows;
  }
  const int key_col = ColumnOf(t, key_name), x_col = ColumnOf(t, names.x),
            y_col = ColumnOf(t, names.y),
            sigma_col = names.sigma.empty() ? -1 : ColumnOf(t, names.sigma);
  for (const util::CsvRow& r : t.rows) {
    if (!FieldCountOk(source, t, r, problems)) continue;
    CellReader cells(source, r, problems);
    DeviceRow row;
    row.line = r.line;
    if (options.key == MergeKey::kIndex) {
      row.index = cells.Index(key_col, key_name, /*positive=*/false);
    } else {
      cells.Time(key_col, key_name, /*required=*/true, &row.time);
    }
    row.position.x_mm = cells.Number(x_col, names.x);
    row.position.y_mm = cells.Number(y_col, names.y);
    row.sigma_mm = cells.Sigma(sigma_col, names.sigma);
    if (cells.ok()) rows.push_back(row);
  }
  return rows;
}

// Duplicates and gaps of the capture's indices.
void CheckCaptureIndices(const std::vector<CaptureRow>& rows,
                         absl::string_view source, Problems* problems) {
  std::map<int64_t, int> line_of;  // index -> first line
  for (const CaptureRow& r : rows) {
    auto [it, inserted] = line_of.emplace(r.index, r.line);
    if (!inserted) {
      problems->Add(source, r.line, "duplicate-index",
                    absl::StrCat("index ", r.index, " again (first at line ",
                                 it->second, ")"));
    }
  }
  for (auto it = line_of.begin(); std::next(it) != line_of.end(); ++it) {
    const auto next = std::next(it);
    if (next->first == it->first + 1) continue;
    const int64_t from = it->first + 1, to = next->first - 1;
    problems->Add(
        source, next->second, "missing-index",
        absl::StrCat(from == to ? "index " : "indices ", from,
                     from == to ? "" : absl::StrCat("-", to), " missing (",
                     it->first, " at line ", it->second, ", ", next->first,
                     " at line ", next->second, ")"));
  }
}

// For each capture row, its device row (position in `device`), or -1.
std::vector<int> JoinByIndex(const std::vector<CaptureRow>& capture,
                             const std::vector<DeviceRow>& device,
                             absl::string_view capture_source,
                             absl::string_view device_source,
                             const MergeOptions& options, Problems* problems) {
  std::map<int64_t, int> device_of;  // index -> first device row
  for (size_t d = 0; d < device.size(); ++d) {
    auto [it, inserted] =
        device_of.emplace(device[d].index, static_cast<int>(d));
    if (!inserted) {
      problems->Add(
          device_source, device[d].line, "duplicate-index",
          absl::StrCat(options.device.index, " ", device[d].index,
                       " again (first at line ", device[it->second].line, ")"));
    }
  }
  std::map<int64_t, int> capture_line;
  std::vector<int> match(capture.size(), -1);
  for (size_t c = 0; c < capture.size(); ++c) {
    capture_line.emplace(capture[c].index, capture[c].line);
    auto it = device_of.find(capture[c].index);
    if (it == device_of.end()) {
      problems->Add(capture_source, capture[c].line, "no-device-row",
                    absl::StrCat("index ", capture[c].index, ": no row of ",
                                 device_source, " has it"));
    } else {
      match[c] = it->second;
    }
  }
  if (!options.allow_extra_device_rows) {
    for (const DeviceRow& d : device) {
      if (capture_line.count(d.index) == 0) {
        problems->Add(device_source, d.line, "no-capture-row",
                      absl::StrCat(options.device.index, " ", d.index,
                                   ": no row of ", capture_source, " has it"));
      }
    }
  }
  return match;
}

std::vector<int> JoinByTime(const std::vector<CaptureRow>& capture,
                            const std::vector<DeviceRow>& device,
                            absl::string_view capture_source,
                            absl::string_view device_source,
                            const MergeOptions& options, Problems* problems) {
  const absl::Duration tol = options.time_tolerance;
  std::vector<int> match(capture.size(), -1);
  std::vector<std::vector<int>> claimed_by(device.size());  // capture rows
  for (size_t c = 0; c < capture.size(); ++c) {
    const absl::Time t = capture[c].time;
    std::vector<int> candidates;
    int nearest = -1;
    for (size_t d = 0; d < device.size(); ++d) {
      const absl::Duration off = device[d].time - t;
      if (absl::AbsDuration(off) <= tol) {
        candidates.push_back(static_cast<int>(d));
      }
      if (nearest < 0 ||
          absl::AbsDuration(off) < absl::AbsDuration(device[nearest].time - t))
        nearest = static_cast<int>(d);
    }
    const std::string what =
        absl::StrCat("index ", capture[c].index, " at ", TimeText(t), ": ");
    if (candidates.empty()) {
      problems->Add(
          capture_source, capture[c].line, "beyond-tolerance",
          absl::StrCat(what, "no row of ", device_source, " within ",
                       absl::ToDoubleMilliseconds(tol), " ms (nearest: line ",
                       device[nearest].line, ", ",
                       FormatOffset(device[nearest].time - t), ")"));
    } else if (candidates.size() > 1) {
      std::vector<std::string> listed;
      for (int d : candidates) {
        listed.push_back(absl::StrCat("line ", device[d].line, " (",
                                      FormatOffset(device[d].time - t), ")"));
      }
      problems->Add(
          capture_source, capture[c].line, "ambiguous-time",
          absl::StrCat(what, candidates.size(), " rows of ", device_source,
                       " within ", absl::ToDoubleMilliseconds(tol),
                       " ms: ", absl::StrJoin(listed, ", ")));
    } else {
      match[c] = candidates[0];
      claimed_by[candidates[0]].push_back(static_cast<int>(c));
    }
  }
  for (size_t d = 0; d < device.size(); ++d) {
    if (claimed_by[d].size() > 1) {
      std::vector<std::string> lines;
      for (int c : claimed_by[d])
        lines.push_back(absl::StrCat(capture[c].line));
      problems->Add(
          device_source, device[d].line, "ambiguous-time",
          absl::StrCat(TimeText(device[d].time), " is within ",
                       absl::ToDoubleMilliseconds(tol), " ms of lines ",
                       absl::StrJoin(lines, ", "), " of ", capture_source));
    } else if (claimed_by[d].empty() && !options.allow_extra_device_rows) {
      problems->Add(
          device_source, device[d].line, "no-capture-row",
          absl::StrCat(TimeText(device[d].time), ": no row of ", capture_source,
                       " within ", absl::ToDoubleMilliseconds(tol), " ms"));
    }
  }
  return match;
}

}  // namespace

absl::Status ParseDeviceColumns(absl::string_view spec,
                                DeviceColumns* columns) {
  DeviceColumns out = *columns;
  std::vector<std::string> seen;
  for (absl::string_view pair : absl::StrSplit(spec, ',', absl::SkipEmpty())) {
    const std::vector<absl::string_view> kv =
        absl::StrSplit(pair, absl::MaxSplits('=', 1));
    const std::string key(absl::StripAsciiWhitespace(kv[0]));
    const std::string name(kv.size() == 2 ? absl::StripAsciiWhitespace(kv[1])
                                          : "");
    if (kv.size() != 2 || key.empty() || name.empty()) {
      return internal::InvalidMergeInput(absl::StrCat(
          "device columns: '", pair, "' is not KEY=NAME (e.g. x=X,y=Y)"));
    }
    std::string* target = key == "index"   ? &out.index
                          : key == "time"  ? &out.time
                          : key == "x"     ? &out.x
                          : key == "y"     ? &out.y
                          : key == "sigma" ? &out.sigma
                                           : nullptr;
    if (target == nullptr) {
      return internal::InvalidMergeInput(
          absl::StrCat("device columns: unknown key '", key,
                       "' (known: index, time, x, y, sigma)"));
    }
    for (const std::string& s : seen) {
      if (s == key) {
        return internal::InvalidMergeInput(
            absl::StrCat("device columns: '", key, "' given twice"));
      }
    }
    seen.push_back(key);
    *target = name;
  }
  *columns = out;
  return absl::OkStatus();
}

absl::StatusOr<std::vector<Sample>> MergeCaptureCsv(
    absl::string_view capture_text, absl::string_view capture_source,
    absl::string_view device_text, absl::string_view device_source,
    const MergeOptions& options) {
  Problems problems(options.max_listed_errors);
  const std::vector<CaptureRow> capture =
      ReadCapture(capture_text, capture_source, options.key, &problems);
  const std::vector<DeviceRow> device =
      ReadDevice(device_text, device_source, options, &problems);
  // Joining half-read files would only add spurious gaps.
  if (problems.count() > 0) return problems.ToStatus();
  CheckCaptureIndices(capture, capture_source, &problems);
  const std::vector<int> match =
      options.key == MergeKey::kIndex
          ? JoinByIndex(capture, device, capture_source, device_source, options,
                        &problems)
          : JoinByTime(capture, device, capture_source, device_source, options,
                       &problems);
  if (problems.count() > 0) return problems.ToStatus();
  std::vector<Sample> samples;
  samples.reserve(capture.size());
  for (size_t c = 0; c < capture.size(); ++c) {
    const DeviceRow& d = device[match[c]];
    Sample s;
    s.joints = capture[c].joints;
    s.measured = d.position;
    s.sigma_mm = d.sigma_mm;
    s.line = static_cast<int>(c) + 2;  // below SamplesToCsv's header
    samples.push_back(s);
  }
  return samples;
}

absl::StatusOr<std::vector<Sample>> MergeCaptureFiles(
    const std::string& capture_path, const std::string& device_path,
    const MergeOptions& options) {
  std::string capture, device;
  if (absl::Status s = ReadTextFile(capture_path, &capture); !s.ok()) return s;
  if (absl::Status s = ReadTextFile(device_path, &device); !s.ok()) return s;
  return MergeCaptureCsv(capture, capture_path, device, device_path, options);
}

}  // namespace d2delta::calibration
