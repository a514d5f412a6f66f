// Applying calibrations through the server: versioned files in the state
// directory, every later call uses the new geometry (FK compared with the
// core on that geometry), refused while moving or without the lease,
// invalid geometries named, rollback, and a restart keeps the applied one.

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

#include "d2delta/core/kinematics.h"
#include "d2delta/server/config.h"
#include "d2delta/server/server.h"
#include "d2delta/v1/calibration_service.grpc.pb.h"
#include "d2delta/v1/kinematics_service.grpc.pb.h"
#include "d2delta/v1/motion_service.grpc.pb.h"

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
  // While moving.
  {
    grpc::ClientContext ctx;
    v1::EnableRequest req;
    req.set_lease_id(lease);
    v1::EnableResponse resp;
    ASSERT_TRUE(motion_->Enable(&ctx, req, &resp).ok());
  }
  {
    grpc::ClientContext ctx;
    v1::MoveLinearRequest req;
    req.set_lease_id(lease);
    req.mutable_move()->mutable_target()->set_x_mm(30);
    req.mutable_move()->mutable_target()->set_y_mm(-155);
    req.mutable_limits()->set_tool_speed_mm_per_s(20);
    v1::MoveLinearResponse resp;
    ASSERT_TRUE(motion_->MoveLinear(&ctx, req, &resp).ok());
  }
  s = Apply(lease, 152.0, &r);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(s.error_message(), HasSubstr("not moving"));
  grpc::ClientContext ctx;
  v1::RollbackCalibrationRequest rb;
  rb.set_lease_id(lease);
  rb.set_version(7);
  v1::RollbackCalibrationResponse rr;
  std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const grpc::Status unknown = cal_->RollbackCalibration(&ctx, rb, &rr);
  EXPECT_NE(unknown.error_code(), grpc::StatusCode::OK);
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
