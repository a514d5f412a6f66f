// CalibrationJobs without gRPC: a job fits synthetic samples of a known
// robot (made with core's FK, independent of the fit's model) and finds it
// within its reported uncertainty; jobs run in order; the queue limit,
// cancellation (queued and running), forgetting old jobs and shutdown.

#include "d2delta/runtime/calibration_jobs.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "d2delta/util/error_info.h"
#include "tests/calibration/calib_test_util.h"

namespace d2delta::runtime {
namespace {

using calibration::Parameter;
using calibration::testing::Random;

template <typename Pred>
bool WaitFor(Pred pred, int ms = 20000) {
  for (int i = 0; i < ms; ++i) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return pred();
}

struct Data {
  core::GeometrySpec truth;
  std::vector<calibration::Sample> samples;
};

Data Synthetic(int count, uint64_t seed = 3) {
  Random rng(seed);
  Data d;
  d.truth = calibration::testing::PerturbedRobot(&rng);
  d.samples = calibration::testing::SyntheticSamples(
      d.truth, calibration::DeviceFrame(), count, 0.05, &rng);
  return d;
}

CalibrationJobInfo WaitFinal(const CalibrationJobs& jobs, int64_t id) {
  CalibrationJobInfo info;
  EXPECT_TRUE(WaitFor([&] {
    info = jobs.Get(id).value();
    return IsFinal(info.state);
  }));
  return info;
}

TEST(CalibrationJobsTest, AJobFindsTheTrueRobotWithinItsUncertainty) {
  CalibrationJobs jobs;
  const Data d = Synthetic(30);
  absl::StatusOr<CalibrationJobInfo> created =
      jobs.Create(d.samples, calibration::CalibrationOptions(), 0, "synthetic");
  ASSERT_TRUE(created.ok()) << created.status();
  EXPECT_EQ(created->id, 1);
  EXPECT_EQ(created->sample_count, 30);
  EXPECT_GT(created->create_unix_ns, 0);
  const CalibrationJobInfo done = WaitFinal(jobs, created->id);
  ASSERT_EQ(done.state, CalibrationJobState::kSucceeded) << done.error;
  ASSERT_NE(done.result, nullptr);
  EXPECT_GT(done.revision, created->revision + 2);  // start, progress, end
  EXPECT_GE(done.end_unix_ns, done.start_unix_ns);
  EXPECT_EQ(done.progress.fraction_done, 1.0);
  const calibration::CalibrationReport& r = done.result->report;
  EXPECT_EQ(r.verdict, calibration::Verdict::kOk);
  const calibration::ParameterVector truth =
      calibration::ToVector(d.truth, calibration::DeviceFrame());
  for (const Parameter p :
       {Parameter::kL1, Parameter::kL2, Parameter::kL3, Parameter::kL4,
        Parameter::kL5, Parameter::kTheta1Offset, Parameter::kTheta4Offset}) {
    const calibration::ParameterEstimate& e = r.estimate(p);
    ASSERT_TRUE(std::isfinite(e.std_dev));
    // 5 sigma: a fixed seed, far from a lucky bound (the calibration tests
    // check the 2- and 3-sigma rates over 200 seeds).
    EXPECT_NEAR(e.value, truth[calibration::Index(p)], 5.0 * e.std_dev)
        << calibration::ParameterName(p);
  }
  EXPECT_NE(done.result->text.find("Verdict: OK"), std::string::npos);
  EXPECT_EQ(done.result->json.front(), '{');
}

TEST(CalibrationJobsTest, JobsRunInOrderAndTheQueueIsBounded) {
  CalibrationJobsOptions o;
  o.max_queued = 2;
  CalibrationJobs jobs(o);
  const Data big = Synthetic(10000);
  calibration::CalibrationOptions slow;
  slow.holdout_folds = 10;
  // The first one starts running, two wait, the fourth is refused.
  const int64_t a = jobs.Create(big.samples, slow, 0, "a").value().id;
  ASSERT_TRUE(WaitFor(
      [&] { return jobs.Get(a)->state != CalibrationJobState::kQueued; }));
  const int64_t b = jobs.Create(big.samples, slow, 0, "b").value().id;
  const int64_t c = jobs.Create(big.samples, slow, 0, "c").value().id;
  absl::StatusOr<CalibrationJobInfo> refused =
      jobs.Create(big.samples, slow, 0, "d");
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(util::ErrorReason(refused.status()), util::kReasonResourceLimit);
  EXPECT_NE(refused.status().message().find("at most 2"), std::string::npos);
  // Cancelling a queued job ends it at once and frees its place.
  const CalibrationJobInfo cb = jobs.Cancel(b).value();
  EXPECT_EQ(cb.state, CalibrationJobState::kCancelled);
  EXPECT_EQ(cb.error.code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(cb.start_unix_ns, 0);
  EXPECT_TRUE(jobs.Create(Synthetic(30).samples,
                          calibration::CalibrationOptions(), 0, "e")
                  .ok());
  // Newest first.
  const std::vector<CalibrationJobInfo> list = jobs.List();
  ASSERT_EQ(list.size(), 4u);
  EXPECT_EQ(list.front().label, "e");
  EXPECT_EQ(list.back().label, "a");
  const CalibrationJobInfo fa = WaitFinal(jobs, a);
  const CalibrationJobInfo fc = WaitFinal(jobs, c);
  EXPECT_EQ(fa.state, CalibrationJobState::kSucceeded);
  EXPECT_EQ(fc.state, CalibrationJobState::kSucceeded);
  EXPECT_LE(fa.end_unix_ns, fc.start_unix_ns);  // one at a time, in order
}

TEST(CalibrationJobsTest, CancellingARunningJobStopsItsFit) {
  CalibrationJobs jobs;
  calibration::CalibrationOptions slow;
  slow.holdout_folds = 10;
  const int64_t id =
      jobs.Create(Synthetic(10000).samples, slow, 0, "").value().id;
  ASSERT_TRUE(WaitFor(
      [&] { return jobs.Get(id)->state == CalibrationJobState::kRunning; }));
  ASSERT_TRUE(jobs.Cancel(id).ok());
  const CalibrationJobInfo done = WaitFinal(jobs, id);
  EXPECT_EQ(done.state, CalibrationJobState::kCancelled);
  EXPECT_NE(done.error.message().find("cancelled during the"),
            std::string::npos)
      << done.error;
  EXPECT_EQ(done.result, nullptr);
  // Cancelling again changes nothing.
  EXPECT_EQ(jobs.Cancel(id)->revision, done.revision);
  EXPECT_EQ(jobs.Cancel(99).status().code(), absl::StatusCode::kNotFound);
}

TEST(CalibrationJobsTest, OldFinishedJobsAreForgotten) {
  CalibrationJobsOptions o;
  o.max_finished = 2;
  CalibrationJobs jobs(o);
  const Data d = Synthetic(20);
  int64_t last = 0;
  for (int i = 0; i < 3; ++i) {
    last = jobs.Create(d.samples, calibration::CalibrationOptions(), 0, "")
               .value()
               .id;
    WaitFinal(jobs, last);
  }
  EXPECT_EQ(jobs.Get(1).status().code(), absl::StatusCode::kNotFound);
  EXPECT_TRUE(jobs.Get(2).ok());
  EXPECT_TRUE(jobs.Get(last).ok());
}

TEST(CalibrationJobsTest, BadRequestsAndShutdown) {
  CalibrationJobsOptions o;
  o.max_samples = 50;
  CalibrationJobs jobs(o);
  absl::StatusOr<CalibrationJobInfo> r =
      jobs.Create({}, calibration::CalibrationOptions(), 0, "");
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  r = jobs.Create(Synthetic(51).samples, calibration::CalibrationOptions(), 0,
                  "");
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("1 to 50"), std::string::npos);
  // A bad sample fails the job, with the sample named.
  std::vector<calibration::Sample> bad = Synthetic(10).samples;
  // A value the fit refuses (checked on the worker, not by Create).
  bad[4].measured.x_mm = std::nan("");
  const int64_t id =
      jobs.Create(bad, calibration::CalibrationOptions(), 0, "").value().id;
  const CalibrationJobInfo failed = WaitFinal(jobs, id);
  EXPECT_EQ(failed.state, CalibrationJobState::kFailed);
  EXPECT_EQ(failed.error.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(failed.error.message().find("sample 4"), std::string::npos)
      << failed.error;
  // Shutdown: queued jobs end cancelled, new ones are refused.
  calibration::CalibrationOptions slow;
  slow.holdout_folds = 10;
  const int64_t a = jobs.Create(Synthetic(50).samples, slow, 0, "").value().id;
  const int64_t b = jobs.Create(Synthetic(50).samples, slow, 0, "").value().id;
  jobs.Shutdown();
  EXPECT_TRUE(IsFinal(jobs.Get(a)->state));
  EXPECT_TRUE(IsFinal(jobs.Get(b)->state));
  EXPECT_EQ(jobs.Create(Synthetic(5).samples, calibration::CalibrationOptions(),
                        0, "")
                .status()
                .code(),
            absl::StatusCode::kUnavailable);
}

}  // namespace
}  // namespace d2delta::runtime
