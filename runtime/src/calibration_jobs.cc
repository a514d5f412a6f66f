#include "d2delta/runtime/calibration_jobs.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "d2delta/calibration/calibrate.h"
#include "d2delta/util/error_info.h"

namespace d2delta::runtime {
namespace {

// The worker yields to everything else on the machine (the control loop,
// the RPC threads): a fit is never urgent, a late setpoint is.
constexpr int kWorkerNice = 10;

void LowerThreadPriority() {
  const auto tid = static_cast<id_t>(syscall(SYS_gettid));
  (void)setpriority(PRIO_PROCESS, tid, kWorkerNice);  // best effort
}

}  // namespace

const char* ToString(CalibrationJobState state) {
  switch (state) {
    case CalibrationJobState::kQueued:
      return "queued";
    case CalibrationJobState::kRunning:
      return "running";
    case CalibrationJobState::kSucceeded:
      return "succeeded";
    case CalibrationJobState::kFailed:
      return "failed";
    case CalibrationJobState::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

CalibrationJobs::CalibrationJobs(CalibrationJobsOptions options)
    : options_(std::move(options)), worker_([this] { Run(); }) {}

CalibrationJobs::~CalibrationJobs() { Shutdown(); }

int64_t CalibrationJobs::Now() const {
  return options_.now_unix_ns ? options_.now_unix_ns()
                              : absl::ToUnixNanos(absl::Now());
}

absl::StatusOr<CalibrationJobInfo> CalibrationJobs::Create(
    std::vector<calibration::Sample> samples,
    calibration::CalibrationOptions options, int start_geometry_version,
    std::string label) {
  const int n = static_cast<int>(samples.size());
  if (n == 0 || n > options_.max_samples) {
    return util::WithErrorInfo(
        absl::InvalidArgumentError(absl::StrCat("samples: ", n,
                                                " samples; a job takes 1 to ",
                                                options_.max_samples)),
        util::kReasonInvalidValue, "samples");
  }
  std::lock_guard<std::mutex> lock(mu_);
  if (stopping_) {
    return util::WithErrorInfo(
        absl::UnavailableError("the server is shutting down"),
        util::kReasonShuttingDown);
  }
  if (static_cast<int>(queue_.size()) >= options_.max_queued) {
    return util::Error(
        absl::ResourceExhaustedError(absl::StrCat(
            queue_.size(), " calibration jobs are queued (at most ",
            options_.max_queued, "): wait for one to finish or cancel one")),
        util::kReasonResourceLimit,
        {{util::kMetaLimit, absl::StrCat(options_.max_queued)}});
  }
  auto job = std::make_unique<Job>();
  job->info.id = next_id_++;
  job->info.label = std::move(label);
  job->info.sample_count = n;
  job->info.start_geometry_version = start_geometry_version;
  job->info.create_unix_ns = Now();
  job->info.revision = 1;
  job->samples = std::move(samples);
  job->options = std::move(options);
  const CalibrationJobInfo info = job->info;
  queue_.push_back(info.id);
  jobs_[info.id] = std::move(job);
  wake_.notify_all();
  return info;
}

absl::StatusOr<CalibrationJobInfo> CalibrationJobs::Get(int64_t id) const {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = jobs_.find(id);
  if (it == jobs_.end()) {
    return util::Error(
        absl::NotFoundError(absl::StrCat(
            "calibration job ", id,
            " does not exist (or finished long ago and was forgotten)")),
        util::kReasonUnknownId, {{util::kMetaValue, absl::StrCat(id)}}, "name");
  }
  return it->second->info;
}

std::vector<CalibrationJobInfo> CalibrationJobs::List() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<CalibrationJobInfo> out;
  for (auto it = jobs_.rbegin(); it != jobs_.rend(); ++it) {
    out.push_back(it->second->info);
  }
  return out;
}

absl::StatusOr<CalibrationJobInfo> CalibrationJobs::Cancel(int64_t id) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    const auto it = jobs_.find(id);
    if (it != jobs_.end()) {
      Job* job = it->second.get();
      if (job->info.state == CalibrationJobState::kQueued) {
        queue_.erase(std::remove(queue_.begin(), queue_.end(), id),
                     queue_.end());
        job->info.state = CalibrationJobState::kCancelled;
        job->info.error = absl::CancelledError("cancelled before it started");
        job->info.end_unix_ns = Now();
        ++job->info.revision;
        job->samples.clear();
        DropOldFinished();
      } else if (job->info.state == CalibrationJobState::kRunning) {
        job->cancel = true;
      }
    }
  }
  return Get(id);
}

