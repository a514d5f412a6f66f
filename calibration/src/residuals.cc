#include "residuals.h"

#include <cmath>

namespace d2delta::calibration::internal {

// The residual repeats ModelForwardKinematics and DeviceToRobot (model_fk.h)
// operation for operation, so it equals SampleResidualFunctor's to rounding
// (tests/calibration/residuals_test.cc); the Jacobian is documented in
// residuals.h.
bool SampleCost::Evaluate(double const* const* parameters, double* residuals,
                          double** jacobians) const {
  const double* p = parameters[0];
  const double l1 = p[Index(Parameter::kL1)];
  const double l2 = p[Index(Parameter::kL2)];
  const double l3 = p[Index(Parameter::kL3)];
  const double l4 = p[Index(Parameter::kL4)];
  const double l5 = p[Index(Parameter::kL5)];
  const double l6 = p[Index(Parameter::kL6)];
  const double t1 =
      sample_.theta1_joint_rad + p[Index(Parameter::kTheta1Offset)];
  const double t4 =
      sample_.theta4_joint_rad + p[Index(Parameter::kTheta4Offset)];
  const double cos1 = std::cos(t1);
  const double sin1 = std::sin(t1);
  const double cos4 = std::cos(t4);
  const double sin4 = std::sin(t4);
  // F' and C' (model_fk.h).
  const double f_x = (-0.5 * l5 - l1 * cos1) + 0.5 * l6;
  const double f_y = l1 * sin1;
  const double c_x = (0.5 * l5 + l4 * cos4) - 0.5 * l6;
  const double c_y = -l4 * sin4;
  const double dx = c_x - f_x;
  const double dy = c_y - f_y;
  const double dist2 = dx * dx + dy * dy;
  if (!(dist2 > 0.0)) return false;
  const double dist = std::sqrt(dist2);
  const double a = ((l2 - l3) * (l2 + l3) + dist * dist) / (2.0 * dist);
  const double h2 = (l2 - a) * (l2 + a);
  if (!(h2 > 0.0)) return false;
  const double h = std::sqrt(h2);
  const double ex = dx / dist;  // unit vector F' -> C'
  const double ey = dy / dist;
  const double side = static_cast<double>(assembly_sign_);
  const double o_x = (f_x + a * ex) + side * (-h * ey);
  const double o_y = (f_y + a * ey) + side * (h * ex);
  // R m + t.
  const double rot = p[Index(Parameter::kFrameRotation)];
  const double cos_r = std::cos(rot);
  const double sin_r = std::sin(rot);
  const double mx = sample_.measured_x_mm;
  const double my = sample_.measured_y_mm;
  const double m_x = cos_r * mx - sin_r * my + p[Index(Parameter::kFrameX)];
  const double m_y = sin_r * mx + cos_r * my + p[Index(Parameter::kFrameY)];
  const double inv_sigma = 1.0 / sample_.sigma_mm;
  residuals[0] = (o_x - m_x) * inv_sigma;
  residuals[1] = (o_y - m_y) * inv_sigma;
  if (jacobians == nullptr || jacobians[0] == nullptr) return true;

  // u = o - F' = a e + side h e_perp and v = o - C' = u - (C' - F'), with
  // e_perp = (-ey, ex); u x v = side h dist.
  const double u_x = a * ex - side * h * ey;
  const double u_y = a * ey + side * h * ex;
  const double v_x = (a - dist) * ex - side * h * ey;
  const double v_y = (a - dist) * ey + side * h * ex;
  const double scale = inv_sigma / (side * h * dist);
  // do = [v_y, -u_y; -v_x, u_x] [r1; r2] / (u x v) for the right-hand side
  // (r1, r2) = (u . dF' + L2 dL2, v . dC' + L3 dL3) of one parameter.
  const double a1_x = v_y * scale;  // do per unit r1
  const double a1_y = -v_x * scale;
  const double a2_x = -u_y * scale;  // do per unit r2
  const double a2_y = u_x * scale;
  // The right-hand sides (r1, r2) of each parameter:
  //   L1: (u . (-cos t1, sin t1), 0)        L2: (L2, 0)
  //   L3: (0, L3)                           L4: (0, v . (cos t4, -sin t4))
  //   L5: (-u_x / 2, v_x / 2)               L6: -(those of L5)
  //   theta1 offset: (u . L1 (sin t1, cos t1), 0)
  //   theta4 offset: (0, -v . L4 (sin t4, cos t4))
  const double r1_l1 = u_y * sin1 - u_x * cos1;
  const double r2_l4 = v_x * cos4 - v_y * sin4;
  const double r1_l5 = -0.5 * u_x;
  const double r2_l5 = 0.5 * v_x;
  const double r1_o1 = l1 * (u_x * sin1 + u_y * cos1);
  const double r2_o4 = -l4 * (v_x * sin4 + v_y * cos4);
  const double l5_x = a1_x * r1_l5 + a2_x * r2_l5;
  const double l5_y = a1_y * r1_l5 + a2_y * r2_l5;

  double* jx = jacobians[0];  // row-major, 2 x kParameterCount
  double* jy = jacobians[0] + kParameterCount;
  jx[Index(Parameter::kL1)] = a1_x * r1_l1;
  jy[Index(Parameter::kL1)] = a1_y * r1_l1;
  jx[Index(Parameter::kL2)] = a1_x * l2;
  jy[Index(Parameter::kL2)] = a1_y * l2;
  jx[Index(Parameter::kL3)] = a2_x * l3;
  jy[Index(Parameter::kL3)] = a2_y * l3;
  jx[Index(Parameter::kL4)] = a2_x * r2_l4;
  jy[Index(Parameter::kL4)] = a2_y * r2_l4;
  jx[Index(Parameter::kL5)] = l5_x;
  jy[Index(Parameter::kL5)] = l5_y;
  jx[Index(Parameter::kL6)] = -l5_x;
  jy[Index(Parameter::kL6)] = -l5_y;
  jx[Index(Parameter::kTheta1Offset)] = a1_x * r1_o1;
  jy[Index(Parameter::kTheta1Offset)] = a1_y * r1_o1;
  jx[Index(Parameter::kTheta4Offset)] = a2_x * r2_o4;
  jy[Index(Parameter::kTheta4Offset)] = a2_y * r2_o4;
  // -(R m + t): d(R m)/d rot = (-(sin m_x + cos m_y), cos m_x - sin m_y).
  jx[Index(Parameter::kFrameX)] = -inv_sigma;
  jy[Index(Parameter::kFrameX)] = 0.0;
  jx[Index(Parameter::kFrameY)] = 0.0;
  jy[Index(Parameter::kFrameY)] = -inv_sigma;
  jx[Index(Parameter::kFrameRotation)] = (sin_r * mx + cos_r * my) * inv_sigma;
  jy[Index(Parameter::kFrameRotation)] = (sin_r * my - cos_r * mx) * inv_sigma;
  return true;
}

}  // namespace d2delta::calibration::internal
