// The report as readable text (docs/calibration.md, "Reading the report").

#include <cmath>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "d2delta/calibration/report.h"

namespace d2delta::calibration {
namespace {

std::string SampleLabel(const CalibrationReport& r, int index) {
  if (index < 0) return "-";
  for (const SampleResidual& s : r.residuals) {
    if (s.index == index && s.line > 0) {
      return absl::StrCat(index, " (line ", s.line, ")");
    }
  }
  return absl::StrCat(index);
}

void SummaryLine(std::string* out, const char* label, const ResidualSummary& s,
                 const CalibrationReport& r) {
  absl::StrAppendFormat(out,
                        "  %-20s %10.4f %10.4f  %-16s %10.3f  (%d samples)\n",
                        label, s.rms_mm, s.max_mm, SampleLabel(r, s.max_sample),
                        s.normalised_rms, s.count);
}

std::string Short(Parameter p) {
  switch (p) {
    case Parameter::kTheta1Offset:
      return "off1";
    case Parameter::kTheta4Offset:
      return "off4";
    case Parameter::kFrameX:
      return "fr_x";
    case Parameter::kFrameY:
      return "fr_y";
    case Parameter::kFrameRotation:
      return "fr_rot";
    default:
      return std::string(ParameterName(p)).substr(0, 2);
  }
}

void Combinations(std::string* out, const char* label,
                  const std::vector<Combination>& list, const char* meaning) {
  for (const Combination& c : list) {
    absl::StrAppendFormat(
        out, "  %s %s\n      (singular value %.3g, %.3g of the largest)%s\n",
        label, ToString(c), c.singular_value, c.relative, meaning);
  }
}

std::string VerdictText(const CalibrationReport& r) {
  switch (r.verdict) {
    case Verdict::kOk:
      return "OK: the solver converged and every free parameter is "
             "identifiable";
    case Verdict::kLowRedundancy:
      return absl::StrCat(
          "LOW REDUNDANCY: the solver converged and every free parameter is "
          "identifiable, but with ",
          r.degrees_of_freedom, " residual degree",
          r.degrees_of_freedom == 1 ? "" : "s", " of freedom (fewer than ",
          kMinDegreesOfFreedomForOk,
          ") the residuals cannot reveal a bad measurement or a wrong model; "
          "measure more poses before using these values");
    case Verdict::kNotConverged:
      return "NOT CONVERGED: the solver stopped before reaching a minimum; do "
             "not use these values";
    case Verdict::kNotIdentifiable:
      return "NOT IDENTIFIABLE: some combination of the free parameters "
             "cannot be determined from these samples; do not use these "
             "values (fix parameters, add priors or measure other poses)";
    case Verdict::kInvalidGeometry:
      return "INVALID GEOMETRY: the fitted geometry fails the core's "
             "validation";
  }
  return "";
}

}  // namespace

const char* ToString(Verdict v) {
  switch (v) {
    case Verdict::kOk:
      return "ok";
    case Verdict::kLowRedundancy:
      return "low_redundancy";
    case Verdict::kNotConverged:
      return "not_converged";
    case Verdict::kNotIdentifiable:
      return "not_identifiable";
    case Verdict::kInvalidGeometry:
      return "invalid_geometry";
  }
  return "ok";
}

std::string ToString(const Combination& c) {
  std::string out;
  for (size_t i = 0; i < c.terms.size(); ++i) {
    const double v = c.terms[i].second;
    if (i == 0) {
      absl::StrAppendFormat(&out, "%.3f %s", v,
                            ParameterName(c.terms[i].first));
    } else {
      absl::StrAppendFormat(&out, " %s %.3f %s", v < 0 ? "-" : "+",
                            std::fabs(v), ParameterName(c.terms[i].first));
    }
  }
  return out.empty() ? "(empty)" : out;
}

std::string ReportToText(const CalibrationReport& r) {
  std::string out =
      "d2delta calibration report\n==========================\n\n";
  absl::StrAppend(&out, "Verdict: ", VerdictText(r), "\n\n");

  // Model.
  std::vector<std::string> free_names, fixed;
  std::vector<std::string> priors;
  for (const ParameterEstimate& e : r.parameters) {
    if (e.free) {
      free_names.push_back(ParameterName(e.parameter));
      if (e.has_prior) {
        priors.push_back(absl::StrFormat("%s ~ %.6g +- %.3g",
                                         ParameterName(e.parameter),
                                         e.prior_value, e.prior_sigma));
      }
    } else {
      fixed.push_back(
          absl::StrFormat("%s = %.6g", ParameterName(e.parameter), e.value));
    }
  }
  absl::StrAppend(&out, "Model\n");
  absl::StrAppendFormat(&out, "  %-20s %d: %s\n", "free parameters",
                        static_cast<int>(free_names.size()),
                        absl::StrJoin(free_names, " "));
  absl::StrAppendFormat(&out, "  %-20s %s\n", "fixed parameters",
                        fixed.empty() ? "none" : absl::StrJoin(fixed, ", "));
  absl::StrAppendFormat(&out, "  %-20s %s\n", "priors",
                        priors.empty() ? "none" : absl::StrJoin(priors, ", "));
  absl::StrAppendFormat(
      &out, "  %-20s %d (%d residuals), default sigma_mm %.4g\n", "samples",
      r.sample_count, r.residual_count, r.default_sigma_mm);
  if (r.loss == LossKind::kNone) {
    absl::StrAppendFormat(&out, "  %-20s none (plain least squares)\n", "loss");
  } else {
    absl::StrAppendFormat(&out, "  %-20s %s, scale %.3g (in sigmas)\n", "loss",
                          ToString(r.loss), r.loss_scale);
  }
  const bool drop_outliers = r.loss != LossKind::kNone && !r.outliers.empty();
  absl::StrAppendFormat(
      &out, "  %-20s %d = %d residuals%s + %d priors - %d unknowns\n\n",
      "degrees of freedom", r.degrees_of_freedom,
      r.residual_count -
          (drop_outliers ? 2 * static_cast<int>(r.outliers.size()) : 0),
      drop_outliers ? " (outliers left out)" : "", r.prior_count, r.free_count);

  // Solver.
  const SolverReport& s = r.solver;
  absl::StrAppend(
      &out, "Solver (Ceres, Levenberg-Marquardt, automatic derivatives)\n");
  absl::StrAppendFormat(
      &out, "  %-20s %s (%s): %s\n", "outcome",
      s.converged ? "converged" : (s.usable ? "did not converge" : "failed"),
      s.termination, s.message);
  absl::StrAppendFormat(&out, "  %-20s %d (%d successful) in %d stage%s\n",
                        "iterations", s.iterations, s.successful_iterations,
                        s.stages, s.stages == 1 ? "" : "s (robust start)");
  absl::StrAppendFormat(&out, "  %-20s %.3f ms\n", "time", 1e3 * s.time_s);
  absl::StrAppendFormat(&out, "  %-20s initial %.6g, final %.6g\n\n", "cost",
                        s.initial_cost, s.final_cost);

  // Parameters.
  absl::StrAppendFormat(&out, "%-22s %14s %14s %12s %15s\n", "Parameters",
                        "start", "fitted", "std dev", "fitted - start");
  for (const ParameterEstimate& e : r.parameters) {
    if (!e.free) {
      absl::StrAppendFormat(&out, "  %-20s %14.6f %14s\n",
                            ParameterName(e.parameter), e.start, "fixed");
      continue;
    }
    const std::string sd = std::isnan(e.std_dev)
                               ? std::string("n/a")
                               : absl::StrFormat("%.3g", e.std_dev);
    absl::StrAppendFormat(&out, "  %-20s %14.6f %14.6f %12s %+15.6f\n",
                          ParameterName(e.parameter), e.start, e.value, sd,
                          e.value - e.start);
  }
  const ParameterEstimate& l5 = r.estimate(Parameter::kL5);
  const ParameterEstimate& l6 = r.estimate(Parameter::kL6);
  std::string diff_sd = "n/a";
  if (l5.free != l6.free) {
    const double sd = l5.free ? l5.std_dev : l6.std_dev;
    if (!std::isnan(sd)) diff_sd = absl::StrFormat("%.3g", sd);
  } else if (!l5.free) {
    diff_sd = "fixed";
  }
  absl::StrAppendFormat(
      &out, "  %-20s %14.6f %14.6f %12s %+15.6f  (derived)\n\n",
      "l5_minus_l6_mm", l5.start - l6.start, l5.value - l6.value, diff_sd,
      (l5.value - l6.value) - (l5.start - l6.start));

  // Correlation.
  if (r.covariance_available && !r.correlation.empty()) {
    absl::StrAppend(&out, "Correlation of the free parameters\n  ");
    absl::StrAppendFormat(&out, "%-20s", "");
    for (const Parameter p : r.free_parameters) {
      absl::StrAppendFormat(&out, " %7s", Short(p));
    }
    absl::StrAppend(&out, "\n");
    for (size_t a = 0; a < r.correlation.size(); ++a) {
      absl::StrAppendFormat(&out, "  %-20s",
                            ParameterName(r.free_parameters[a]));
      for (size_t b = 0; b < r.correlation[a].size(); ++b) {
        if (b > a) break;
        absl::StrAppendFormat(&out, " %7.3f", r.correlation[a][b]);
      }
      absl::StrAppend(&out, "\n");
    }
    absl::StrAppend(&out, "\n");
  } else {
    absl::StrAppend(&out, "Covariance: ", r.covariance_note, "\n\n");
  }

  // Identifiability.
  const IdentifiabilityReport& id = r.identifiability;
  absl::StrAppend(&out,
                  "Identifiability (weighted Jacobian at the solution, "
                  "columns scaled to unit norm)\n");
  std::vector<std::string> sv;
  for (const double v : id.singular_values)
    sv.push_back(absl::StrFormat("%.3g", v));
  absl::StrAppendFormat(&out, "  %-20s %s\n", "singular values",
                        absl::StrJoin(sv, " "));
  absl::StrAppendFormat(
      &out, "  %-20s %s (weak above %.3g, not identifiable above %.3g)\n",
      "condition number",
      std::isinf(id.condition_number)
          ? std::string("infinite")
          : absl::StrFormat("%.4g", id.condition_number),
      r.weak_condition_number, 1.0 / r.rank_tolerance);
  absl::StrAppendFormat(&out, "  %-20s %d of %d\n", "rank", id.rank,
                        static_cast<int>(id.columns.size()));
  if (id.identifiable && id.weak.empty()) {
    absl::StrAppend(&out, "  every free parameter is identifiable\n");
  }
  Combinations(&out, "NOT IDENTIFIABLE:", id.not_identifiable,
               "\n      moving the parameters along this combination leaves "
               "every predicted\n      tool position unchanged: the data "
               "cannot determine it");
  Combinations(&out, "weakly identifiable:", id.weak,
               "\n      determined, but far less well than the rest (see its "
               "standard deviations)");
  Combinations(&out, "only the prior determines:", id.data_not_identifiable,
               "");
  absl::StrAppend(&out, "\n");

  // Residuals.
  absl::StrAppend(&out, "Residuals (model - measured, robot frame)\n");
  absl::StrAppendFormat(&out, "  %-20s %10s %10s  %-16s %10s\n", "", "RMS mm",
                        "max mm", "max at sample", "norm. RMS");
  SummaryLine(&out, "before (nominal)", r.before, r);
  SummaryLine(&out, "after (all samples)", r.after, r);
  if (!r.outliers.empty()) {
    SummaryLine(&out, "after (inliers)", r.after_inliers, r);
  }
  if (r.degrees_of_freedom > 0) {
    absl::StrAppendFormat(
        &out,
        "  %-20s %.4g over %d degrees of freedom: reduced %.3f (99%% range "
        "if sigma_mm is right: [%.3f, %.3f])\n",
        "chi-square", r.chi_square, r.degrees_of_freedom, r.reduced_chi_square,
        r.reduced_chi_square_low, r.reduced_chi_square_high);
  } else {
    absl::StrAppendFormat(&out, "  %-20s %.4g with no degree of freedom left\n",
                          "chi-square", r.chi_square);
  }
  absl::StrAppendFormat(&out, "\nOutliers (normalised residual > %.3g)\n",
                        r.outlier_threshold);
  if (r.outliers.empty()) {
    absl::StrAppend(&out, "  none\n");
  } else {
    absl::StrAppendFormat(&out, "  %d sample%s:\n",
                          static_cast<int>(r.outliers.size()),
                          r.outliers.size() == 1 ? "" : "s");
    for (const SampleResidual& sr : r.residuals) {
      if (!sr.outlier) continue;
      absl::StrAppendFormat(&out,
                            "    sample %-16s residual (%+.4f, %+.4f) mm = "
                            "%.1f sigma\n",
                            SampleLabel(r, sr.index), sr.dx_mm, sr.dy_mm,
                            sr.normalised);
    }
  }

  // Holdout.
  absl::StrAppend(&out, "\nHoldout validation");
  if (r.holdout.performed) {
    absl::StrAppendFormat(
        &out,
        " (%d-fold: each fold fitted without its samples, then predicting "
        "them)\n  %-20s %10.4f %10.4f  %-16s %10.3f  (%d predictions)\n",
        r.holdout.folds, "held-out", r.holdout.summary.rms_mm,
        r.holdout.summary.max_mm, SampleLabel(r, r.holdout.summary.max_sample),
        r.holdout.summary.normalised_rms, r.holdout.summary.count);
    absl::StrAppendFormat(&out,
                          "  (fit residual RMS %.4f mm; a held-out RMS much "
                          "larger than it means over-fitting or a model "
                          "error)\n",
                          r.after.rms_mm);
    if (!r.holdout.note.empty()) {
      absl::StrAppend(&out, "  ", r.holdout.note, "\n");
    }
  } else {
    absl::StrAppend(&out, ": ", r.holdout.note, "\n");
  }

  if (!r.notes.empty()) {
    absl::StrAppend(&out, "\nNotes\n");
    for (const std::string& n : r.notes) absl::StrAppend(&out, "  - ", n, "\n");
  }

  // The result to apply.
  const core::GeometrySpec& g = r.calibrated;
  absl::StrAppend(&out, "\nCalibrated geometry",
                  r.calibrated_valid ? "" : " (INVALID: ",
                  r.calibrated_valid ? "" : r.calibrated_error,
                  r.calibrated_valid ? "" : ")", "\n");
  absl::StrAppendFormat(&out,
                        "  l1_mm=%.6f l2_mm=%.6f l3_mm=%.6f l4_mm=%.6f "
                        "l5_mm=%.6f l6_mm=%.6f\n  theta1_offset_rad=%.9f "
                        "theta4_offset_rad=%.9f\n  device frame x_mm=%.6f "
                        "y_mm=%.6f rotation_rad=%.9f\n",
                        g.l1_mm, g.l2_mm, g.l3_mm, g.l4_mm, g.l5_mm, g.l6_mm,
                        g.theta1_offset_rad, g.theta4_offset_rad, r.frame.x_mm,
                        r.frame.y_mm, r.frame.rotation_rad);
  return out;
}

}  // namespace d2delta::calibration