void CalibrationJobs::Shutdown() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ && !worker_.joinable()) return;
    stopping_ = true;
    for (const int64_t id : queue_) {
      Job* job = jobs_[id].get();
      job->info.state = CalibrationJobState::kCancelled;
      job->info.error = absl::CancelledError("the server shut down");
      job->info.end_unix_ns = Now();
      ++job->info.revision;
    }
    queue_.clear();
    for (auto& [id, job] : jobs_) {
      if (job->info.state == CalibrationJobState::kRunning) job->cancel = true;
    }
    wake_.notify_all();
  }
  if (worker_.joinable()) worker_.join();
}

void CalibrationJobs::Run() {
  LowerThreadPriority();
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (stopping_) return;
    Job* job = jobs_[queue_.front()].get();
    queue_.pop_front();
    job->info.state = CalibrationJobState::kRunning;
    job->info.start_unix_ns = Now();
    ++job->info.revision;
    lock.unlock();
    Execute(job);  // the job stays in jobs_ until Finish drops old ones
    lock.lock();
  }
}

void CalibrationJobs::Execute(Job* job) {
  // Only this thread writes samples and options of a running job.
  const calibration::ProgressCallback progress =
      [this, job](const calibration::CalibrationProgress& p) {
        std::lock_guard<std::mutex> lock(mu_);
        job->info.progress = p;
        ++job->info.revision;
        return !job->cancel;
      };
  absl::StatusOr<calibration::CalibrationReport> report =
      calibration::Calibrate(job->samples, job->options, progress);
  if (!report.ok()) {
    Finish(job,
           report.status().code() == absl::StatusCode::kCancelled
               ? CalibrationJobState::kCancelled
               : CalibrationJobState::kFailed,
           report.status(), nullptr);
    return;
  }
  auto result = std::make_shared<CalibrationJobResult>();
  result->text = calibration::ReportToText(*report);
  result->json = calibration::ReportToJson(*report);
  result->report = *std::move(report);
  Finish(job, CalibrationJobState::kSucceeded, absl::OkStatus(),
         std::move(result));
}

void CalibrationJobs::Finish(
    Job* job, CalibrationJobState state, absl::Status error,
    std::shared_ptr<const CalibrationJobResult> result) {
  std::lock_guard<std::mutex> lock(mu_);
  job->info.state = state;
  job->info.error = std::move(error);
  job->info.result = std::move(result);
  job->info.end_unix_ns = Now();
  ++job->info.revision;
  job->samples.clear();
  job->samples.shrink_to_fit();
  // In the same critical section: whoever sees this job final also sees
  // the oldest finished ones gone. (`job` itself is the newest finished.)
  DropOldFinished();
}

void CalibrationJobs::DropOldFinished() {
  int finished = 0;
  for (auto it = jobs_.rbegin(); it != jobs_.rend(); ++it) {
    if (IsFinal(it->second->info.state)) ++finished;
  }
  for (auto it = jobs_.begin();
       it != jobs_.end() && finished > options_.max_finished;) {
    if (IsFinal(it->second->info.state)) {
      it = jobs_.erase(it);
      --finished;
    } else {
      ++it;
    }
  }
}

}  // namespace d2delta::runtime
