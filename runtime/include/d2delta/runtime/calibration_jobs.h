#ifndef D2DELTA_RUNTIME_CALIBRATION_JOBS_H_
#define D2DELTA_RUNTIME_CALIBRATION_JOBS_H_

/// @file
/// Calibration fits as background jobs (no gRPC here). One worker thread
/// runs the jobs one at a time in the order they were created, so a fit
/// never competes with another for the CPU the control loop shares; every
/// change (start, progress, end) bumps the job's revision, which watchers
/// poll. Jobs live in memory: every queued and running one and the newest
/// finished ones are kept (docs/calibration.md).

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "d2delta/calibration/options.h"
#include "d2delta/calibration/progress.h"
#include "d2delta/calibration/report.h"
#include "d2delta/calibration/samples.h"

namespace d2delta::runtime {

enum class CalibrationJobState {
  kQueued,
  kRunning,
  kSucceeded,  ///< The fit ran (its verdict says whether it is usable).
  kFailed,     ///< Calibrate returned an error.
  kCancelled,
};
const char* ToString(CalibrationJobState state);
inline bool IsFinal(CalibrationJobState s) {
  return s != CalibrationJobState::kQueued &&
         s != CalibrationJobState::kRunning;
}

/// The finished fit: the report and its two printed forms.
struct CalibrationJobResult {
  calibration::CalibrationReport report;
  std::string text;
  std::string json;
};

/// A copy of one job's state.
struct CalibrationJobInfo {
  int64_t id = 0;
  CalibrationJobState state = CalibrationJobState::kQueued;
  std::string label;
  int sample_count = 0;
  int start_geometry_version = 0;
  int64_t create_unix_ns = 0;
  int64_t start_unix_ns = 0;  ///< 0 until it runs.
  int64_t end_unix_ns = 0;    ///< 0 until it ends.
  calibration::CalibrationProgress progress;
  absl::Status error;                                  ///< kFailed, kCancelled.
  std::shared_ptr<const CalibrationJobResult> result;  ///< kSucceeded.
  /// Increases at every change of the job.
  uint64_t revision = 0;
};

struct CalibrationJobsOptions {
  int max_queued = 8;       ///< Queued jobs beyond which Create refuses.
  int max_finished = 32;    ///< Finished jobs kept (the oldest are dropped).
  int max_samples = 10000;  ///< Per job.
  /// Wall clock for the time stamps (Unix ns); default absl::Now().
  std::function<int64_t()> now_unix_ns;
};

class CalibrationJobs {
 public:
  explicit CalibrationJobs(CalibrationJobsOptions options = {});
  /// Cancels the queued and running jobs and joins the worker.
  ~CalibrationJobs();
  CalibrationJobs(const CalibrationJobs&) = delete;
  CalibrationJobs& operator=(const CalibrationJobs&) = delete;

  /// Queues a fit. `options` must already be valid (Validate()).
  /// @return INVALID_ARGUMENT for no samples or more than max_samples
  ///   (field "samples"); RESOURCE_EXHAUSTED when max_queued jobs wait;
  ///   UNAVAILABLE after Shutdown().
  absl::StatusOr<CalibrationJobInfo> Create(
      std::vector<calibration::Sample> samples,
      calibration::CalibrationOptions options, int start_geometry_version,
      std::string label);
  /// @return NOT_FOUND for an id never given or already dropped.
  absl::StatusOr<CalibrationJobInfo> Get(int64_t id) const;
  /// Newest first.
  std::vector<CalibrationJobInfo> List() const;
  /// A queued job ends cancelled at once; a running one at its fit's next
  /// iteration (the returned copy may still say kRunning). A finished job
  /// is returned unchanged. @return NOT_FOUND as Get.
  absl::StatusOr<CalibrationJobInfo> Cancel(int64_t id);
  /// Cancels everything and stops the worker; Create fails afterwards.
  void Shutdown();

 private:
  struct Job {
    CalibrationJobInfo info;
    std::vector<calibration::Sample> samples;
    calibration::CalibrationOptions options;
    bool cancel = false;
  };
  void Run();
  void Execute(Job* job);
  void Finish(Job* job, CalibrationJobState state, absl::Status error,
              std::shared_ptr<const CalibrationJobResult> result);
  void DropOldFinished();
  int64_t Now() const;

  const CalibrationJobsOptions options_;
  mutable std::mutex mu_;
  std::condition_variable wake_;
  std::map<int64_t, std::unique_ptr<Job>> jobs_;
  std::deque<int64_t> queue_;
  int64_t next_id_ = 1;
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace d2delta::runtime

#endif  // D2DELTA_RUNTIME_CALIBRATION_JOBS_H_
