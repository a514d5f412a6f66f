#include "calibration_convert.h"

#include <cmath>
#include <string>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "d2delta/calibration/result_proto.h"
#include "d2delta/server/status_mapping.h"

namespace d2delta::server::internal {
namespace {

using calibration::Parameter;

constexpr char kJobPrefix[] = "calibrationJobs/";

google::protobuf::Timestamp UnixNsToTimestamp(int64_t ns) {
  google::protobuf::Timestamp t;
  t.set_seconds(ns / 1'000'000'000);
  t.set_nanos(static_cast<int32_t>(ns % 1'000'000'000));
  return t;
}

absl::Status CheckFinite(double v, absl::string_view path) {
  if (std::isfinite(v)) return absl::OkStatus();
  return InvalidField(path, absl::StrCat(path, " = ", v, " is not finite"));
}

absl::StatusOr<calibration::LossKind> FromProto(v1::CalibrationLoss loss) {
  switch (loss) {
    case v1::CALIBRATION_LOSS_UNSPECIFIED:
    case v1::CALIBRATION_LOSS_NONE:
      return calibration::LossKind::kNone;
    case v1::CALIBRATION_LOSS_HUBER:
      return calibration::LossKind::kHuber;
    case v1::CALIBRATION_LOSS_CAUCHY:
      return calibration::LossKind::kCauchy;
    default:
      return InvalidField(
          "options.loss",
          absl::StrCat("options.loss = ", static_cast<int>(loss),
                       " is not a CalibrationLoss"));
  }
}

v1::CalibrationJob::State ToProto(CalibrationJobState s) {
  switch (s) {
    case CalibrationJobState::kQueued:
      return v1::CalibrationJob::STATE_QUEUED;
    case CalibrationJobState::kRunning:
      return v1::CalibrationJob::STATE_RUNNING;
    case CalibrationJobState::kSucceeded:
      return v1::CalibrationJob::STATE_SUCCEEDED;
    case CalibrationJobState::kFailed:
      return v1::CalibrationJob::STATE_FAILED;
    case CalibrationJobState::kCancelled:
      return v1::CalibrationJob::STATE_CANCELLED;
  }
  return v1::CalibrationJob::STATE_UNSPECIFIED;
}

v1::CalibrationProgress::Stage ToProto(calibration::CalibrationStage s) {
  switch (s) {
    case calibration::CalibrationStage::kFit:
      return v1::CalibrationProgress::STAGE_FIT;
    case calibration::CalibrationStage::kUncertainty:
      return v1::CalibrationProgress::STAGE_UNCERTAINTY;
    case calibration::CalibrationStage::kHoldout:
      return v1::CalibrationProgress::STAGE_HOLDOUT;
  }
  return v1::CalibrationProgress::STAGE_UNSPECIFIED;
}

// The report's one conversion (calibration/result_proto.h); the
// per-sample residuals, the text and the JSON only with view FULL.
void FillResult(const CalibrationJobResult& res, v1::CalibrationJobView view,
                v1::CalibrationResult* out) {
  const bool full = view == v1::CALIBRATION_JOB_VIEW_FULL;
  *out = calibration::ToProto(res.report, full);
  if (full) {
    out->set_report_text(res.text);
    out->set_report_json(res.json);
  }
}

}  // namespace

absl::StatusOr<calibration::CalibrationOptions> FromProto(
    const v1::CalibrationOptions& o, const core::GeometrySpec& start) {
  calibration::CalibrationOptions out;
  out.nominal = start;
  if (o.free_parameters_size() > 0) {
    for (const Parameter p : calibration::kAllParameters) {
      out.parameters[p].free = false;
    }
    for (int i = 0; i < o.free_parameters_size(); ++i) {
      const std::string& name = o.free_parameters(i);
      const std::string path = absl::StrCat("options.free_parameters[", i, "]");
      Parameter p;
      if (name == "frame") {
        out.parameters.SetFrameFree(true);
      } else if (calibration::ParameterFromName(name, &p)) {
        out.parameters[p].free = true;
      } else {
        return InvalidField(
            path, absl::StrCat(path, " = '", name,
                               "' is not a parameter (l1_mm..l6_mm, "
                               "theta1_offset_rad, theta4_offset_rad, "
                               "frame_x_mm, frame_y_mm, frame_rotation_rad, "
                               "frame)"));
      }
    }
  }
  if (o.has_nominal_frame()) {
    const v1::DeviceFrame& f = o.nominal_frame();
    for (const auto& [v, name] :
         {std::pair<double, const char*>{f.x_mm(), "x_mm"},
          {f.y_mm(), "y_mm"},
          {f.rotation_rad(), "rotation_rad"}}) {
      if (absl::Status s =
              CheckFinite(v, absl::StrCat("options.nominal_frame.", name));
          !s.ok()) {
        return s;
      }
    }
    out.nominal_frame = {f.x_mm(), f.y_mm(), f.rotation_rad()};
  }
  const calibration::ParameterVector start_values =
      calibration::ToVector(start, out.nominal_frame);
  for (int i = 0; i < o.priors_size(); ++i) {
    const v1::CalibrationPrior& pr = o.priors(i);
    const std::string path = absl::StrCat("options.priors[", i, "]");
    Parameter p;
    if (!calibration::ParameterFromName(pr.parameter(), &p)) {
      return InvalidField(absl::StrCat(path, ".parameter"),
                          absl::StrCat(path, ".parameter = '", pr.parameter(),
                                       "' is not a parameter"));
    }
    calibration::ParameterSetting& s = out.parameters[p];
    s.has_prior = true;
    s.prior_value =
        pr.has_value() ? pr.value() : start_values[calibration::Index(p)];
    s.prior_sigma = pr.sigma();
    if (!std::isfinite(s.prior_value) || !std::isfinite(s.prior_sigma) ||
        !(s.prior_sigma > 0.0)) {
      return InvalidField(
          absl::StrCat(path, ".sigma"),
          absl::StrCat(path, " on ", pr.parameter(),
                       ": value = ", s.prior_value, ", sigma = ", s.prior_sigma,
                       " must be finite with sigma > 0"));
    }
  }
  if (o.has_default_sigma_mm()) out.default_sigma_mm = o.default_sigma_mm();
  absl::StatusOr<calibration::LossKind> loss = FromProto(o.loss());
  if (!loss.ok()) return loss.status();
  out.loss = *loss;
  if (o.has_loss_scale()) out.loss_scale = o.loss_scale();
  if (o.has_outlier_threshold()) out.outlier_threshold = o.outlier_threshold();
  if (o.has_holdout_folds()) out.holdout_folds = o.holdout_folds();
  if (o.has_holdout_seed()) out.holdout_seed = o.holdout_seed();
  if (o.has_max_iterations()) out.max_iterations = o.max_iterations();
  if (o.has_solver_tolerance()) out.solver_tolerance = o.solver_tolerance();
  if (absl::Status s = out.Validate(); !s.ok()) {
    return WithFieldPrefix(s, "options");
  }
  return out;
}

absl::StatusOr<std::vector<calibration::Sample>> SamplesFromRequest(
    const v1::CreateCalibrationJobRequest& request) {
  const bool has_csv = !request.samples_csv().empty();
  if (has_csv == (request.samples_size() > 0)) {
    return InvalidField("samples",
                        "give the samples either as samples or as "
                        "samples_csv, exactly one of them");
  }
  if (has_csv) {
    absl::StatusOr<std::vector<calibration::Sample>> s =
        calibration::ParseSamplesCsv(request.samples_csv(), "samples_csv");
    if (!s.ok()) return InvalidField("samples_csv", s.status().message());
    return s;
  }
  std::vector<calibration::Sample> out;
  out.reserve(static_cast<size_t>(request.samples_size()));
  for (int i = 0; i < request.samples_size(); ++i) {
    const v1::CalibrationSample& in = request.samples(i);
    const std::string path = absl::StrCat("samples[", i, "]");
    for (const auto& [v, name] :
         {std::pair<double, const char*>{in.theta1_rad(), "theta1_rad"},
          {in.theta4_rad(), "theta4_rad"},
          {in.x_mm(), "x_mm"},
          {in.y_mm(), "y_mm"},
          {in.sigma_mm(), "sigma_mm"}}) {
      if (absl::Status s = CheckFinite(v, absl::StrCat(path, ".", name));
          !s.ok()) {
        return s;
      }
    }
    if (in.sigma_mm() < 0.0) {
      return InvalidField(absl::StrCat(path, ".sigma_mm"),
                          absl::StrCat(path, ".sigma_mm = ", in.sigma_mm(),
                                       " must be >= 0 (0: the default sigma)"));
    }
    calibration::Sample s;
    s.joints = {in.theta1_rad(), in.theta4_rad()};
    s.measured = {in.x_mm(), in.y_mm()};
    s.sigma_mm = in.sigma_mm();
    out.push_back(s);
  }
  return out;
}

absl::StatusOr<int64_t> ParseJobName(absl::string_view name,
                                     absl::string_view field) {
  int64_t id = 0;
  if (!absl::StartsWith(name, kJobPrefix) ||
      !absl::SimpleAtoi(name.substr(sizeof(kJobPrefix) - 1), &id) || id < 1) {
    return InvalidField(field, absl::StrCat(field, " = '", name,
                                            "' is not 'calibrationJobs/<id>' "
                                            "with an id >= 1"));
  }
  return id;
}

std::string JobName(int64_t id) { return absl::StrCat(kJobPrefix, id); }

v1::CalibrationJob ToProto(const CalibrationJobInfo& job,
                           v1::CalibrationJobView view) {
  v1::CalibrationJob out;
  out.set_name(JobName(job.id));
  out.set_state(ToProto(job.state));
  out.set_label(job.label);
  out.set_sample_count(job.sample_count);
  out.set_start_geometry_version(job.start_geometry_version);
  *out.mutable_create_time() = UnixNsToTimestamp(job.create_unix_ns);
  if (job.start_unix_ns != 0) {
    *out.mutable_start_time() = UnixNsToTimestamp(job.start_unix_ns);
  }
  if (job.end_unix_ns != 0) {
    *out.mutable_end_time() = UnixNsToTimestamp(job.end_unix_ns);
  }
  if (job.state != CalibrationJobState::kQueued) {
    v1::CalibrationProgress* p = out.mutable_progress();
    p->set_stage(ToProto(job.progress.stage));
    p->set_iteration(job.progress.iteration);
    p->set_cost(job.progress.cost);
    p->set_fold(job.progress.fold);
    p->set_folds(job.progress.folds);
    p->set_fraction_done(job.progress.fraction_done);
  }
  if (!job.error.ok()) *out.mutable_error() = ToRpcStatus(job.error);
  if (job.result != nullptr)
    FillResult(*job.result, view, out.mutable_result());
  return out;
}

}  // namespace d2delta::server::internal
