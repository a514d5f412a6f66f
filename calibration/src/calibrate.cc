#include "d2delta/calibration/calibrate.h"

#include <ceres/covariance.h>
#include <ceres/loss_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/util/error_info.h"
#include "identifiability.h"
#include "model_fk.h"
#include "residuals.h"

namespace d2delta::calibration {
namespace {

using internal::PreparedSample;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A robust fit starts with a wider scale when the start residuals are far
// beyond the configured scale (a few mm of nominal error versus 0.05 mm of
// noise): first this many times the median start residual, then the
// configured scale from that solution.
constexpr double kStageScaleFactor = 2.0;

ceres::LossFunction* NewLoss(LossKind kind, double scale) {
  switch (kind) {
    case LossKind::kNone:
      return nullptr;
    case LossKind::kHuber:
      return new ceres::HuberLoss(scale);
    case LossKind::kCauchy:
      return new ceres::CauchyLoss(scale);
  }
  return nullptr;
}

// Model minus measured in robot coordinates (mm). False if FK fails.
bool ResidualMm(const ParameterVector& p, const PreparedSample& s, int sign,
                double* dx, double* dy) {
  double fx = 0.0, fy = 0.0, mx = 0.0, my = 0.0;
  if (!internal::ModelForwardKinematics(p.data(), s.theta1_joint_rad,
                                        s.theta4_joint_rad, sign, &fx, &fy)) {
    return false;
  }
  internal::DeviceToRobot(p.data(), s.measured_x_mm, s.measured_y_mm, &mx, &my);
  *dx = fx - mx;
  *dy = fy - my;
  return true;
}

// Accumulates a ResidualSummary.
class SummaryBuilder {
 public:
  void Add(int index, double dx, double dy, double sigma) {
    const double len2 = dx * dx + dy * dy;
    sum_len2_ += len2;
    sum_norm2_ += len2 / (sigma * sigma);
    ++out_.count;
    if (std::sqrt(len2) > out_.max_mm || out_.max_sample < 0) {
      out_.max_mm = std::sqrt(len2);
      out_.max_sample = index;
    }
  }
  ResidualSummary Build() const {
    ResidualSummary out = out_;
    if (out.count > 0) {
      out.rms_mm = std::sqrt(sum_len2_ / out.count);
      out.normalised_rms = std::sqrt(sum_norm2_ / (2.0 * out.count));
    }
    return out;
  }

 private:
  ResidualSummary out_;
  double sum_len2_ = 0.0;
  double sum_norm2_ = 0.0;
};

// Forwards solver iterations and stage changes to the caller's callback and
// remembers a cancellation.
class ProgressTracker final : public ceres::IterationCallback {
 public:
  explicit ProgressTracker(const ProgressCallback& callback)
      : callback_(callback) {}

  // Starts a stage; `solves_done` of the planned solves are finished.
  bool Enter(CalibrationStage stage, int fold, int solves_done) {
    p_.stage = stage;
    p_.fold = fold;
    p_.iteration = 0;
    p_.cost = 0.0;
    p_.fraction_done = solves_planned_ > 0
                           ? static_cast<double>(solves_done) / solves_planned_
                           : 0.0;
    // A solve reports its start itself (the solver's iteration 0).
    return stage == CalibrationStage::kUncertainty ? Report() : !cancelled_;
  }
  void set_folds(int folds) {
    p_.folds = folds;
    solves_planned_ = 1 + folds;
  }
  bool Finish() {
    p_.fraction_done = 1.0;
    p_.iteration = 0;
    p_.cost = 0.0;
    return Report();
  }
  bool cancelled() const { return cancelled_; }
  const CalibrationProgress& last() const { return p_; }

  ceres::CallbackReturnType operator()(
      const ceres::IterationSummary& summary) override {
    p_.iteration = summary.iteration;
    p_.cost = summary.cost;
    return Report() ? ceres::SOLVER_CONTINUE : ceres::SOLVER_ABORT;
  }

 private:
  bool Report() {
    if (!cancelled_ && callback_ && !callback_(p_)) cancelled_ = true;
    return !cancelled_;
  }

