// Calibration through the server. Applying: versioned files in the state
// directory, every later call uses the new geometry (FK compared with the
// core on that geometry), refused while moving or without the lease,
// invalid geometries named, rollback, and a restart keeps the applied one.
// Jobs: samples of a known robot (core FK) uploaded as CSV or messages, the
// progress stream, the result near the truth, apply from the job, errors
// naming the field, cancellation; the result is the report's one schema
// (d2calib's file is its JSON), and a fit without redundancy is not applied.

#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include "d2delta/calibration/result_json.h"
#include "d2delta/calibration/samples.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/server.h"
#include "d2delta/v1/calibration_service.grpc.pb.h"
#include "d2delta/v1/kinematics_service.grpc.pb.h"
#include "d2delta/v1/motion_service.grpc.pb.h"
#include "tests/calibration/calib_test_util.h"

namespace d2delta::server {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

class CalibrationServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // One directory per test and process: ctest runs tests in parallel.
    dir_ =
        (fs::temp_directory_path() /
         ("d2delta-calibration-" +
          std::string(
              ::testing::UnitTest::GetInstance()->current_test_info()->name()) +
          "-" + std::to_string(::getpid())))
            .string();
    fs::remove_all(dir_);
    Start();
  }
  void TearDown() override {
    server_.reset();
    fs::remove_all(dir_);
  }

  void Start() {
    server_.reset();
    config::v1::ServerConfig config;
    ConfigOverrides o;
    o.listen_address = "127.0.0.1:0";
    o.state_dir = dir_;
    ServerSettings settings = ResolveSettings(config, o, "test").value();
    server_ = Server::Start(settings, &log_).value();
    auto ch = grpc::CreateChannel(server_->address(),
                                  grpc::InsecureChannelCredentials());
    cal_ = v1::CalibrationService::NewStub(ch);
    kin_ = v1::KinematicsService::NewStub(ch);
    motion_ = v1::MotionService::NewStub(ch);
  }

  std::string Lease() {
    grpc::ClientContext ctx;
    v1::AcquireLeaseRequest req;
    req.set_holder("calibration-test");
    req.mutable_ttl()->set_seconds(10);
    v1::AcquireLeaseResponse resp;
    EXPECT_TRUE(motion_->AcquireLease(&ctx, req, &resp).ok());
    return resp.lease().lease_id();
  }

  grpc::Status Apply(const std::string& lease, double l2_mm,
                     v1::ApplyCalibrationResponse* resp) {
    grpc::ClientContext ctx;
    v1::ApplyCalibrationRequest req;
    req.set_lease_id(lease);
    req.mutable_geometry()->set_l2_mm(l2_mm);
    req.set_source("test fit");
    return cal_->ApplyCalibration(&ctx, req, resp);
  }

  grpc::Status CreateJob(const v1::CreateCalibrationJobRequest& req,
                         v1::CalibrationJob* job) {
    grpc::ClientContext ctx;
    v1::CreateCalibrationJobResponse resp;
    const grpc::Status s = cal_->CreateCalibrationJob(&ctx, req, &resp);
    *job = resp.job();
    return s;
  }

  // Every message of a watch, to the end of the call.
  std::vector<v1::CalibrationJob> Watch(const std::string& name,
                                        grpc::Status* status) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() +
                     std::chrono::seconds(60));
    v1::WatchCalibrationJobRequest req;
    req.set_name(name);
    req.mutable_min_interval()->set_nanos(1'000'000);
    req.set_view(v1::CALIBRATION_JOB_VIEW_FULL);
    auto reader = cal_->WatchCalibrationJob(&ctx, req);
    std::vector<v1::CalibrationJob> out;
    v1::WatchCalibrationJobResponse m;
    while (reader->Read(&m)) out.push_back(m.job());
    *status = reader->Finish();
    return out;
  }

  grpc::Status ApplyJob(const std::string& lease, const std::string& job,
                        v1::ApplyCalibrationResponse* resp) {
    grpc::ClientContext ctx;
    v1::ApplyCalibrationRequest req;
    req.set_lease_id(lease);
    req.set_job(job);
    return cal_->ApplyCalibration(&ctx, req, resp);
  }

  core::ToolPoint ServerFk(double t1, double t4) {
    grpc::ClientContext ctx;
    v1::ForwardKinematicsRequest req;
    req.mutable_joints()->set_theta1_rad(t1);
    req.mutable_joints()->set_theta4_rad(t4);
    v1::ForwardKinematicsResponse resp;
    EXPECT_TRUE(kin_->ForwardKinematics(&ctx, req, &resp).ok());
    return {resp.configuration().tool().x_mm(),
            resp.configuration().tool().y_mm()};
  }

  static core::ToolPoint CoreFk(double l2_mm, double t1, double t4) {
    core::GeometrySpec spec;
    spec.l2_mm = l2_mm;
    const core::RobotGeometry g = core::RobotGeometry::Create(spec).value();
    return core::ForwardKinematics(g, {t1, t4}).value().tool;
  }

  std::string dir_;
  Logger log_{LogLevel::kWarning};
  std::unique_ptr<Server> server_;
  std::unique_ptr<v1::CalibrationService::Stub> cal_;
  std::unique_ptr<v1::KinematicsService::Stub> kin_;
  std::unique_ptr<v1::MotionService::Stub> motion_;
};

