#include "d2delta/client/record_csv.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <initializer_list>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace d2delta::client {
namespace {

constexpr char kRowEnd[] = "\r\n";

void AppendRow(std::initializer_list<double> values, std::string* out) {
  bool first = true;
  for (double v : values) {
    if (!first) out->push_back(',');
    first = false;
    out->append(FormatCsvNumber(v));
  }
  out->append(kRowEnd);
}

std::string Header(const std::vector<std::string>& columns) {
  return absl::StrCat(absl::StrJoin(columns, ","), kRowEnd);
}

absl::Status WriteFile(const std::string& text, const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) return absl::InternalError(absl::StrCat("cannot write ", path));
  return absl::OkStatus();
}

}  // namespace

const std::vector<std::string>& RecordCsvColumns() {
  static const std::vector<std::string>* const columns =
      new std::vector<std::string>{
          "time_s",
          "braking",
          "planned_x_mm",
          "planned_y_mm",
          "planned_vx_mm_per_s",
          "planned_vy_mm_per_s",
          "planned_ax_mm_per_s2",
          "planned_ay_mm_per_s2",
          "measured_x_mm",
          "measured_y_mm",
          "measured_vx_mm_per_s",
          "measured_vy_mm_per_s",
          "measured_ax_mm_per_s2",
          "measured_ay_mm_per_s2",
          "commanded_theta1_rad",
          "commanded_theta4_rad",
          "measured_theta1_rad",
          "measured_theta4_rad",
      };
  return *columns;
}

const std::vector<std::string>& PlanCsvColumns() {
  static const std::vector<std::string>* const columns =
      new std::vector<std::string>{"time_s",      "x_mm",        "y_mm",
                                   "vx_mm_per_s", "vy_mm_per_s", "theta1_rad",
                                   "theta4_rad"};
  return *columns;
}

std::string FormatCsvNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  // Shortest round-trip digits and exponent, then Python's layout: fixed
  // notation for exponents in [-4, 16), with ".0" when integral.
  char buf[64];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof(buf), value,
                                               std::chars_format::scientific);
  const std::string text(buf, r.ptr);
  const size_t e = text.find('e');
  const bool negative = text[0] == '-';
  std::string digits;
  for (size_t i = negative ? 1 : 0; i < e; ++i) {
    if (text[i] != '.') digits.push_back(text[i]);
  }
  const int exponent = std::atoi(text.c_str() + e + 1);
  const int point = exponent + 1;  // digits before the decimal point
  const int n = static_cast<int>(digits.size());
  std::string out = negative ? "-" : "";
  if (point > -4 && point <= 16) {
    if (point <= 0) {
      out += "0." + std::string(static_cast<size_t>(-point), '0') + digits;
    } else if (point >= n) {
      out += digits + std::string(static_cast<size_t>(point - n), '0') + ".0";
    } else {
      out += digits.substr(0, static_cast<size_t>(point)) + "." +
             digits.substr(static_cast<size_t>(point));
    }
    return out;
  }
  out += digits.substr(0, 1);
  if (n > 1) out += "." + digits.substr(1);
  const int magnitude = std::abs(exponent);
  return absl::StrCat(out, "e", exponent < 0 ? "-" : "+",
                      magnitude < 10 ? "0" : "", magnitude);
}

std::string RecordCsv(const v1::GetExecutionRecordResponse& record) {
  std::string out = Header(RecordCsvColumns());
  for (const v1::RecordSample& s : record.samples()) {
    const v1::ToolMotion& p = s.planned_tool();
    const v1::ToolMotion& m = s.measured_tool();
    out.append(FormatCsvNumber(s.time_s()));
    out.append(s.braking() ? ",1," : ",0,");
    AppendRow({p.position().x_mm(), p.position().y_mm(),
               p.velocity().vx_mm_per_s(), p.velocity().vy_mm_per_s(),
               p.acceleration().ax_mm_per_s2(), p.acceleration().ay_mm_per_s2(),
               m.position().x_mm(), m.position().y_mm(),
               m.velocity().vx_mm_per_s(), m.velocity().vy_mm_per_s(),
               m.acceleration().ax_mm_per_s2(), m.acceleration().ay_mm_per_s2(),
               s.commanded().theta1_rad(), s.commanded().theta4_rad(),
               s.measured_joints().position().theta1_rad(),
               s.measured_joints().position().theta4_rad()},
              &out);
  }
  return out;
}

std::string PlanCsv(const v1::PlanMotionResponse& plan) {
  std::string out = Header(PlanCsvColumns());
  for (const v1::TrajectorySample& s : plan.samples()) {
    AppendRow(
        {s.time_s(), s.tool().position().x_mm(), s.tool().position().y_mm(),
         s.tool().velocity().vx_mm_per_s(), s.tool().velocity().vy_mm_per_s(),
         s.joints().position().theta1_rad(),
         s.joints().position().theta4_rad()},
        &out);
  }
  return out;
}

absl::Status WriteRecordCsv(const v1::GetExecutionRecordResponse& record,
                            const std::string& path) {
  return WriteFile(RecordCsv(record), path);
}

absl::Status WritePlanCsv(const v1::PlanMotionResponse& plan,
                          const std::string& path) {
  return WriteFile(PlanCsv(plan), path);
}

double MaxPositionErrorMm(const v1::GetExecutionRecordResponse& record) {
  double max_mm = 0.0;
  for (const v1::RecordSample& s : record.samples()) {
    const v1::ToolPoint& p = s.planned_tool().position();
    const v1::ToolPoint& m = s.measured_tool().position();
    max_mm =
        std::max(max_mm, std::hypot(p.x_mm() - m.x_mm(), p.y_mm() - m.y_mm()));
  }
  return max_mm;
}

}  // namespace d2delta::client