  const ProgressCallback& callback_;
  CalibrationProgress p_;
  int solves_planned_ = 1;
  bool cancelled_ = false;
};

// One least-squares problem over a subset of the samples.
class FitProblem {
 public:
  FitProblem(const std::vector<PreparedSample>& samples,
             const std::vector<int>& use, const CalibrationOptions& options,
             int assembly_sign)
      : options_(options),
        sign_(assembly_sign),
        x_(ToVector(options.nominal, options.nominal_frame)) {
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
    problem_ = std::make_unique<ceres::Problem>(po);
    if (options.loss != LossKind::kNone) {
      loss_ = new ceres::LossFunctionWrapper(
          NewLoss(options.loss, options.loss_scale), ceres::TAKE_OWNERSHIP);
    }
    for (const int i : use) {
      problem_->AddResidualBlock(
          internal::NewSampleCost(samples[static_cast<size_t>(i)], sign_),
          loss_, x_.data());
    }
    std::vector<int> constant;
    for (const Parameter p : kAllParameters) {
      const ParameterSetting& s = options.parameters[p];
      if (!s.free) {
        constant.push_back(Index(p));
      } else if (s.has_prior) {
        problem_->AddResidualBlock(
            internal::NewPriorCost(Index(p), s.prior_value, s.prior_sigma),
            nullptr, x_.data());
        ++prior_count_;
      }
    }
    if (!constant.empty()) {
      problem_->SetManifold(
          x_.data(), new ceres::SubsetManifold(kParameterCount, constant));
    }
    for (const int i : use) used_.push_back(samples[static_cast<size_t>(i)]);
  }

  // Solves, with a first stage at a wider scale for a robust loss whose
  // configured scale is far below the start residuals.
  void Solve(SolverReport* report, ProgressTracker* tracker) {
    ceres::Solver::Options so;
    so.callbacks.push_back(tracker);
    // At most 11 columns: the normal equations (Ceres scales the columns and
    // damps them) are accurate enough and faster than DENSE_QR of the
    // 2n x 11 Jacobian; identifiability and covariance use their own SVD.
    so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    so.max_num_iterations = options_.max_iterations;
    // CalibrationOptions::solver_tolerance (default 1e-12: far below the
    // parameters' standard deviations, about 1e-4 relative, so the solution
    // is the minimum).
    so.function_tolerance = options_.solver_tolerance;
    so.gradient_tolerance = options_.solver_tolerance;
    so.parameter_tolerance = options_.solver_tolerance;
    so.logging_type = ceres::SILENT;
    so.num_threads = 1;

    double start_cost = 0.0;
    problem_->Evaluate(ceres::Problem::EvaluateOptions(), &start_cost, nullptr,
                       nullptr, nullptr);
    report->initial_cost = start_cost;
    report->stages = 1;
    report->iterations = 0;
    report->successful_iterations = 0;
    report->time_s = 0.0;
    if (loss_ != nullptr) {
      const double median = MedianNormalisedResidual();
      if (median > kStageScaleFactor * options_.loss_scale) {
        loss_->Reset(NewLoss(options_.loss, kStageScaleFactor * median),
                     ceres::TAKE_OWNERSHIP);
        ceres::Solver::Summary first;
        ceres::Solve(so, problem_.get(), &first);
        Accumulate(first, report);
        if (tracker->cancelled()) return;
        loss_->Reset(NewLoss(options_.loss, options_.loss_scale),
                     ceres::TAKE_OWNERSHIP);
        report->stages = 2;
      }
    }
    ceres::Solver::Summary summary;
    ceres::Solve(so, problem_.get(), &summary);
    Accumulate(summary, report);
    report->converged = summary.termination_type == ceres::CONVERGENCE;
    report->usable = summary.IsSolutionUsable();
    report->termination =
        ceres::TerminationTypeToString(summary.termination_type);
    report->message = summary.message;
    report->final_cost = summary.final_cost;
  }

