#ifndef D2DELTA_CLIENT_RECORD_CSV_H_
#define D2DELTA_CLIENT_RECORD_CSV_H_

/// @file
/// CSV files of execution records and plans. The record CSV is byte for
/// byte what the Python client's Robot.record_csv writes: the header
/// RECORD_CSV_COLUMNS, one row per sample, numbers as Python's repr()
/// (shortest round trip: "0.1", "-155.0", "1e-05"), braking as 0/1, rows
/// ended by "\r\n" (Python's csv module, RFC 4180).

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "d2delta/v1/motion_service.pb.h"

namespace d2delta::client {

/// The record columns (the Python client's RECORD_CSV_COLUMNS).
const std::vector<std::string>& RecordCsvColumns();
/// The plan columns (`d2ctl plan --csv`): time_s, x_mm, y_mm, vx_mm_per_s,
/// vy_mm_per_s, theta1_rad, theta4_rad.
const std::vector<std::string>& PlanCsvColumns();

/// A number as Python's repr() writes it ("nan", "inf" and "-inf" too).
std::string FormatCsvNumber(double value);

std::string RecordCsv(const v1::GetExecutionRecordResponse& record);
std::string PlanCsv(const v1::PlanMotionResponse& plan);
/// @return INTERNAL naming the file when it cannot be written.
absl::Status WriteRecordCsv(const v1::GetExecutionRecordResponse& record,
                            const std::string& path);
absl::Status WritePlanCsv(const v1::PlanMotionResponse& plan,
                          const std::string& path);

/// Largest distance between the planned and the measured tool position over
/// the record's samples, mm (0 without samples).
double MaxPositionErrorMm(const v1::GetExecutionRecordResponse& record);

}  // namespace d2delta::client

#endif  // D2DELTA_CLIENT_RECORD_CSV_H_
