// The calibration service adapter: lease and motion checks, conversion, and
// GeometryVersions (versioned, atomic, self-tested apply and rollback).

#include "absl/strings/str_cat.h"
#include "absl/time/time.h"
#include "calibration_convert.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/services.h"
#include "d2delta/server/status_mapping.h"
#include "pagination.h"
#include "request_id.h"
#include "unary.h"

namespace d2delta::server {
namespace {

v1::CalibrationVersion ToProto(const GeometryVersion& v, int current) {
  v1::CalibrationVersion out;
  out.set_version(v.version);
  out.set_source(v.source);
  out.mutable_apply_time()->set_seconds(v.applied_unix_s);
  *out.mutable_geometry() = server::ToProto(v.spec);
  out.set_current(v.version == current);
  return out;
}

// A new geometry may go live only while no motion runs (a running motion
// keeps the geometry it was planned with, but the next one must not start
// from a pose measured with the old one mid-way).
absl::Status CheckNotMoving(MotionRuntime& rt) {
  const core::ControllerState s = rt.controller().Snapshot().state;
  if (s == core::ControllerState::kMoving ||
      s == core::ControllerState::kStopping) {
    return util::Error(
        absl::FailedPreconditionError(absl::StrCat(
            "the robot is ", core::ToString(s),
            ": a calibration takes effect only while it is not moving")),
        util::kReasonChangeUnderMotion,
        {{util::kMetaState, core::ToString(s)}});
  }
  return absl::OkStatus();
}

// The robot must be inside the new geometry's joint limits: otherwise the
// very next setpoint (the hold at the measured pose) would be outside them,
// and no motion could start from there. Found by the fuzzer (d2fuzz).
absl::Status CheckPoseInside(MotionRuntime& rt,
                             const core::GeometrySpec& spec) {
  const core::ControllerSnapshot s = rt.controller().Snapshot();
  if (!s.feedback_valid) return absl::OkStatus();  // nothing measured yet
  const struct {
    const char* name;
    double q, lo, hi;
  } joints[] = {{"theta1", s.measured.theta1_rad, spec.limits.theta1_min_rad,
                 spec.limits.theta1_max_rad},
                {"theta4", s.measured.theta4_rad, spec.limits.theta4_min_rad,
                 spec.limits.theta4_max_rad}};
  for (const auto& j : joints) {
    if (j.q < j.lo || j.q > j.hi) {
      return util::Error(
          absl::FailedPreconditionError(
              absl::StrCat("the robot's ", j.name, " = ", j.q,
                           " rad is outside the new geometry's limits [", j.lo,
                           ", ", j.hi, "] rad: move it inside them first")),
          util::kReasonCalibrationNotApplicable,
          {{util::kMetaValue, absl::StrCat(j.q)},
           {util::kMetaLimit, absl::StrCat("[", j.lo, ", ", j.hi, "]")}});
    }
  }
  return absl::OkStatus();
}

// The calibrated geometry of a succeeded job whose verdict is OK, and the
// source text of the version it becomes.
absl::StatusOr<std::pair<core::GeometrySpec, std::string>> FittedGeometry(
    const CalibrationJobs& jobs, const std::string& name) {
  absl::StatusOr<int64_t> id = internal::ParseJobName(name, "job");
  if (!id.ok()) return id.status();
  absl::StatusOr<CalibrationJobInfo> job = jobs.Get(*id);
  if (!job.ok()) {  // in ApplyCalibrationRequest the job's field is "job"
    return util::WithErrorInfo(job.status(), util::ErrorReason(job.status()),
                               "job");
  }
  if (job->state != CalibrationJobState::kSucceeded) {
    return util::Error(absl::FailedPreconditionError(absl::StrCat(
                           name, " is ", ToString(job->state),
                           ": only a succeeded job's result can be applied")),
                       util::kReasonCalibrationNotApplicable,
                       {{util::kMetaState, ToString(job->state)}}, "job");
  }
  const calibration::CalibrationReport& r = job->result->report;
  if (r.verdict != calibration::Verdict::kOk) {
    return util::Error(
        absl::FailedPreconditionError(absl::StrCat(
            name, " has the verdict ", calibration::ToString(r.verdict),
            ": only a result with the verdict ok can be applied")),
        util::kReasonCalibrationNotApplicable,
        {{"verdict", calibration::ToString(r.verdict)}}, "job");
  }
  std::string source = absl::StrCat(name, ": ", r.sample_count,
                                    " samples, rms ", r.after.rms_mm, " mm");
  if (!job->label.empty()) absl::StrAppend(&source, " (", job->label, ")");
  return std::make_pair(r.calibrated, source);
}

}  // namespace

grpc::ServerUnaryReactor* CalibrationServiceImpl::ApplyCalibration(
    grpc::CallbackServerContext* ctx,
    const v1::ApplyCalibrationRequest* request,
    v1::ApplyCalibrationResponse* response) {
  return internal::UnaryOnce(
      ctx, sc_, "ApplyCalibration", *request, response, /*persisted=*/true,
      [&]() -> absl::Status {
        MotionRuntime& rt = *sc_.motion;
        if (absl::Status s = rt.leases().Check(request->lease_id()); !s.ok())
          return s;
        if (absl::Status s = CheckNotMoving(rt); !s.ok()) return s;
        absl::StatusOr<core::GeometrySpec> spec;
        std::string source = request->source();
        if (!request->job().empty()) {
          if (request->has_geometry()) {
            return InvalidField("geometry",
                                "give either geometry or job, not both");
          }
          absl::StatusOr<std::pair<core::GeometrySpec, std::string>> fitted =
              FittedGeometry(*jobs_, request->job());
          if (!fitted.ok()) return fitted.status();
          spec = fitted->first;
          if (source.empty()) source = fitted->second;
        } else {
          spec =
              MergeGeometry(request->geometry(),
                            sc_.settings->nominal_geometry.spec(), "geometry");
        }
        if (!spec.ok()) return spec.status();
        if (absl::Status s = CheckPoseInside(rt, *spec); !s.ok()) return s;
        absl::StatusOr<GeometryVersion> v = versions_->Apply(
            *spec, source.empty() ? "ApplyCalibration" : source);
        if (!v.ok()) return WithFieldPrefix(v.status(), "geometry");
        *response->mutable_applied() = ToProto(*v, versions_->current());
        sc_.log->Info("calibration",
                      absl::StrCat("applied version=", v->version, " source=\"",
                                   v->source, "\""));
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::RollbackCalibration(
    grpc::CallbackServerContext* ctx,
    const v1::RollbackCalibrationRequest* request,
    v1::RollbackCalibrationResponse* response) {
  return internal::UnaryOnce(
      ctx, sc_, "RollbackCalibration", *request, response, /*persisted=*/true,
      [&]() -> absl::Status {
        MotionRuntime& rt = *sc_.motion;
        if (absl::Status s = rt.leases().Check(request->lease_id()); !s.ok())
          return s;
        if (absl::Status s = CheckNotMoving(rt); !s.ok()) return s;
        for (const GeometryVersion& old : versions_->List()) {
          if (old.version != request->version()) continue;
          if (absl::Status s = CheckPoseInside(rt, old.spec); !s.ok()) {
            return s;
          }
        }
        absl::StatusOr<GeometryVersion> v =
            versions_->Rollback(request->version());
        if (!v.ok()) return v.status();
        *response->mutable_applied() = ToProto(*v, versions_->current());
        sc_.log->Info("calibration", absl::StrCat("rolled back to version=",
                                                  request->version(),
                                                  " as version=", v->version));
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::ListCalibrations(
    grpc::CallbackServerContext* ctx,
    const v1::ListCalibrationsRequest* request,
    v1::ListCalibrationsResponse* response) {
  return internal::Unary(
      ctx, sc_, "ListCalibrations", *request, response, [&]() -> absl::Status {
        const int current = versions_->current();
        std::vector<GeometryVersion> versions = versions_->List();  // 0 first
        std::string next;
        if (absl::Status s = internal::TakePage(
                &versions,
                [](const GeometryVersion& v) {
                  return static_cast<uint64_t>(v.version);
                },
                /*descending=*/false, request->page_size(),
                request->page_token(), "calibrations", &next);
            !s.ok()) {
          return s;
        }
        for (const GeometryVersion& v : versions) {
          *response->add_versions() = ToProto(v, current);
        }
        response->set_next_page_token(next);
        return absl::OkStatus();
      });
}

}  // namespace d2delta::server