  // The weighted Jacobian of the free parameters at the solution: two rows
  // per sample (times sqrt(rho') of the loss), one per prior.
  Eigen::MatrixXd WeightedJacobian(std::vector<bool>* is_prior_row,
                                   std::vector<Parameter>* columns) const {
    columns->clear();
    for (const Parameter p : kAllParameters) {
      if (options_.parameters[p].free) columns->push_back(p);
    }
    const Eigen::Index rows =
        static_cast<Eigen::Index>(2 * used_.size()) + prior_count_;
    Eigen::MatrixXd j =
        Eigen::MatrixXd::Zero(rows, static_cast<Eigen::Index>(columns->size()));
    is_prior_row->assign(static_cast<size_t>(rows), false);
    std::unique_ptr<ceres::LossFunction> loss(
        NewLoss(options_.loss, options_.loss_scale));
    Eigen::Index row = 0;
    for (const PreparedSample& s : used_) {
      std::unique_ptr<ceres::CostFunction> cost(
          internal::NewSampleCost(s, sign_));
      double residual[2] = {0.0, 0.0};
      double jac[2 * kParameterCount];
      const double* params[] = {x_.data()};
      double* jacobians[] = {jac};
      if (cost->Evaluate(params, residual, jacobians)) {
        double weight = 1.0;
        if (loss != nullptr) {
          double rho[3];
          loss->Evaluate(residual[0] * residual[0] + residual[1] * residual[1],
                         rho);
          weight = std::sqrt(std::max(rho[1], 0.0));
        }
        for (size_t k = 0; k < columns->size(); ++k) {
          const int c = Index((*columns)[k]);
          j(row, static_cast<Eigen::Index>(k)) = weight * jac[c];
          j(row + 1, static_cast<Eigen::Index>(k)) =
              weight * jac[kParameterCount + c];
        }
      }
      row += 2;
    }
    for (size_t k = 0; k < columns->size(); ++k) {
      const ParameterSetting& s = options_.parameters[(*columns)[k]];
      if (!s.has_prior) continue;
      j(row, static_cast<Eigen::Index>(k)) = 1.0 / s.prior_sigma;
      (*is_prior_row)[static_cast<size_t>(row)] = true;
      ++row;
    }
    return j;
  }

  // The covariance of the free parameters (tangent space) from Ceres.
  bool Covariance(std::vector<std::vector<double>>* out, std::string* note) {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.num_threads = 1;
    // DENSE_SVD works on J itself, so singular-value ratios down to 1e-10
    // are resolved; identifiability has been checked (scaled) before.
    co.min_reciprocal_condition_number = 1e-20;
    ceres::Covariance covariance(co);
    const std::vector<std::pair<const double*, const double*>> blocks = {
        {x_.data(), x_.data()}};
    if (!covariance.Compute(blocks, problem_.get())) {
      *note = "ceres::Covariance could not invert the information matrix";
      return false;
    }
    const int n = problem_->ParameterBlockTangentSize(x_.data());
    std::vector<double> flat(static_cast<size_t>(n * n));
    if (!covariance.GetCovarianceMatrixInTangentSpace({x_.data()},
                                                      flat.data())) {
      *note = "ceres::Covariance returned no matrix";
      return false;
    }
    out->assign(static_cast<size_t>(n),
                std::vector<double>(static_cast<size_t>(n)));
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < n; ++c) {
        (*out)[static_cast<size_t>(r)][static_cast<size_t>(c)] =
            flat[static_cast<size_t>(r * n + c)];
      }
    }
    return true;
  }

  const ParameterVector& x() const { return x_; }
  int prior_count() const { return prior_count_; }

 private:
  static void Accumulate(const ceres::Solver::Summary& s, SolverReport* r) {
    r->iterations += s.num_successful_steps + s.num_unsuccessful_steps;
    r->successful_iterations += s.num_successful_steps;
    r->time_s += s.total_time_in_seconds;
  }

  double MedianNormalisedResidual() const {
    std::vector<double> norms;
    for (const PreparedSample& s : used_) {
      double dx = 0.0, dy = 0.0;
      if (ResidualMm(x_, s, sign_, &dx, &dy)) {
        norms.push_back(std::hypot(dx, dy) / s.sigma_mm);
      }
    }
    if (norms.empty()) return 0.0;
    std::nth_element(norms.begin(), norms.begin() + norms.size() / 2,
                     norms.end());
    return norms[norms.size() / 2];
  }

  const CalibrationOptions& options_;
  int sign_;
  ParameterVector x_;
  std::unique_ptr<ceres::Problem> problem_;
  // Owned by problem_ (one object shared by every sample); null for kNone.
  ceres::LossFunctionWrapper* loss_ = nullptr;
  std::vector<PreparedSample> used_;
  int prior_count_ = 0;
};

// Wilson-Hilferty: the p-quantile of chi-square with k degrees of freedom
// for the standard normal quantile z.
double ChiSquareQuantile(int k, double z) {
  const double a = 2.0 / (9.0 * k);
  const double t = 1.0 - a + z * std::sqrt(a);
  return k * t * t * t;
}

std::string Mm(double v) { return absl::StrFormat("%.4f mm", v); }

