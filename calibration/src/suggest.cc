#include "d2delta/calibration/suggest.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "d2delta/calibration/calibrate.h"
#include "d2delta/core/edges.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/singularity.h"
#include "d2delta/util/error_info.h"
#include "identifiability.h"
#include "invalid_value.h"
#include "residuals.h"

namespace d2delta::calibration {
namespace {

// Regularisation of the start information (column-scaled units, where one
// typical pose contributes about 1 per parameter): small enough to let the
// first picks be chosen for the directions they add.
constexpr double kStartInformation = 1e-9;

using internal::InvalidValue;

double LogDet(const Eigen::MatrixXd& m) {
  Eigen::LLT<Eigen::MatrixXd> llt(m);
  if (llt.info() != Eigen::Success) {
    return -std::numeric_limits<double>::infinity();
  }
  const Eigen::MatrixXd l = llt.matrixL();
  double sum = 0.0;
  for (Eigen::Index i = 0; i < l.rows(); ++i) {
    if (!(l(i, i) > 0.0)) return -std::numeric_limits<double>::infinity();
    sum += 2.0 * std::log(l(i, i));
  }
  return sum;
}

}  // namespace

absl::Status SuggestOptions::Validate() const {
  if (grid_steps < 2)
    return InvalidValue("grid_steps", grid_steps, "must be >= 2");
  if (!(std::isfinite(limit_margin_rad) && limit_margin_rad >= 0.0)) {
    return InvalidValue("limit_margin_rad", limit_margin_rad,
                        "must be finite and >= 0");
  }
  if (!(std::isfinite(min_spacing_rad) && min_spacing_rad >= 0.0)) {
    return InvalidValue("min_spacing_rad", min_spacing_rad,
                        "must be finite and >= 0");
  }
  if (!(std::isfinite(sigma_mm) && sigma_mm > 0.0)) {
    return InvalidValue("sigma_mm", sigma_mm, "must be finite and > 0");
  }
  return margins.Validate();
}

absl::StatusOr<std::vector<core::JointAngles>> CandidatePoses(
    const core::GeometrySpec& spec, const SuggestOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  absl::StatusOr<core::RobotGeometry> g = core::RobotGeometry::Create(spec);
  if (!g.ok()) return g.status();
  const core::JointLimits& lim = g->limits();
  const double m = options.limit_margin_rad;
  if (2.0 * m >= lim.theta1_max_rad - lim.theta1_min_rad ||
      2.0 * m >= lim.theta4_max_rad - lim.theta4_min_rad) {
    return InvalidValue("limit_margin_rad", m,
                        "must be less than half of each joint's range");
  }
  std::vector<core::JointAngles> out;
  const int n = options.grid_steps;
  for (int i = 0; i < n; ++i) {
    const double t1 =
        (lim.theta1_min_rad + m) +
        (lim.theta1_max_rad - lim.theta1_min_rad - 2 * m) * i / (n - 1);
    for (int j = 0; j < n; ++j) {
      const double t4 =
          (lim.theta4_min_rad + m) +
          (lim.theta4_max_rad - lim.theta4_min_rad - 2 * m) * j / (n - 1);
      const core::JointAngles q{t1, t4};
      absl::StatusOr<core::Configuration> pose = core::ForwardKinematics(*g, q);
      if (!pose.ok() || pose->working_mode != g->working_mode()) continue;
      const core::SingularityMeasures sm =
          core::MeasureSingularity(*g, *pose, options.margins);
      if (sm.classification != core::SingularityClass::kRegular) continue;
      // A capture pose is a rest point the service drives to: it keeps the
      // hold margin inside every edge (d2delta/core/edges.h), so the move
      // back from it is never refused by rounding.
      absl::StatusOr<core::NearestEdge> edge =
          core::FindNearestEdge(*g, options.margins, pose->tool);
      if (!edge.ok() || !edge->holds_margin) continue;
      out.push_back(q);
    }
  }
  return out;
}

absl::StatusOr<PoseSuggestion> SuggestPoses(const core::GeometrySpec& spec,
                                            const DeviceFrame& frame,
                                            const ParameterSettings& settings,
                                            int count,
                                            const SuggestOptions& options) {
  if (count < 1) return InvalidValue("count", count, "must be >= 1");
  if (absl::Status s = settings.Validate(); !s.ok()) return s;
  absl::StatusOr<std::vector<core::JointAngles>> candidates =
      CandidatePoses(spec, options);
  if (!candidates.ok()) return candidates.status();
  const int nc = static_cast<int>(candidates->size());
  if (nc < count) {
    return util::WithErrorInfo(
        absl::FailedPreconditionError(absl::StrCat(
            "only ", nc, " valid candidate poses on a ", options.grid_steps,
            " x ", options.grid_steps, " grid for ", count,
            " requested: increase grid_steps or lower the margins")),
        util::kReasonInvalidValue, "count");
  }

  PoseSuggestion out;
  for (const Parameter p : kAllParameters) {
    if (settings[p].free) out.parameters.push_back(p);
  }
  const Eigen::Index np = static_cast<Eigen::Index>(out.parameters.size());
  const ParameterVector x = ToVector(spec, frame);
  const int sign = core::Sign(spec.assembly_mode);

  // The 2 x p Jacobian of each candidate (rows 2i, 2i + 1).
  Eigen::MatrixXd jac(2 * nc, np);
  std::vector<core::ToolPoint> predicted(static_cast<size_t>(nc));
  for (int i = 0; i < nc; ++i) {
    const core::JointAngles q = (*candidates)[static_cast<size_t>(i)];
    absl::StatusOr<core::Point2Mm> m = PredictMeasurement(spec, frame, q);
    if (!m.ok()) return m.status();
    internal::PreparedSample s;
    s.theta1_joint_rad = q.theta1_rad;
    s.theta4_joint_rad = q.theta4_rad;
    s.measured_x_mm = m->x_mm;
    s.measured_y_mm = m->y_mm;
    s.sigma_mm = options.sigma_mm;
    std::unique_ptr<ceres::CostFunction> cost(internal::NewSampleCost(s, sign));
    double residual[2];
    double j[2 * kParameterCount];
    const double* params[] = {x.data()};
    double* jacobians[] = {j};
    if (!cost->Evaluate(params, residual, jacobians)) {
      return util::WithErrorInfo(
          absl::InternalError(
              "a candidate pose does not assemble in the model"),
          util::kReasonDoesNotAssemble);
    }
    for (Eigen::Index k = 0; k < np; ++k) {
      const int c = Index(out.parameters[static_cast<size_t>(k)]);
      jac(2 * i, k) = j[c];
      jac(2 * i + 1, k) = j[kParameterCount + c];
    }
    // Predicted tool point in the robot frame (for the operator).
    double fx = 0.0, fy = 0.0;
    internal::ModelForwardKinematics(x.data(), q.theta1_rad, q.theta4_rad, sign,
                                     &fx, &fy);
    predicted[static_cast<size_t>(i)] = {fx, fy};
  }

  // Column scaling (RMS over candidates) keeps the regularisation neutral.
  Eigen::VectorXd scale(np);
  for (Eigen::Index k = 0; k < np; ++k) {
    const double rms = jac.col(k).norm() / std::sqrt(static_cast<double>(nc));
    scale(k) = rms > 0.0 ? rms : 1.0;
  }
  const Eigen::MatrixXd js = jac * scale.cwiseInverse().asDiagonal();
  Eigen::MatrixXd prior = Eigen::MatrixXd::Zero(np, np);
  for (Eigen::Index k = 0; k < np; ++k) {
    const ParameterSetting& s =
        settings[out.parameters[static_cast<size_t>(k)]];
    if (s.has_prior) {
      const double v = 1.0 / (s.prior_sigma * scale(k));
      prior(k, k) = v * v;
    }
  }
  Eigen::MatrixXd info = prior;
  std::vector<bool> used(static_cast<size_t>(nc), false);
  std::vector<bool> far(static_cast<size_t>(nc), true);  // from every pick
  const Eigen::MatrixXd eps =
      kStartInformation * Eigen::MatrixXd::Identity(np, np);
  for (int step = 0; step < count; ++step) {
    const Eigen::MatrixXd inv = (info + eps).inverse();
    // The best unused candidate, among those kept apart if `spaced`.
    double best_gain = -std::numeric_limits<double>::infinity();
    const auto scan = [&](bool spaced) {
      int found = -1;
      for (int i = 0; i < nc; ++i) {
        if (used[static_cast<size_t>(i)]) continue;
        if (spaced && !far[static_cast<size_t>(i)]) continue;
        const Eigen::MatrixXd ji = js.middleRows(2 * i, 2);
        const Eigen::Matrix2d sm =
            Eigen::Matrix2d::Identity() + ji * inv * ji.transpose();
        const double gain = std::log(sm.determinant());
        if (found < 0 || gain > best_gain) {
          best_gain = gain;
          found = i;
        }
      }
      return found;
    };
    int best = scan(true);
    if (best < 0) {
      best = scan(false);
      ++out.unspaced_picks;
    }
    used[static_cast<size_t>(best)] = true;
    const core::JointAngles qb = (*candidates)[static_cast<size_t>(best)];
    for (int i = 0; i < nc; ++i) {
      const core::JointAngles q = (*candidates)[static_cast<size_t>(i)];
      if (std::max(std::fabs(q.theta1_rad - qb.theta1_rad),
                   std::fabs(q.theta4_rad - qb.theta4_rad)) <
          options.min_spacing_rad) {
        far[static_cast<size_t>(i)] = false;
      }
    }
    const Eigen::MatrixXd jb = js.middleRows(2 * best, 2);
    info += jb.transpose() * jb;
    SuggestedPose pose;
    pose.joints = (*candidates)[static_cast<size_t>(best)];
    pose.predicted = predicted[static_cast<size_t>(best)];
    pose.log_det_gain = best_gain;
    out.poses.push_back(pose);
  }
  out.candidates = nc;
  // log det in the parameters' own units: undo the column scaling.
  out.log_det = LogDet(info);
  if (std::isfinite(out.log_det)) {
    for (Eigen::Index k = 0; k < np; ++k)
      out.log_det += 2.0 * std::log(scale(k));
  }
  // Condition number of the chosen poses' Jacobian (with the priors' rows).
  Eigen::MatrixXd chosen(2 * count, np);
  for (int i = 0; i < count; ++i) {
    const core::JointAngles q = out.poses[static_cast<size_t>(i)].joints;
    for (int c = 0; c < nc; ++c) {
      if ((*candidates)[static_cast<size_t>(c)] == q) {
        chosen.middleRows(2 * i, 2) = jac.middleRows(2 * c, 2);
        break;
      }
    }
  }
  Eigen::MatrixXd rows(2 * count + np, np);
  rows << chosen, prior.cwiseSqrt() * scale.asDiagonal();
  Eigen::VectorXd sv, norms;
  Eigen::MatrixXd v;
  internal::ScaledSvd(rows, &sv, &v, &norms);
  out.condition_number = sv(np - 1) > 0.0
                             ? sv(0) / sv(np - 1)
                             : std::numeric_limits<double>::infinity();
  return out;
}

std::string SuggestionToCsv(const PoseSuggestion& s) {
  std::string out = "theta1_rad,theta4_rad,x_mm,y_mm\n";
  for (const SuggestedPose& p : s.poses) {
    absl::StrAppendFormat(&out, "%.9f,%.9f,,\n", p.joints.theta1_rad,
                          p.joints.theta4_rad);
  }
  return out;
}

}  // namespace d2delta::calibration
