#include "d2delta/calibration/parameters.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "d2delta/util/error_info.h"

namespace d2delta::calibration {
namespace {

struct ParameterInfo {
  const char* name;
  const char* unit;
};

constexpr ParameterInfo kInfo[kParameterCount] = {
    {"l1_mm", "mm"},
    {"l2_mm", "mm"},
    {"l3_mm", "mm"},
    {"l4_mm", "mm"},
    {"l5_mm", "mm"},
    {"l6_mm", "mm"},
    {"theta1_offset_rad", "rad"},
    {"theta4_offset_rad", "rad"},
    {"frame_x_mm", "mm"},
    {"frame_y_mm", "mm"},
    {"frame_rotation_rad", "rad"},
};

}  // namespace

const char* ParameterName(Parameter p) { return kInfo[Index(p)].name; }
const char* ParameterUnit(Parameter p) { return kInfo[Index(p)].unit; }

bool ParameterFromName(absl::string_view name, Parameter* p) {
  for (const Parameter candidate : kAllParameters) {
    if (name == ParameterName(candidate)) {
      *p = candidate;
      return true;
    }
  }
  return false;
}

ParameterVector ToVector(const core::GeometrySpec& g, const DeviceFrame& f) {
  ParameterVector v;
  v[Index(Parameter::kL1)] = g.l1_mm;
  v[Index(Parameter::kL2)] = g.l2_mm;
  v[Index(Parameter::kL3)] = g.l3_mm;
  v[Index(Parameter::kL4)] = g.l4_mm;
  v[Index(Parameter::kL5)] = g.l5_mm;
  v[Index(Parameter::kL6)] = g.l6_mm;
  v[Index(Parameter::kTheta1Offset)] = g.theta1_offset_rad;
  v[Index(Parameter::kTheta4Offset)] = g.theta4_offset_rad;
  v[Index(Parameter::kFrameX)] = f.x_mm;
  v[Index(Parameter::kFrameY)] = f.y_mm;
  v[Index(Parameter::kFrameRotation)] = f.rotation_rad;
  return v;
}

void FromVector(const ParameterVector& v, core::GeometrySpec* g,
                DeviceFrame* f) {
  g->l1_mm = v[Index(Parameter::kL1)];
  g->l2_mm = v[Index(Parameter::kL2)];
  g->l3_mm = v[Index(Parameter::kL3)];
  g->l4_mm = v[Index(Parameter::kL4)];
  g->l5_mm = v[Index(Parameter::kL5)];
  g->l6_mm = v[Index(Parameter::kL6)];
  g->theta1_offset_rad = v[Index(Parameter::kTheta1Offset)];
  g->theta4_offset_rad = v[Index(Parameter::kTheta4Offset)];
  f->x_mm = v[Index(Parameter::kFrameX)];
  f->y_mm = v[Index(Parameter::kFrameY)];
  f->rotation_rad = v[Index(Parameter::kFrameRotation)];
}

ParameterSettings::ParameterSettings() {
  for (const Parameter p :
       {Parameter::kL1, Parameter::kL2, Parameter::kL3, Parameter::kL4,
        Parameter::kL5, Parameter::kTheta1Offset, Parameter::kTheta4Offset}) {
    (*this)[p].free = true;
  }
}

int ParameterSettings::FreeCount() const {
  int n = 0;
  for (const ParameterSetting& s : settings) n += s.free ? 1 : 0;
  return n;
}

void ParameterSettings::SetFrameFree(bool free) {
  for (const Parameter p :
       {Parameter::kFrameX, Parameter::kFrameY, Parameter::kFrameRotation}) {
    (*this)[p].free = free;
  }
}

absl::Status ParameterSettings::Validate() const {
  if (FreeCount() == 0) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(
            "parameters: no parameter is free; free at least one"),
        util::kReasonInvalidValue, "parameters");
  }
  for (const Parameter p : kAllParameters) {
    const ParameterSetting& s = (*this)[p];
    if (!s.free || !s.has_prior) continue;
    const std::string field = ParameterName(p);
    if (!std::isfinite(s.prior_value)) {
      return util::WithErrorInfo(
          absl::InvalidArgumentError(absl::StrCat(
              field, ".prior_value = ", s.prior_value, " must be finite")),
          util::kReasonNotFinite, field + ".prior_value");
    }
    if (!std::isfinite(s.prior_sigma) || s.prior_sigma <= 0.0) {
      return util::WithErrorInfo(absl::InvalidArgumentError(absl::StrCat(
                                     field, ".prior_sigma = ", s.prior_sigma,
                                     " must be finite and > 0")),
                                 util::kReasonInvalidValue,
                                 field + ".prior_sigma");
    }
  }
  return absl::OkStatus();
}

}  // namespace d2delta::calibration