void AddNotes(const CalibrationOptions& o, CalibrationReport* r) {
  const bool l5 = o.parameters[Parameter::kL5].free;
  const bool l6 = o.parameters[Parameter::kL6].free;
  const double diff = r->calibrated.l5_mm - r->calibrated.l6_mm;
  if (l5 && !l6) {
    r->notes.push_back(absl::StrCat(
        "L6 is fixed at its nominal ", Mm(r->calibrated.l6_mm),
        ": L5 and L6 are not separately identifiable (only L5 - L6 enters "
        "the tool position), so the fitted L5 carries the observable "
        "difference L5 - L6 = ",
        Mm(diff), "."));
  } else if (!l5 && l6) {
    r->notes.push_back(absl::StrCat(
        "L5 is fixed at its nominal ", Mm(r->calibrated.l5_mm),
        ": L5 and L6 are not separately identifiable, so the fitted L6 "
        "carries the observable difference L5 - L6 = ",
        Mm(diff), "."));
  } else if (l5 && l6) {
    r->notes.push_back(
        "L5 and L6 are both free, but only L5 - L6 enters the tool position: "
        "they cannot be fitted separately (fix L6, the default).");
  }
  for (const ParameterEstimate& e : r->parameters) {
    if (e.prior_ignored) {
      r->notes.push_back(absl::StrCat("the prior on ",
                                      ParameterName(e.parameter),
                                      " is ignored: the parameter is fixed."));
    }
  }
  const int dof = r->degrees_of_freedom;
  const std::string counts =
      absl::StrCat("(", r->residual_count, " residuals + ", r->prior_count,
                   " priors for ", r->free_count, " unknowns)");
  if (dof <= 0) {
    r->notes.push_back(absl::StrCat(
        "no residual degree of freedom remains ", counts,
        ": the fit can pass through every sample, and the data cannot tell a "
        "good fit from a bad one; the verdict is at best LOW REDUNDANCY."));
  } else if (dof < kMinDegreesOfFreedomForOk) {
    r->notes.push_back(absl::StrCat(
        "only ", dof, " residual degree", dof == 1 ? "" : "s",
        " of freedom remain", dof == 1 ? "s" : "", " ", counts,
        ": with so few redundant measurements the parameters can absorb a "
        "bad measurement or a model error and still leave small residuals, "
        "so the residuals cannot reveal either and the verdict is at best "
        "LOW REDUNDANCY (OK needs ",
        kMinDegreesOfFreedomForOk,
        "); the uncertainty is barely estimable too: the standard deviations "
        "rest entirely on the stated sigma_mm. Measure more poses (d2calib "
        "suggest)."));
  } else if (dof <= 5) {
    r->notes.push_back(absl::StrCat(
        "only ", dof, " residual degrees of freedom remain ", counts,
        ": the residuals barely estimate the measurement noise, so the "
        "uncertainty is barely estimable; the standard deviations rest "
        "entirely on the stated sigma_mm. Measure more poses "
        "(d2calib suggest)."));
  }
  if (r->degrees_of_freedom > 0 &&
      (r->reduced_chi_square > r->reduced_chi_square_high ||
       r->reduced_chi_square < r->reduced_chi_square_low)) {
    const bool high = r->reduced_chi_square > r->reduced_chi_square_high;
    r->notes.push_back(absl::StrFormat(
        "the residual scatter is %s than the stated sigma_mm predicts "
        "(reduced chi-square %.3g, expected within [%.3g, %.3g] at 99%%): "
        "the measurement noise is nearer %.3g times the stated sigma%s; "
        "the standard deviations assume the stated sigma.",
        high ? "larger" : "smaller", r->reduced_chi_square,
        r->reduced_chi_square_low, r->reduced_chi_square_high,
        std::sqrt(r->reduced_chi_square),
        high ? ", or the model misses an effect" : ""));
  }
  if (!r->outliers.empty() && o.loss == LossKind::kNone) {
    r->notes.push_back(absl::StrCat(
        r->outliers.size(),
        " sample(s) exceed the outlier threshold and, "
        "with loss 'none', still pull the fit at full weight: remeasure them "
        "or use loss huber or cauchy."));
  }
  if (o.parameters[Parameter::kFrameRotation].free &&
      (o.parameters[Parameter::kTheta1Offset].free ||
       o.parameters[Parameter::kTheta4Offset].free)) {
    r->notes.push_back(
        "the device frame's rotation and the joint offsets are nearly "
        "interchangeable (a rotation of the robot is a common offset change "
        "plus a tilt of its short effective base L5 - L6): expect weak "
        "identifiability and large correlations; fix the frame if the "
        "device can be aligned to the robot instead.");
  }
}

