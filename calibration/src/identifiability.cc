#include "identifiability.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace d2delta::calibration::internal {

void ScaledSvd(const Eigen::MatrixXd& jacobian, Eigen::VectorXd* singular,
               Eigen::MatrixXd* v, Eigen::VectorXd* column_norms) {
  const Eigen::Index n = jacobian.cols();
  *column_norms = jacobian.colwise().norm().transpose();
  Eigen::VectorXd scale(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    scale(k) = (*column_norms)(k) > 0.0 ? 1.0 / (*column_norms)(k) : 1.0;
  }
  const Eigen::MatrixXd scaled = jacobian * scale.asDiagonal();
  *singular = Eigen::VectorXd::Zero(n);
  if (scaled.rows() == 0) {
    *v = Eigen::MatrixXd::Identity(n, n);
    return;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled, Eigen::ComputeFullV);
  const Eigen::VectorXd s = svd.singularValues();
  singular->head(s.size()) = s;
  *v = svd.matrixV();
}

Combination MakeCombination(const Eigen::MatrixXd& v, int column,
                            double singular_value, double largest,
                            const std::vector<Parameter>& parameters) {
  Combination c;
  c.singular_value = singular_value;
  c.relative = largest > 0.0 ? singular_value / largest : 0.0;
  std::vector<std::pair<Parameter, double>> terms;
  for (Eigen::Index k = 0; k < v.rows(); ++k) {
    const double coefficient = v(k, column);
    if (std::fabs(coefficient) >= 0.05) {
      terms.emplace_back(parameters[static_cast<size_t>(k)], coefficient);
    }
  }
  // Largest first as printed (3 decimals), ties in parameter order, so that
  // equal coefficients (0.707 l5_mm + 0.707 l6_mm) always read the same.
  const auto key = [](const std::pair<Parameter, double>& t) {
    return std::make_pair(-std::lround(1000.0 * std::fabs(t.second)),
                          Index(t.first));
  };
  std::sort(terms.begin(), terms.end(),
            [&key](const auto& a, const auto& b) { return key(a) < key(b); });
  if (!terms.empty() && terms.front().second < 0.0) {
    for (auto& t : terms) t.second = -t.second;
  }
  c.terms = std::move(terms);
  return c;
}

namespace {

// Rank and the directions below `threshold` (relative), smallest first.
int Classify(const Eigen::VectorXd& s, const Eigen::MatrixXd& v,
             double threshold, double weak_threshold,
             const std::vector<Parameter>& columns,
             std::vector<Combination>* below, std::vector<Combination>* weak) {
  const double largest = s.size() > 0 ? s(0) : 0.0;
  int rank = 0;
  for (Eigen::Index i = s.size() - 1; i >= 0; --i) {
    const double relative = largest > 0.0 ? s(i) / largest : 0.0;
    const int column = static_cast<int>(i);
    if (relative < threshold) {
      if (below != nullptr) {
        below->push_back(MakeCombination(v, column, s(i), largest, columns));
      }
    } else {
      ++rank;
      if (weak != nullptr && relative < weak_threshold) {
        weak->push_back(MakeCombination(v, column, s(i), largest, columns));
      }
    }
  }
  return rank;
}

}  // namespace

IdentifiabilityReport AnalyseIdentifiability(
    const Eigen::MatrixXd& jacobian, const std::vector<bool>& is_prior_row,
    const std::vector<Parameter>& columns, double rank_tolerance,
    double weak_condition_number) {
  IdentifiabilityReport out;
  out.columns = columns;
  Eigen::VectorXd s, norms;
  Eigen::MatrixXd v;
  ScaledSvd(jacobian, &s, &v, &norms);
  out.column_norms.assign(norms.data(), norms.data() + norms.size());
  out.singular_values.assign(s.data(), s.data() + s.size());
  const double smallest = s.size() > 0 ? s(s.size() - 1) : 0.0;
  out.condition_number = smallest > 0.0
                             ? s(0) / smallest
                             : std::numeric_limits<double>::infinity();
  out.rank = Classify(s, v, rank_tolerance, 1.0 / weak_condition_number,
                      columns, &out.not_identifiable, &out.weak);
  out.identifiable = out.rank == static_cast<int>(columns.size());

  int prior_rows = 0;
  for (const bool p : is_prior_row) prior_rows += p ? 1 : 0;
  out.has_priors = prior_rows > 0;
  if (out.has_priors) {
    Eigen::MatrixXd data(jacobian.rows() - prior_rows, jacobian.cols());
    Eigen::Index row = 0;
    for (Eigen::Index i = 0; i < jacobian.rows(); ++i) {
      if (!is_prior_row[static_cast<size_t>(i)])
        data.row(row++) = jacobian.row(i);
    }
    Eigen::VectorXd ds, dnorms;
    Eigen::MatrixXd dv;
    ScaledSvd(data, &ds, &dv, &dnorms);
    out.data_rank = Classify(ds, dv, rank_tolerance, 0.0, columns,
                             &out.data_not_identifiable, nullptr);
  } else {
    out.data_rank = out.rank;
  }
  return out;
}

}  // namespace d2delta::calibration::internal