TEST_F(CalibrationServiceTest, ApplyIsVersionedAndEveryLaterCallUsesIt) {
  const std::string lease = Lease();
  const double nominal_l2 = core::GeometrySpec().l2_mm;
  v1::ApplyCalibrationResponse r;
  ASSERT_TRUE(Apply(lease, nominal_l2 + 0.8, &r).ok());
  EXPECT_EQ(r.applied().version(), 1);
  EXPECT_TRUE(r.applied().current());
  const core::ToolPoint fk = ServerFk(0.2, -0.1);
  const core::ToolPoint truth = CoreFk(nominal_l2 + 0.8, 0.2, -0.1);
  EXPECT_NEAR(fk.x_mm, truth.x_mm, 1e-9);
  EXPECT_NEAR(fk.y_mm, truth.y_mm, 1e-9);
  EXPECT_TRUE(fs::exists(dir_ + "/geometry.json"));
  EXPECT_TRUE(fs::exists(dir_ + "/calibrations/v0001.json"));
  EXPECT_FALSE(fs::exists(dir_ + "/geometry.json.tmp"));

  // Rollback to the nominal geometry is a new version, and FK follows.
  grpc::ClientContext ctx;
  v1::RollbackCalibrationRequest rb;
  rb.set_lease_id(lease);
  rb.set_version(0);
  v1::RollbackCalibrationResponse rr;
  ASSERT_TRUE(cal_->RollbackCalibration(&ctx, rb, &rr).ok());
  EXPECT_EQ(rr.applied().version(), 2);
  const core::ToolPoint back = ServerFk(0.2, -0.1);
  const core::ToolPoint nominal = CoreFk(nominal_l2, 0.2, -0.1);
  EXPECT_NEAR(back.x_mm, nominal.x_mm, 1e-9);
  EXPECT_NEAR(back.y_mm, nominal.y_mm, 1e-9);

  // Roll forward to v1 again, then restart: the server comes up with it.
  grpc::ClientContext ctx2;
  rb.set_version(1);
  ASSERT_TRUE(cal_->RollbackCalibration(&ctx2, rb, &rr).ok());
  Start();
  const core::ToolPoint after_restart = ServerFk(0.2, -0.1);
  EXPECT_NEAR(after_restart.x_mm, truth.x_mm, 1e-9);
  grpc::ClientContext ctx3;
  v1::ListCalibrationsResponse list;
  ASSERT_TRUE(
      cal_->ListCalibrations(&ctx3, v1::ListCalibrationsRequest(), &list).ok());
  ASSERT_EQ(list.versions_size(), 4);  // nominal + 3 applied
  EXPECT_TRUE(list.versions(3).current());
  EXPECT_EQ(list.versions(3).source(), "rollback to v1");
}

