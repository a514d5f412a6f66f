#ifndef D2DELTA_CALIBRATION_SRC_IDENTIFIABILITY_H_
#define D2DELTA_CALIBRATION_SRC_IDENTIFIABILITY_H_

// Internal: identifiability from the singular values of a weighted Jacobian.

#include <Eigen/Core>
#include <vector>

#include "d2delta/calibration/parameters.h"
#include "d2delta/calibration/report.h"

namespace d2delta::calibration::internal {

/// Singular values (descending, padded with zeros up to the number of
/// columns) and right singular vectors (as columns of `v`) of `jacobian`
/// with each column scaled to unit norm (a zero column is left as is).
/// `column_norms` receives the norms.
void ScaledSvd(const Eigen::MatrixXd& jacobian, Eigen::VectorXd* singular,
               Eigen::MatrixXd* v, Eigen::VectorXd* column_norms);

/// The combination of right singular vector `column` of `v`.
Combination MakeCombination(const Eigen::MatrixXd& v, int column,
                            double singular_value, double largest,
                            const std::vector<Parameter>& parameters);

/// Analyses `jacobian` (rows: weighted residuals; columns: `columns`);
/// `is_prior_row[i]` marks the prior rows, which the data-only analysis
/// leaves out.
IdentifiabilityReport AnalyseIdentifiability(
    const Eigen::MatrixXd& jacobian, const std::vector<bool>& is_prior_row,
    const std::vector<Parameter>& columns, double rank_tolerance,
    double weak_condition_number);

}  // namespace d2delta::calibration::internal

#endif  // D2DELTA_CALIBRATION_SRC_IDENTIFIABILITY_H_