absl::Status SampleError(const Sample& s, size_t i, absl::string_view what) {
  return util::WithErrorInfo(
      absl::InvalidArgumentError(absl::StrCat(
          "sample ", i, s.line > 0 ? absl::StrCat(" (line ", s.line, ")") : "",
          ": ", what)),
      util::kReasonInvalidValue, "samples");
}

// Why the k-fold holdout cannot run on `n` samples; empty when it runs.
std::string HoldoutSkipReason(const CalibrationOptions& options, int n) {
  const int folds = options.holdout_folds;
  if (folds == 0) return "not requested (holdout_folds = 0)";
  if (n < folds) {
    return absl::StrCat("skipped: fewer samples (", n, ") than folds (", folds,
                        ")");
  }
  int priors = 0;
  for (const Parameter p : kAllParameters) {
    const ParameterSetting& s = options.parameters[p];
    if (s.free && s.has_prior) ++priors;
  }
  const int largest_fold = (n + folds - 1) / folds;
  const int train_residuals = 2 * (n - largest_fold) + priors;
  const int unknowns = options.parameters.FreeCount();
  if (train_residuals <= unknowns) {
    return absl::StrCat("skipped: a training set has only ", train_residuals,
                        " residuals for ", unknowns, " unknowns");
  }
  return "";
}

}  // namespace

absl::StatusOr<core::Point2Mm> PredictMeasurement(
    const core::GeometrySpec& geometry, const DeviceFrame& frame,
    core::JointAngles joints) {
  absl::StatusOr<core::RobotGeometry> g = core::RobotGeometry::Create(geometry);
  if (!g.ok()) return g.status();
  absl::StatusOr<core::Configuration> pose =
      core::ForwardKinematics(*g, joints);
  if (!pose.ok()) return pose.status();
  const double dx = pose->tool.x_mm - frame.x_mm;
  const double dy = pose->tool.y_mm - frame.y_mm;
  const double c = std::cos(frame.rotation_rad);
  const double s = std::sin(frame.rotation_rad);
  return core::Point2Mm{c * dx + s * dy, -s * dx + c * dy};
}

absl::StatusOr<CalibrationReport> Calibrate(const std::vector<Sample>& samples,
                                            const CalibrationOptions& options) {
  return Calibrate(samples, options, ProgressCallback());
}