TEST_F(CalibrationServiceTest, RefusedWithoutLeaseWhileMovingOrWhenInvalid) {
  v1::ApplyCalibrationResponse r;
  grpc::Status s = Apply("nope", 152.0, &r);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  const std::string lease = Lease();
  s = Apply(lease, -5.0, &r);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("l2_mm"));
  EXPECT_FALSE(fs::exists(dir_ + "/calibrations/v0001.json"));
  // While moving: a slow move (30 mm at 10 mm/s, 3 s), seen running before
  // the Apply and still running after it, so the Apply certainly came
  // while it ran (not decided by how fast this machine is).
  {
    grpc::ClientContext ctx;
    v1::EnableRequest req;
    req.set_lease_id(lease);
    v1::EnableResponse resp;
    ASSERT_TRUE(motion_->Enable(&ctx, req, &resp).ok());
  }
  uint64_t motion_id = 0;
  {
    grpc::ClientContext ctx;
    v1::MoveLinearRequest req;
    req.set_lease_id(lease);
    req.mutable_move()->mutable_target()->set_x_mm(30);
    req.mutable_move()->mutable_target()->set_y_mm(-155);
    req.mutable_limits()->set_tool_speed_mm_per_s(10);
    v1::MoveLinearResponse resp;
    ASSERT_TRUE(motion_->MoveLinear(&ctx, req, &resp).ok());
    motion_id = resp.motion().motion_id();
  }
  auto running = [&] {
    const core::ControllerSnapshot snap =
        server_->motion().controller().Snapshot();
    return snap.state == core::ControllerState::kMoving &&
           snap.active_motion_id == motion_id;
  };
  // The move returns once the loop has taken it; the snapshot that shows
  // it may come a cycle later (30 s: a hang fails, a slow machine not).
  for (int i = 0; i < 30000 && !running(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(running());
  s = Apply(lease, 152.0, &r);
  ASSERT_TRUE(running()) << "the motion ended before the Apply's answer";
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(s.error_message(), HasSubstr("not moving"));
  grpc::ClientContext ctx;
  v1::RollbackCalibrationRequest rb;
  rb.set_lease_id(lease);
  rb.set_version(7);
  v1::RollbackCalibrationResponse rr;
  const grpc::Status unknown = cal_->RollbackCalibration(&ctx, rb, &rr);
  EXPECT_NE(unknown.error_code(), grpc::StatusCode::OK);
}

TEST_F(CalibrationServiceTest, AJobFromCsvStreamsProgressAndItsResultGoesLive) {
  calibration::testing::Random rng(11);
  const core::GeometrySpec truth = calibration::testing::PerturbedRobot(&rng);
  const std::vector<calibration::Sample> samples =
      calibration::testing::SyntheticSamples(truth, calibration::DeviceFrame(),
                                             40, 0.05, &rng);
  // A long job first, so that ours is seen queued, then running, then done
  // (a fit of 40 samples alone may end before the watch starts).
  v1::CreateCalibrationJobRequest blocker;
  blocker.set_samples_csv(
      calibration::SamplesToCsv(calibration::testing::SyntheticSamples(
          truth, calibration::DeviceFrame(), 10000, 0.05, &rng)));
  blocker.mutable_options()->set_holdout_folds(10);
  v1::CalibrationJob job;
  ASSERT_TRUE(CreateJob(blocker, &job).ok());
  v1::CreateCalibrationJobRequest req;
  req.set_samples_csv(calibration::SamplesToCsv(samples));
  req.set_label("tracker 2026-12-13");
  ASSERT_TRUE(CreateJob(req, &job).ok());
  EXPECT_EQ(job.name(), "calibrationJobs/2");
  EXPECT_EQ(job.sample_count(), 40);
  EXPECT_EQ(job.start_geometry_version(), 0);

  grpc::Status status;
  const std::vector<v1::CalibrationJob> seen = Watch(job.name(), &status);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_GE(seen.size(), 2u);
  EXPECT_EQ(seen.front().state(), v1::CalibrationJob::STATE_QUEUED);
  for (size_t i = 0; i + 1 < seen.size(); ++i) {
    EXPECT_NE(seen[i].state(), v1::CalibrationJob::STATE_SUCCEEDED);
    EXPECT_TRUE(seen[i].result().report_text().empty());  // BASIC
    if (i > 0) {
      EXPECT_GE(seen[i].progress().fraction_done(),
                seen[i - 1].progress().fraction_done());
    }
  }
  const v1::CalibrationJob& done = seen.back();
  ASSERT_EQ(done.state(), v1::CalibrationJob::STATE_SUCCEEDED);
  EXPECT_EQ(done.progress().fraction_done(), 1.0);
  const v1::CalibrationResult& r = done.result();
  ASSERT_EQ(r.verdict(), v1::CalibrationResult::VERDICT_OK);
  EXPECT_THAT(r.report_text(), HasSubstr("Verdict: OK"));
  EXPECT_THAT(r.report_json(), HasSubstr("\"verdict\""));
  EXPECT_EQ(r.after().count(), 40);
  EXPECT_LT(r.after().rms_mm(), 0.2);
  EXPECT_GT(r.before().rms_mm(), r.after().rms_mm());
  // Each free parameter within 5 of its standard deviations of the truth.
  const calibration::ParameterVector t =
      calibration::ToVector(truth, calibration::DeviceFrame());
  int free = 0;
  for (const v1::CalibrationParameter& p : r.parameters()) {
    calibration::Parameter id;
    ASSERT_TRUE(calibration::ParameterFromName(p.name(), &id)) << p.name();
    if (!p.free()) continue;
    ++free;
    ASSERT_TRUE(p.has_std_dev()) << p.name();
    EXPECT_NEAR(p.value(), t[calibration::Index(id)], 5.0 * p.std_dev())
        << p.name();
  }
  EXPECT_EQ(free, 7);
  EXPECT_EQ(r.correlation_size(), 49);
  // One schema: report_json, the file d2calib writes, is this message's
  // JSON; the per-sample residuals come with the FULL view only.
  EXPECT_EQ(r.format(), calibration::kResultFormat);
  EXPECT_EQ(r.inputs().sample_count(), 40);
  EXPECT_EQ(r.statistics().residual_count(), 80);
  EXPECT_EQ(r.covariance().values_size(), 49);
  ASSERT_EQ(r.sample_residuals_size(), 40);
  v1::CalibrationResult file = r;
  file.clear_report_text();
  file.clear_report_json();
  EXPECT_EQ(calibration::ResultToJson(file), r.report_json());
  {
    grpc::ClientContext ctx;
    v1::GetCalibrationJobRequest get;
    get.set_name(job.name());
    v1::GetCalibrationJobResponse basic;
    ASSERT_TRUE(cal_->GetCalibrationJob(&ctx, get, &basic).ok());
    EXPECT_EQ(basic.job().result().sample_residuals_size(), 0);
    EXPECT_TRUE(basic.job().result().report_json().empty());
    EXPECT_EQ(basic.job().result().inputs().sample_count(), 40);
  }

  // Apply from the job: FK is the core's on the fitted geometry, and within
  // a tenth of a millimetre of the true robot's.
  const std::string lease = Lease();
  v1::ApplyCalibrationResponse applied;
  ASSERT_TRUE(ApplyJob(lease, job.name(), &applied).ok());
  EXPECT_EQ(applied.applied().version(), 1);
  EXPECT_THAT(applied.applied().source(), HasSubstr("calibrationJobs/2"));
  EXPECT_THAT(applied.applied().source(), HasSubstr("tracker 2026-12-13"));
  core::GeometrySpec fitted;
  fitted.l1_mm = r.calibrated_geometry().l1_mm();
  fitted.l2_mm = r.calibrated_geometry().l2_mm();
  fitted.l3_mm = r.calibrated_geometry().l3_mm();
  fitted.l4_mm = r.calibrated_geometry().l4_mm();
  fitted.l5_mm = r.calibrated_geometry().l5_mm();
  fitted.l6_mm = r.calibrated_geometry().l6_mm();
  fitted.theta1_offset_rad = r.calibrated_geometry().theta1_offset_rad();
  fitted.theta4_offset_rad = r.calibrated_geometry().theta4_offset_rad();
  const core::ToolPoint server = ServerFk(0.3, -0.2);
  const core::ToolPoint expected =
      core::ForwardKinematics(core::RobotGeometry::Create(fitted).value(),
                              {0.3, -0.2})
          .value()
          .tool;
  const core::ToolPoint real =
      core::ForwardKinematics(core::RobotGeometry::Create(truth).value(),
                              {0.3, -0.2})
          .value()
          .tool;
  EXPECT_NEAR(server.x_mm, expected.x_mm, 1e-9);
  EXPECT_NEAR(server.y_mm, expected.y_mm, 1e-9);
  EXPECT_LT(std::hypot(server.x_mm - real.x_mm, server.y_mm - real.y_mm), 0.1);

  // A second job starts from the applied version.
  req.Clear();
  for (const calibration::Sample& s : samples) {
    v1::CalibrationSample* m = req.add_samples();
    m->set_theta1_rad(s.joints.theta1_rad);
    m->set_theta4_rad(s.joints.theta4_rad);
    m->set_x_mm(s.measured.x_mm);
    m->set_y_mm(s.measured.y_mm);
  }
  ASSERT_TRUE(CreateJob(req, &job).ok());
  EXPECT_EQ(job.start_geometry_version(), 1);
  Watch(job.name(), &status);

  // Rollback restores the nominal geometry.
  grpc::ClientContext ctx;
  v1::RollbackCalibrationRequest rb;
  rb.set_lease_id(lease);
  rb.set_version(0);
  v1::RollbackCalibrationResponse rr;
  ASSERT_TRUE(cal_->RollbackCalibration(&ctx, rb, &rr).ok());
  const core::ToolPoint nominal = CoreFk(core::GeometrySpec().l2_mm, 0.3, -0.2);
  const core::ToolPoint back = ServerFk(0.3, -0.2);
  EXPECT_NEAR(back.x_mm, nominal.x_mm, 1e-9);
  EXPECT_NEAR(back.y_mm, nominal.y_mm, 1e-9);
}

TEST_F(CalibrationServiceTest,
       JobErrorsNameTheFieldAndBadResultsAreNotApplied) {
  calibration::testing::Random rng(5);
  const core::GeometrySpec truth = calibration::testing::PerturbedRobot(&rng);
  const std::string csv =
      calibration::SamplesToCsv(calibration::testing::SyntheticSamples(
          truth, calibration::DeviceFrame(), 20, 0.05, &rng));
  v1::CalibrationJob job;
  v1::CreateCalibrationJobRequest req;
  req.set_samples_csv(csv);
  req.mutable_options()->add_free_parameters("l1_mm");
  req.mutable_options()->add_free_parameters("l7_mm");
  grpc::Status s = CreateJob(req, &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("options.free_parameters[1]"));
  EXPECT_THAT(s.error_message(), HasSubstr("l7_mm"));

  req.mutable_options()->Clear();
  req.mutable_options()->set_default_sigma_mm(-1.0);
  s = CreateJob(req, &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("default_sigma_mm"));

  req.mutable_options()->Clear();
  req.mutable_options()->set_solver_tolerance(0.0);
  s = CreateJob(req, &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("solver_tolerance"));

  req.mutable_options()->Clear();
  req.add_samples()->set_x_mm(1.0);  // and samples_csv
  s = CreateJob(req, &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("exactly one"));

  req.clear_samples();
  req.set_samples_csv(
      "theta1_rad,theta4_rad,x_mm,y_mm\n0.1,0.2,3,4\n0.1,x,3,4\n");
  s = CreateJob(req, &job);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("line 3"));

  {
    grpc::ClientContext ctx;
    v1::GetCalibrationJobRequest get;
    get.set_name("jobs/1");
    v1::GetCalibrationJobResponse resp;
    s = cal_->GetCalibrationJob(&ctx, get, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_THAT(s.error_message(), HasSubstr("calibrationJobs/<id>"));
  }
  {
    grpc::ClientContext ctx;
    v1::GetCalibrationJobRequest get;
    get.set_name("calibrationJobs/42");
    v1::GetCalibrationJobResponse resp;
    EXPECT_EQ(cal_->GetCalibrationJob(&ctx, get, &resp).error_code(),
              grpc::StatusCode::NOT_FOUND);
  }
  grpc::Status watch;
  EXPECT_TRUE(Watch("calibrationJobs/42", &watch).empty());
  EXPECT_EQ(watch.error_code(), grpc::StatusCode::NOT_FOUND);

  // L5 and L6 both free: the job succeeds with a verdict that is not OK,
  // which cannot be applied.
  req.set_samples_csv(csv);
  req.mutable_options()->add_free_parameters("l5_mm");
  req.mutable_options()->add_free_parameters("l6_mm");
  ASSERT_TRUE(CreateJob(req, &job).ok());
  const std::vector<v1::CalibrationJob> seen = Watch(job.name(), &watch);
  ASSERT_FALSE(seen.empty());
  ASSERT_EQ(seen.back().state(), v1::CalibrationJob::STATE_SUCCEEDED);
  EXPECT_EQ(seen.back().result().verdict(),
            v1::CalibrationResult::VERDICT_NOT_IDENTIFIABLE);
  ASSERT_FALSE(seen.back().result().not_identifiable().empty());
  EXPECT_THAT(seen.back().result().not_identifiable(0), HasSubstr("l5_mm"));
  EXPECT_THAT(seen.back().result().not_identifiable(0), HasSubstr("l6_mm"));
  v1::ApplyCalibrationResponse applied;
  s = ApplyJob("", job.name(), &applied);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);  // lease
  const std::string lease = Lease();
  s = ApplyJob(lease, job.name(), &applied);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(s.error_message(), HasSubstr("not_identifiable"));
  EXPECT_FALSE(fs::exists(dir_ + "/calibrations/v0001.json"));
  s = ApplyJob(lease, "calibrationJobs/x", &applied);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
}

