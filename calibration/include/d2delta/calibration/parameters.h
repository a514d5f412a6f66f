#ifndef D2DELTA_CALIBRATION_PARAMETERS_H_
#define D2DELTA_CALIBRATION_PARAMETERS_H_

/// @file
/// The calibration model's parameters: the link lengths, the joint zero
/// offsets and the pose of the measuring device's frame in the robot frame,
/// each fixed or free, with an optional prior.
///
/// L5 and L6 are not separately identifiable (only L5 - L6 enters the tool
/// position: docs/calibration.md). The default setting keeps L6 fixed at its
/// nominal value and fits L5, so the fitted L5 carries the observable
/// difference. Freeing both is allowed, and reported as not identifiable.

#include <array>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "d2delta/core/geometry.h"

namespace d2delta::calibration {

/// The parameters, in the order of the parameter vector.
enum class Parameter {
  kL1 = 0,         ///< l1_mm: left active arm.
  kL2,             ///< l2_mm: left distal link.
  kL3,             ///< l3_mm: right distal link.
  kL4,             ///< l4_mm: right active arm.
  kL5,             ///< l5_mm: base bar (carries L5 - L6).
  kL6,             ///< l6_mm: end-effector bar (fixed by default).
  kTheta1Offset,   ///< theta1_offset_rad: theta1 = theta1_joint + offset.
  kTheta4Offset,   ///< theta4_offset_rad.
  kFrameX,         ///< frame_x_mm: device frame origin in the robot frame.
  kFrameY,         ///< frame_y_mm.
  kFrameRotation,  ///< frame_rotation_rad: device x axis from robot x, CCW.
};
inline constexpr int kParameterCount = 11;

/// All parameters in vector order.
inline constexpr std::array<Parameter, kParameterCount> kAllParameters = {
    Parameter::kL1,           Parameter::kL2,           Parameter::kL3,
    Parameter::kL4,           Parameter::kL5,           Parameter::kL6,
    Parameter::kTheta1Offset, Parameter::kTheta4Offset, Parameter::kFrameX,
    Parameter::kFrameY,       Parameter::kFrameRotation};

inline int Index(Parameter p) { return static_cast<int>(p); }

/// The field name with its unit, as in config and reports ("l1_mm").
const char* ParameterName(Parameter p);
/// "mm" or "rad".
const char* ParameterUnit(Parameter p);
/// The parameter called `name`. @return false if there is none.
bool ParameterFromName(absl::string_view name, Parameter* p);

/// The pose of the measuring device's frame in the robot frame: a point m
/// measured in device coordinates is R(rotation) m + (x, y) in robot
/// coordinates. The default (identity) means "measured in the robot frame".
struct DeviceFrame {
  double x_mm = 0.0;
  double y_mm = 0.0;
  double rotation_rad = 0.0;
};

/// A full parameter vector (indexed by Index(Parameter)).
using ParameterVector = std::array<double, kParameterCount>;

/// The vector of a geometry and a device frame.
ParameterVector ToVector(const core::GeometrySpec& geometry,
                         const DeviceFrame& frame);
/// Writes the vector's lengths and offsets into `geometry` (limits and modes
/// are kept) and its frame into `frame`.
void FromVector(const ParameterVector& v, core::GeometrySpec* geometry,
                DeviceFrame* frame);

/// How one parameter is treated by the fit.
struct ParameterSetting {
  bool free = false;
  /// A prior acts as an extra residual (value - prior_value) / prior_sigma.
  /// Ignored (and said so in the report) when the parameter is fixed.
  bool has_prior = false;
  double prior_value = 0.0;  ///< In the parameter's unit.
  double prior_sigma = 0.0;  ///< > 0 when has_prior.
};

/// One setting per parameter (indexed by Index(Parameter)). The default
/// frees L1..L5 and both offsets (7 unknowns) and fixes L6 and the device
/// frame, without priors.
struct ParameterSettings {
  std::array<ParameterSetting, kParameterCount> settings;

  ParameterSettings();
  ParameterSetting& operator[](Parameter p) { return settings[Index(p)]; }
  const ParameterSetting& operator[](Parameter p) const {
    return settings[Index(p)];
  }
  int FreeCount() const;
  /// Frees or fixes the three device-frame parameters together.
  void SetFrameFree(bool free);

  /// At least one parameter free; every prior (of a free parameter) has a
  /// finite value and a finite sigma > 0.
  /// @return INVALID_ARGUMENT naming the parameter, field and rule.
  absl::Status Validate() const;
};

}  // namespace d2delta::calibration

#endif  // D2DELTA_CALIBRATION_PARAMETERS_H_