absl::StatusOr<CalibrationReport> Calibrate(const std::vector<Sample>& samples,
                                            const CalibrationOptions& options,
                                            const ProgressCallback& progress) {
  ProgressTracker tracker(progress);
  const auto cancelled = [&tracker] {
    const CalibrationProgress& p = tracker.last();
    std::string where = ToString(p.stage);
    if (p.stage == CalibrationStage::kHoldout) {
      absl::StrAppend(&where, " fold ", p.fold, " of ", p.folds);
    }
    return absl::CancelledError(
        absl::StrCat("calibration cancelled during the ", where));
  };
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (samples.empty()) {
    return util::WithErrorInfo(absl::InvalidArgumentError("no samples"),
                               util::kReasonInvalidValue, "samples");
  }
  const int sign = core::Sign(options.nominal.assembly_mode);
  const ParameterVector start =
      ToVector(options.nominal, options.nominal_frame);
  std::vector<PreparedSample> prepared;
  for (size_t i = 0; i < samples.size(); ++i) {
    const Sample& s = samples[i];
    if (!s.measured_valid) return SampleError(s, i, "not measured");
    for (const double v : {s.joints.theta1_rad, s.joints.theta4_rad,
                           s.measured.x_mm, s.measured.y_mm, s.sigma_mm}) {
      if (!std::isfinite(v)) return SampleError(s, i, "a value is not finite");
    }
    if (s.sigma_mm < 0.0) return SampleError(s, i, "sigma_mm < 0");
    PreparedSample p;
    p.theta1_joint_rad = s.joints.theta1_rad;
    p.theta4_joint_rad = s.joints.theta4_rad;
    p.measured_x_mm = s.measured.x_mm;
    p.measured_y_mm = s.measured.y_mm;
    p.sigma_mm = s.sigma_mm > 0.0 ? s.sigma_mm : options.default_sigma_mm;
    p.index = static_cast<int>(i);
    p.line = s.line;
    double dx = 0.0, dy = 0.0;
    if (!ResidualMm(start, p, sign, &dx, &dy)) {
      return SampleError(
          s, i,
          absl::StrCat("joint angles (", s.joints.theta1_rad, ", ",
                       s.joints.theta4_rad,
                       ") rad do not assemble with the nominal geometry"));
    }
    prepared.push_back(p);
  }
  const int n = static_cast<int>(prepared.size());

  CalibrationReport r;
  r.sample_count = n;
  r.default_sigma_mm = options.default_sigma_mm;
  r.loss = options.loss;
  r.loss_scale = options.loss_scale;
  r.outlier_threshold = options.outlier_threshold;
  r.rank_tolerance = options.rank_tolerance;
  r.weak_condition_number = options.weak_condition_number;

  SummaryBuilder before;
  for (const PreparedSample& p : prepared) {
    double dx = 0.0, dy = 0.0;
    ResidualMm(start, p, sign, &dx, &dy);
    before.Add(p.index, dx, dy, p.sigma_mm);
  }
  r.before = before.Build();

  std::vector<int> all(static_cast<size_t>(n));
  std::iota(all.begin(), all.end(), 0);
  tracker.set_folds(
      HoldoutSkipReason(options, n).empty() ? options.holdout_folds : 0);
  if (!tracker.Enter(CalibrationStage::kFit, 0, 0)) return cancelled();
  FitProblem fit(prepared, all, options, sign);
  fit.Solve(&r.solver, &tracker);
  if (tracker.cancelled()) return cancelled();
  const ParameterVector& x = fit.x();

  // Parameters and the calibrated geometry.
  r.calibrated = options.nominal;
  FromVector(x, &r.calibrated, &r.frame);
  for (const Parameter p : kAllParameters) {
    const ParameterSetting& s = options.parameters[p];
    ParameterEstimate e;
    e.parameter = p;
    e.free = s.free;
    e.start = start[Index(p)];
    e.value = s.free ? x[Index(p)] : start[Index(p)];
    e.std_dev = kNaN;
    e.has_prior = s.has_prior;
    e.prior_value = s.prior_value;
    e.prior_sigma = s.prior_sigma;
    e.prior_ignored = s.has_prior && !s.free;
    r.parameters.push_back(e);
    if (s.free) r.free_parameters.push_back(p);
  }
  if (absl::StatusOr<core::RobotGeometry> g =
          core::RobotGeometry::Create(r.calibrated);
      g.ok()) {
    r.calibrated_valid = true;
  } else {
    r.calibrated_error = std::string(g.status().message());
  }

  // Residuals and outliers.
  SummaryBuilder after, inliers;
  double chi_square = 0.0;
  int inlier_count = 0;  // samples in the statistics
  for (const PreparedSample& p : prepared) {
    SampleResidual sr;
    sr.index = p.index;
    sr.line = p.line;
    sr.sigma_mm = p.sigma_mm;
    ResidualMm(x, p, sign, &sr.dx_mm, &sr.dy_mm);
    sr.normalised = std::hypot(sr.dx_mm, sr.dy_mm) / p.sigma_mm;
    sr.outlier = sr.normalised > options.outlier_threshold;
    after.Add(p.index, sr.dx_mm, sr.dy_mm, p.sigma_mm);
    if (sr.outlier) r.outliers.push_back(p.index);
    if (!sr.outlier) inliers.Add(p.index, sr.dx_mm, sr.dy_mm, p.sigma_mm);
    // A robust loss takes the outliers out of the fit, so they leave the
    // statistics too; plain least squares keeps every sample at full weight.
    if (!sr.outlier || options.loss == LossKind::kNone) {
      chi_square += sr.normalised * sr.normalised;
      ++inlier_count;
    }
    r.residuals.push_back(sr);
  }
  r.after = after.Build();
  r.after_inliers = inliers.Build();
  for (const Parameter p : r.free_parameters) {
    const ParameterSetting& s = options.parameters[p];
    if (!s.has_prior) continue;
    const double z = (x[Index(p)] - s.prior_value) / s.prior_sigma;
    chi_square += z * z;
  }
  r.residual_count = 2 * n;
  r.prior_count = fit.prior_count();
  r.free_count = static_cast<int>(r.free_parameters.size());
  r.degrees_of_freedom = 2 * inlier_count + r.prior_count - r.free_count;
  r.chi_square = chi_square;
  if (r.degrees_of_freedom > 0) {
    const int k = r.degrees_of_freedom;
    r.reduced_chi_square = chi_square / k;
    r.reduced_chi_square_low = std::max(0.0, ChiSquareQuantile(k, -2.5758)) / k;
    r.reduced_chi_square_high = ChiSquareQuantile(k, 2.5758) / k;
  } else {
    r.reduced_chi_square = kNaN;
    r.reduced_chi_square_low = kNaN;
    r.reduced_chi_square_high = kNaN;
  }

  // Identifiability, then the covariance where it is defined.
  if (!tracker.Enter(CalibrationStage::kUncertainty, 0, 1)) return cancelled();
  std::vector<bool> is_prior_row;
  std::vector<Parameter> columns;
  const Eigen::MatrixXd jacobian =
      fit.WeightedJacobian(&is_prior_row, &columns);
  r.identifiability = internal::AnalyseIdentifiability(
      jacobian, is_prior_row, columns, options.rank_tolerance,
      options.weak_condition_number);
  if (r.identifiability.identifiable) {
    r.covariance_available = fit.Covariance(&r.covariance, &r.covariance_note);
  } else {
    r.covariance_note =
        "not computed: some combination of the free parameters is not "
        "identifiable (see identifiability)";
  }
  if (r.covariance_available) {
    const size_t m = r.covariance.size();
    r.correlation.assign(m, std::vector<double>(m, 0.0));
    for (size_t a = 0; a < m; ++a) {
      for (size_t b = 0; b < m; ++b) {
        const double d = std::sqrt(r.covariance[a][a] * r.covariance[b][b]);
        r.correlation[a][b] = d > 0.0 ? r.covariance[a][b] / d : kNaN;
      }
      r.parameters[static_cast<size_t>(Index(r.free_parameters[a]))].std_dev =
          std::sqrt(r.covariance[a][a]);
    }
  }

  // Holdout validation.
  HoldoutReport& h = r.holdout;
  h.folds = options.holdout_folds;
  h.note = HoldoutSkipReason(options, n);
  if (h.note.empty()) {
    std::vector<int> order = all;
    std::mt19937_64 rng(options.holdout_seed);
    std::shuffle(order.begin(), order.end(), rng);
    SummaryBuilder held;
    int failed_predictions = 0;
    for (int f = 0; f < options.holdout_folds; ++f) {
      std::vector<int> train, test;
      for (int i = 0; i < n; ++i) {
        (i % options.holdout_folds == f ? test : train)
            .push_back(order[static_cast<size_t>(i)]);
      }
      if (!tracker.Enter(CalibrationStage::kHoldout, f + 1, 1 + f)) {
        return cancelled();
      }
      FitProblem fold(prepared, train, options, sign);
      SolverReport fold_report;
      fold.Solve(&fold_report, &tracker);
      if (tracker.cancelled()) return cancelled();
      if (!fold_report.converged) ++h.failed_folds;
      for (const int i : test) {
        const PreparedSample& p = prepared[static_cast<size_t>(i)];
        double dx = 0.0, dy = 0.0;
        if (ResidualMm(fold.x(), p, sign, &dx, &dy)) {
          held.Add(p.index, dx, dy, p.sigma_mm);
        } else {
          ++failed_predictions;
        }
      }
    }
    h.performed = true;
    h.summary = held.Build();
    if (failed_predictions > 0) {
      h.note = absl::StrCat(failed_predictions,
                            " held-out sample(s) do not assemble with "
                            "their fold's fit and are left out");
    }
    if (h.failed_folds > 0) {
      absl::StrAppend(&h.note, h.note.empty() ? "" : "; ", h.failed_folds,
                      " fold fit(s) did not converge");
    }
  }

  AddNotes(options, &r);
  if (!r.solver.converged) {
    r.verdict = Verdict::kNotConverged;
  } else if (!r.identifiability.identifiable) {
    r.verdict = Verdict::kNotIdentifiable;
  } else if (!r.calibrated_valid) {
    r.verdict = Verdict::kInvalidGeometry;
  } else if (r.degrees_of_freedom < kMinDegreesOfFreedomForOk) {
    r.verdict = Verdict::kLowRedundancy;
  } else {
    r.verdict = Verdict::kOk;
  }
  if (!tracker.Finish()) return cancelled();
  return r;
}

}  // namespace d2delta::calibration