TEST_F(CalibrationServiceTest, AFitWithOneDegreeOfFreedomIsNotApplied) {
  // The paper's four extreme positions: 8 residuals for 7 unknowns fit
  // exactly, which proves nothing; the job succeeds with the verdict
  // LOW_REDUNDANCY, which cannot be applied.
  v1::CreateCalibrationJobRequest req;
  req.set_samples_csv(
      "theta1_rad,theta4_rad,x_mm,y_mm\n"
      "0.78539816339744828,1.5707963267948966,-132.6,-90.2\n"
      "-1.5707963267948966,-0.78539816339744828,132.6,-90.2\n"
      "0.78539816339744828,-0.78539816339744828,0,-100\n"
      "-1.5707963267948966,1.5707963267948966,0,-209\n");
  req.mutable_options()->set_holdout_folds(0);
  v1::CalibrationJob job;
  ASSERT_TRUE(CreateJob(req, &job).ok());
  grpc::Status status;
  const std::vector<v1::CalibrationJob> seen = Watch(job.name(), &status);
  ASSERT_FALSE(seen.empty());
  ASSERT_EQ(seen.back().state(), v1::CalibrationJob::STATE_SUCCEEDED);
  const v1::CalibrationResult& r = seen.back().result();
  EXPECT_EQ(r.verdict(), v1::CalibrationResult::VERDICT_LOW_REDUNDANCY);
  EXPECT_EQ(r.degrees_of_freedom(), 1);
  EXPECT_THAT(r.report_text(), HasSubstr("Verdict: LOW REDUNDANCY"));
  v1::ApplyCalibrationResponse applied;
  const grpc::Status s = ApplyJob(Lease(), job.name(), &applied);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(s.error_message(), HasSubstr("low_redundancy"));
  EXPECT_FALSE(fs::exists(dir_ + "/calibrations/v0001.json"));
}

