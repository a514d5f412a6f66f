#ifndef D2DELTA_CALIBRATION_SRC_RESIDUALS_H_
#define D2DELTA_CALIBRATION_SRC_RESIDUALS_H_

// Internal: the Ceres cost functions of the fit. Each sample contributes the
// 2-vector (FK(theta_joint + offsets) - (R m + t)) / sigma; each prior the
// scalar (p_k - prior_value) / prior_sigma. One parameter block holds the
// whole ParameterVector; fixed parameters are held by a SubsetManifold.
//
// The fit uses SampleCost, whose Jacobian is written out (implicit
// differentiation of the two distal-link constraints, residuals.cc);
// SampleResidualFunctor is the same residual for automatic differentiation,
// kept as the reference the analytic Jacobian is tested against
// (tests/calibration/residuals_test.cc).

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>
#include <ceres/sized_cost_function.h>

#include "d2delta/calibration/parameters.h"
#include "model_fk.h"

namespace d2delta::calibration::internal {

/// A sample ready for the fit: sigma resolved, index and line kept.
struct PreparedSample {
  double theta1_joint_rad = 0.0;
  double theta4_joint_rad = 0.0;
  double measured_x_mm = 0.0;  ///< Device frame.
  double measured_y_mm = 0.0;
  double sigma_mm = 0.0;  ///< > 0.
  int index = 0;
  int line = 0;
};

/// Model minus measured, normalised by sigma (templated: the autodiff
/// reference of SampleCost).
struct SampleResidualFunctor {
  PreparedSample sample;
  int assembly_sign = -1;

  template <typename T>
  bool operator()(const T* p, T* residual) const {
    T fk_x, fk_y, m_x, m_y;
    if (!ModelForwardKinematics(p, sample.theta1_joint_rad,
                                sample.theta4_joint_rad, assembly_sign, &fk_x,
                                &fk_y)) {
      return false;
    }
    DeviceToRobot(p, sample.measured_x_mm, sample.measured_y_mm, &m_x, &m_y);
    const double inv_sigma = 1.0 / sample.sigma_mm;
    residual[0] = (fk_x - m_x) * inv_sigma;
    residual[1] = (fk_y - m_y) * inv_sigma;
    return true;
  }
};

/// The residual of SampleResidualFunctor (the same operations, so the same
/// values as the functor in doubles) with its Jacobian with respect to all 11
/// parameters written out. The tool point o satisfies |o - F'| = L2 and
/// |o - C'| = L3; with u = o - F', v = o - C' their differentials give
/// [u^T; v^T] do = [u . dF' + L2 dL2; v . dC' + L3 dL3], whose determinant
/// u x v = assembly_sign * h * |C' - F'| vanishes only at tangency, where
/// the FK already refuses. The frame enters linearly (and through R).
class SampleCost final : public ceres::SizedCostFunction<2, kParameterCount> {
 public:
  SampleCost(const PreparedSample& sample, int assembly_sign)
      : sample_(sample), assembly_sign_(assembly_sign) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  PreparedSample sample_;
  int assembly_sign_;
};

/// (p[index] - value) / sigma.
struct PriorResidualFunctor {
  int index = 0;
  double value = 0.0;
  double sigma = 1.0;

  template <typename T>
  bool operator()(const T* p, T* residual) const {
    residual[0] = (p[index] - value) / sigma;
    return true;
  }
};

/// The sample cost of the fit (analytic Jacobian).
inline ceres::CostFunction* NewSampleCost(const PreparedSample& s,
                                          int assembly_sign) {
  return new SampleCost(s, assembly_sign);
}

/// The same residual with automatic derivatives (the tests' reference).
inline ceres::CostFunction* NewAutoDiffSampleCost(const PreparedSample& s,
                                                  int assembly_sign) {
  return new ceres::AutoDiffCostFunction<SampleResidualFunctor, 2,
                                         kParameterCount>(
      new SampleResidualFunctor{s, assembly_sign});
}

inline ceres::CostFunction* NewPriorCost(int index, double value,
                                         double sigma) {
  return new ceres::AutoDiffCostFunction<PriorResidualFunctor, 1,
                                         kParameterCount>(
      new PriorResidualFunctor{index, value, sigma});
}

}  // namespace d2delta::calibration::internal

#endif  // D2DELTA_CALIBRATION_SRC_RESIDUALS_H_
