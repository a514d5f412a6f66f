#include "d2delta/core/frames.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "d2delta/util/error_info.h"
#include "format.h"

namespace d2delta::core {
namespace {

using internal::Num;

absl::Status Bad(const std::string& field, const std::string& message) {
  return util::WithErrorInfo(absl::InvalidArgumentError(message),
                             util::kReasonInvalidValue, field);
}

absl::Status FiniteField(const std::string& field, double value) {
  if (std::isfinite(value)) return absl::OkStatus();
  return Bad(field, absl::StrCat(field, " = ", Num(value), " must be finite"));
}

}  // namespace

Point2Mm WorkFrame::VectorToRobot(Point2Mm v) const {
  const double c = std::cos(rotation_rad), s = std::sin(rotation_rad);
  return {c * v.x_mm - s * v.y_mm, s * v.x_mm + c * v.y_mm};
}

Point2Mm WorkFrame::VectorFromRobot(Point2Mm v) const {
  const double c = std::cos(rotation_rad), s = std::sin(rotation_rad);
  return {c * v.x_mm + s * v.y_mm, -s * v.x_mm + c * v.y_mm};
}

Point2Mm WorkFrame::ToRobot(Point2Mm p) const {
  return Point2Mm{x_mm, y_mm} + VectorToRobot(p);
}

Point2Mm WorkFrame::FromRobot(Point2Mm p) const {
  return VectorFromRobot(p - Point2Mm{x_mm, y_mm});
}

absl::Status WorkFrame::Validate(const std::string& field) const {
  for (const auto& [name, value] :
       {std::pair<const char*, double>{"x_mm", x_mm},
        {"y_mm", y_mm},
        {"rotation_rad", rotation_rad}}) {
    if (absl::Status s = FiniteField(absl::StrCat(field, ".", name), value);
        !s.ok()) {
      return s;
    }
  }
  if (std::fabs(rotation_rad) > 2.0 * M_PI) {
    const std::string f = absl::StrCat(field, ".rotation_rad");
    return Bad(f, absl::StrCat(f, " = ", Num(rotation_rad),
                               " must be within [-2 pi, 2 pi]"));
  }
  return absl::OkStatus();
}

absl::Status ToolOffset::Validate(const std::string& field) const {
  for (const auto& [name, value] :
       {std::pair<const char*, double>{"x_mm", x_mm}, {"y_mm", y_mm}}) {
    if (absl::Status s = FiniteField(absl::StrCat(field, ".", name), value);
        !s.ok()) {
      return s;
    }
  }
  constexpr double kMaxMm = 1000.0;
  if (std::hypot(x_mm, y_mm) > kMaxMm) {
    return Bad(field, absl::StrCat(field, " = (", Num(x_mm), ", ", Num(y_mm),
                                   ") mm is longer than ", Num(kMaxMm), " mm"));
  }
  return absl::OkStatus();
}

absl::Status ValidateCellName(const std::string& field,
                              const std::string& name) {
  const auto rule = [&](const char* why) {
    return Bad(field, absl::StrCat(field, " = \"", name, "\" ", why,
                                   " (1-63 characters: a-z, 0-9, '-', '_', "
                                   "starting with a letter)"));
  };
  if (name.empty()) return rule("is empty");
  if (name.size() > 63) return rule("is too long");
  if (!(name[0] >= 'a' && name[0] <= 'z')) {
    return rule("does not start with a letter");
  }
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '-' || c == '_';
    if (!ok) return rule("has a character outside the rule");
  }
  return absl::OkStatus();
}

}  // namespace d2delta::core