TEST_F(CalibrationServiceTest, ACancelledJobEndsCancelledAndIsNotApplied) {
  calibration::testing::Random rng(9);
  const core::GeometrySpec truth = calibration::testing::PerturbedRobot(&rng);
  v1::CreateCalibrationJobRequest req;
  req.set_samples_csv(
      calibration::SamplesToCsv(calibration::testing::SyntheticSamples(
          truth, calibration::DeviceFrame(), 10000, 0.05, &rng)));
  req.mutable_options()->set_holdout_folds(10);
  v1::CalibrationJob job;
  ASSERT_TRUE(CreateJob(req, &job).ok());
  grpc::ClientContext ctx;
  v1::CancelCalibrationJobRequest cancel;
  cancel.set_name(job.name());
  v1::CancelCalibrationJobResponse resp;
  ASSERT_TRUE(cal_->CancelCalibrationJob(&ctx, cancel, &resp).ok());
  grpc::Status status;
  const std::vector<v1::CalibrationJob> seen = Watch(job.name(), &status);
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back().state(), v1::CalibrationJob::STATE_CANCELLED);
  EXPECT_EQ(seen.back().error().code(), grpc::StatusCode::CANCELLED);
  EXPECT_FALSE(seen.back().has_result());
  v1::ApplyCalibrationResponse applied;
  const grpc::Status s = ApplyJob(Lease(), job.name(), &applied);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(s.error_message(), HasSubstr("cancelled"));
  grpc::ClientContext lctx;
  v1::ListCalibrationJobsResponse list;
  ASSERT_TRUE(
      cal_->ListCalibrationJobs(&lctx, v1::ListCalibrationJobsRequest(), &list)
          .ok());
  ASSERT_EQ(list.jobs_size(), 1);
  EXPECT_EQ(list.jobs(0).name(), job.name());
}

TEST(KinematicsSelfTest, PassesOnValidGeometries) {
  EXPECT_TRUE(KinematicsSelfTest(core::RobotGeometry::Default()).ok());
  core::GeometrySpec spec;
  spec.l1_mm += 1.3;
  spec.l3_mm -= 0.7;
  spec.theta1_offset_rad = 0.004;
  EXPECT_TRUE(
      KinematicsSelfTest(core::RobotGeometry::Create(spec).value()).ok());
}

}  // namespace
}  // namespace d2delta::server
