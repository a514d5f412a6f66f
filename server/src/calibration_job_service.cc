// The calibration service's job methods: conversion and validation here,
// the fitting in CalibrationJobs (its own low-priority thread).

#include "absl/strings/str_cat.h"
#include "calibration_convert.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/services.h"
#include "d2delta/server/status_mapping.h"
#include "motion_convert.h"
#include "pagination.h"
#include "reactors.h"
#include "request_id.h"
#include "unary.h"

namespace d2delta::server {
namespace {

constexpr int64_t kDefaultWatchIntervalNs = 50'000'000;

// One WatchCalibrationJob call: the ticker writes the job whenever it has
// changed, the interval has passed and no write is in flight; the final
// state is written last (with the requested view), then the call ends.
class JobWatch final
    : public grpc::ServerWriteReactor<v1::WatchCalibrationJobResponse> {
 public:
  JobWatch(CalibrationJobs* jobs, internal::Ticker* ticker, int64_t id,
           int64_t interval_ns, v1::CalibrationJobView view,
           StreamBudget::Ticket ticket, const ServiceContext& sc,
           const grpc::CallbackServerContext* ctx)
      : jobs_(jobs),
        ticker_(ticker),
        id_(id),
        interval_ns_(interval_ns),
        view_(view),
        ticket_(std::move(ticket)),
        record_(ctx, sc, "WatchCalibrationJob") {
    ticker_->Add(this, [this](int64_t now_ns) { return Tick(now_ns); });
  }
  void OnWriteDone(bool ok) override {
    std::lock_guard<std::mutex> lock(mu_);
    in_flight_ = false;
    if (!ok) {
      EndLocked(grpc::Status::CANCELLED);
    } else if (final_written_) {
      EndLocked(grpc::Status::OK);
    }
  }
  void OnCancel() override {
    std::lock_guard<std::mutex> lock(mu_);
    cancelled_ = true;
    if (!in_flight_) EndLocked(grpc::Status::CANCELLED);
  }
  void OnDone() override {
    ticker_->Remove(this);
    delete this;
  }

 private:
  void EndLocked(const grpc::Status& status) {
    if (finished_) return;
    finished_ = true;
    record_.set_code(status);
    Finish(status);
  }

  bool Tick(int64_t now_ns) {
    std::lock_guard<std::mutex> lock(mu_);
    if (finished_ || cancelled_ || final_written_) return false;
    if (in_flight_ || now_ns < next_ns_) return true;
    absl::StatusOr<CalibrationJobInfo> job = jobs_->Get(id_);
    if (!job.ok()) {
      EndLocked(ToGrpcStatus(job.status()));
      return false;
    }
    if (job->revision == last_revision_) return true;
    last_revision_ = job->revision;
    next_ns_ = now_ns + interval_ns_;
    final_written_ = IsFinal(job->state);
    *message_.mutable_job() = internal::ToProto(
        *job, final_written_ ? view_ : v1::CALIBRATION_JOB_VIEW_BASIC);
    in_flight_ = true;
    StartWrite(&message_);
    return !final_written_;
  }

  CalibrationJobs* const jobs_;
  internal::Ticker* const ticker_;
  const int64_t id_;
  const int64_t interval_ns_;
  const v1::CalibrationJobView view_;
  std::mutex mu_;
  int64_t next_ns_ = 0;
  uint64_t last_revision_ = 0;
  bool in_flight_ = false, final_written_ = false, cancelled_ = false,
       finished_ = false;
  v1::WatchCalibrationJobResponse message_;
  StreamBudget::Ticket ticket_;
  internal::CallRecord record_;
};

// A watch refused before it starts (denied, bad request).
using RefuseWatch = internal::Refused<
    grpc::ServerWriteReactor<v1::WatchCalibrationJobResponse>>;

}  // namespace

grpc::ServerUnaryReactor* CalibrationServiceImpl::CreateCalibrationJob(
    grpc::CallbackServerContext* ctx,
    const v1::CreateCalibrationJobRequest* request,
    v1::CreateCalibrationJobResponse* response) {
  return internal::UnaryOnce(
      ctx, sc_, "CreateCalibrationJob", *request, response, /*persisted=*/false,
      [&]() -> absl::Status {
        absl::StatusOr<std::vector<calibration::Sample>> samples =
            internal::SamplesFromRequest(*request);
        if (!samples.ok()) return samples.status();
        // The fit starts from the geometry in use (its limits and modes
        // carry over into the result).
        const int version = versions_->current();
        absl::StatusOr<calibration::CalibrationOptions> options =
            internal::FromProto(request->options(),
                                sc_.geometry->Get()->spec());
        if (!options.ok()) return options.status();
        absl::StatusOr<CalibrationJobInfo> job =
            jobs_->Create(*std::move(samples), *std::move(options), version,
                          request->label());
        if (!job.ok()) return job.status();
        *response->mutable_job() =
            internal::ToProto(*job, v1::CALIBRATION_JOB_VIEW_BASIC);
        sc_.log->Info(
            "calibration",
            absl::StrCat("job ", job->id, " queued: ", job->sample_count,
                         " samples, label=\"", job->label, "\""));
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::GetCalibrationJob(
    grpc::CallbackServerContext* ctx,
    const v1::GetCalibrationJobRequest* request,
    v1::GetCalibrationJobResponse* response) {
  return internal::Unary(
      ctx, sc_, "GetCalibrationJob", *request, response, [&]() -> absl::Status {
        absl::StatusOr<int64_t> id =
            internal::ParseJobName(request->name(), "name");
        if (!id.ok()) return id.status();
        absl::StatusOr<CalibrationJobInfo> job = jobs_->Get(*id);
        if (!job.ok()) return job.status();
        *response->mutable_job() = internal::ToProto(*job, request->view());
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::ListCalibrationJobs(
    grpc::CallbackServerContext* ctx,
    const v1::ListCalibrationJobsRequest* request,
    v1::ListCalibrationJobsResponse* response) {
  return internal::Unary(
      ctx, sc_, "ListCalibrationJobs", *request, response,
      [&]() -> absl::Status {
        std::vector<CalibrationJobInfo> jobs = jobs_->List();  // newest first
        std::string next;
        if (absl::Status s = internal::TakePage(
                &jobs,
                [](const CalibrationJobInfo& j) {
                  return static_cast<uint64_t>(j.id);
                },
                /*descending=*/true, request->page_size(),
                request->page_token(), "calibrationJobs", &next);
            !s.ok()) {
          return s;
        }
        for (const CalibrationJobInfo& job : jobs) {
          *response->add_jobs() =
              internal::ToProto(job, v1::CALIBRATION_JOB_VIEW_BASIC);
        }
        response->set_next_page_token(next);
        return absl::OkStatus();
      });
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::CancelCalibrationJob(
    grpc::CallbackServerContext* ctx,
    const v1::CancelCalibrationJobRequest* request,
    v1::CancelCalibrationJobResponse* response) {
  return internal::Unary(
      ctx, sc_, "CancelCalibrationJob", *request, response,
      [&]() -> absl::Status {
        absl::StatusOr<int64_t> id =
            internal::ParseJobName(request->name(), "name");
        if (!id.ok()) return id.status();
        absl::StatusOr<CalibrationJobInfo> job = jobs_->Cancel(*id);
        if (!job.ok()) return job.status();
        *response->mutable_job() =
            internal::ToProto(*job, v1::CALIBRATION_JOB_VIEW_BASIC);
        sc_.log->Info("calibration",
                      absl::StrCat("job ", *id, " cancel requested"));
        return absl::OkStatus();
      });
}

grpc::ServerWriteReactor<v1::WatchCalibrationJobResponse>*
CalibrationServiceImpl::WatchCalibrationJob(
    grpc::CallbackServerContext* ctx,
    const v1::WatchCalibrationJobRequest* request) {
  absl::StatusOr<internal::OpenedStream> opened =
      internal::OpenStream(ctx, sc_, "WatchCalibrationJob");
  if (!opened.ok()) return new RefuseWatch(opened.status());
  absl::StatusOr<int64_t> id = internal::ParseJobName(request->name(), "name");
  if (!id.ok()) return new RefuseWatch(id.status());
  if (absl::Status s = jobs_->Get(*id).status(); !s.ok()) {
    return new RefuseWatch(s);
  }
  absl::StatusOr<int64_t> interval_ns = internal::IntervalNs(
      request->has_min_interval(), request->min_interval(),
      kDefaultWatchIntervalNs, 1'000'000, "min_interval", "1 ms");
  if (!interval_ns.ok()) return new RefuseWatch(interval_ns.status());
  return new JobWatch(jobs_, ticker_, *id, *interval_ns, request->view(),
                      std::move(opened->ticket), sc_, ctx);
}

}  // namespace d2delta::server
