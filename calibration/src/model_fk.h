#ifndef D2DELTA_CALIBRATION_SRC_MODEL_FK_H_
#define D2DELTA_CALIBRATION_SRC_MODEL_FK_H_

// Internal: the forward kinematics of the calibration model, templated on the
// scalar so that Ceres can differentiate it automatically (T = double or
// ceres::Jet: the reference the fit's analytic Jacobian, residuals.cc, is
// tested against). It is core's ForwardKinematics written out with the same
// operations in the same order (core/src/arm_math.h, circle_math.h), so the
// two agree to rounding (tests/calibration/model_fk_test.cc: 1e-9 mm).

#include <cmath>

#include "d2delta/calibration/parameters.h"

namespace d2delta::calibration::internal {

/// Tool point o of the model with parameters `p` (a full ParameterVector
/// layout) at joint angles (theta1_joint, theta4_joint) in the assembly mode
/// whose cross-product sign is `assembly_sign` (-1 down, +1 up).
/// @return false when the distal circles do not meet (no assembly); then *x
///   and *y are left untouched.
template <typename T>
bool ModelForwardKinematics(const T* p, double theta1_joint_rad,
                            double theta4_joint_rad, int assembly_sign, T* x,
                            T* y) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T& l1 = p[Index(Parameter::kL1)];
  const T& l2 = p[Index(Parameter::kL2)];
  const T& l3 = p[Index(Parameter::kL3)];
  const T& l4 = p[Index(Parameter::kL4)];
  const T& l5 = p[Index(Parameter::kL5)];
  const T& l6 = p[Index(Parameter::kL6)];
  const T t1 = theta1_joint_rad + p[Index(Parameter::kTheta1Offset)];
  const T t4 = theta4_joint_rad + p[Index(Parameter::kTheta4Offset)];
  // F = A + L1 (-cos t1, sin t1), C = B + L4 (cos t4, -sin t4);
  // F' = F + (L6/2, 0), C' = C - (L6/2, 0).
  const T f_x = (-0.5 * l5 - l1 * cos(t1)) + 0.5 * l6;
  const T f_y = l1 * sin(t1);
  const T c_x = (0.5 * l5 + l4 * cos(t4)) - 0.5 * l6;
  const T c_y = -l4 * sin(t4);
  // Chord form of circle(F', L2) meets circle(C', L3).
  const T dx = c_x - f_x;
  const T dy = c_y - f_y;
  const T dist2 = dx * dx + dy * dy;
  if (!(dist2 > 0.0)) return false;
  const T dist = sqrt(dist2);
  const T a = ((l2 - l3) * (l2 + l3) + dist * dist) / (2.0 * dist);
  const T h2 = (l2 - a) * (l2 + a);
  if (!(h2 > 0.0)) return false;  // tangent or apart: no usable derivative
  const T h = sqrt(h2);
  const T ux = dx / dist;
  const T uy = dy / dist;
  const T mid_x = f_x + a * ux;
  const T mid_y = f_y + a * uy;
  const double side = static_cast<double>(assembly_sign);
  *x = mid_x + side * (-h * uy);
  *y = mid_y + side * (h * ux);
  return true;
}

/// A point measured in device coordinates, in robot coordinates:
/// R(rotation) m + (x, y), with the frame part of `p`.
template <typename T>
void DeviceToRobot(const T* p, double mx_mm, double my_mm, T* x, T* y) {
  using std::cos;
  using std::sin;
  const T& rot = p[Index(Parameter::kFrameRotation)];
  const T c = cos(rot);
  const T s = sin(rot);
  *x = c * mx_mm - s * my_mm + p[Index(Parameter::kFrameX)];
  *y = s * mx_mm + c * my_mm + p[Index(Parameter::kFrameY)];
}

}  // namespace d2delta::calibration::internal

#endif  // D2DELTA_CALIBRATION_SRC_MODEL_FK_H_
