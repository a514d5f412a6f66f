// End-to-end tests of the cell service and of motion targets that use it:
// a real server on the simulated robot through the generated stubs. Truth:
// the frame transform worked by hand, the core's FK/IK, and what a
// restarted server loads from the same state directory.

#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <thread>

#include "d2delta/core/kinematics.h"
#include "d2delta/server/server.h"
#include "d2delta/v1/cell_service.grpc.pb.h"
#include "d2delta/v1/motion_service.grpc.pb.h"
#include "tests/tracking_tolerance.h"

namespace d2delta::server {
namespace {

using d2delta::testing::kTrackingToleranceMm;

using ::testing::HasSubstr;
using v1::CellService;
using v1::MotionService;

template <typename Stub, typename Req, typename Resp>
grpc::Status Call(Stub* stub,
                  grpc::Status (Stub::*method)(grpc::ClientContext*, const Req&,
                                               Resp*),
                  const Req& req, Resp* resp) {
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  return (stub->*method)(&ctx, req, resp);
}

class CellServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    state_dir_ = (std::filesystem::temp_directory_path() /
                  ("d2delta-cell-test-" + std::to_string(::getpid())))
                     .string();
    std::filesystem::remove_all(state_dir_);
    Start();
  }
  void TearDown() override {
    server_.reset();
    std::filesystem::remove_all(state_dir_);
  }
  void Start() {
    ServerSettings settings;
    settings.listen_address = "127.0.0.1:0";
    settings.state_dir = state_dir_;
    settings.rest_position =
        core::InverseKinematics(settings.geometry, {0, -150}).value();
    server_ = Server::Start(settings, &log_).value();
    channel_ = grpc::CreateChannel(server_->address(),
                                   grpc::InsecureChannelCredentials());
    cell_ = CellService::NewStub(channel_);
    motion_ = MotionService::NewStub(channel_);
  }

  std::string LeaseAndEnable() {
    v1::AcquireLeaseRequest lr;
    lr.set_holder("test");
    lr.mutable_ttl()->set_seconds(30);
    v1::AcquireLeaseResponse la;
    EXPECT_TRUE(
        Call(motion_.get(), &MotionService::Stub::AcquireLease, lr, &la).ok());
    v1::EnableRequest er;
    er.set_lease_id(la.lease().lease_id());
    v1::EnableResponse ea;
    EXPECT_TRUE(
        Call(motion_.get(), &MotionService::Stub::Enable, er, &ea).ok());
    return la.lease().lease_id();
  }

  v1::MotionStatus Wait(uint64_t id) {
    v1::WaitMotionRequest req;
    req.set_motion_id(id);
    v1::WaitMotionResponse resp;
    EXPECT_TRUE(
        Call(motion_.get(), &MotionService::Stub::WaitMotion, req, &resp).ok());
    return resp.motion();
  }

  v1::RobotState StateIn(const std::string& frame) {
    grpc::ClientContext ctx;
    v1::StreamStateRequest req;
    req.set_frame(frame);
    auto reader = motion_->StreamState(&ctx, req);
    v1::StreamStateResponse resp;
    EXPECT_TRUE(reader->Read(&resp));
    ctx.TryCancel();
    reader->Finish();
    return resp.state();
  }

  grpc::Status SetTool(double x, double y) {
    v1::UpdateToolOffsetRequest req;
    req.mutable_tool_offset()->set_x_mm(x);
    req.mutable_tool_offset()->set_y_mm(y);
    v1::UpdateToolOffsetResponse resp;
    return Call(cell_.get(), &CellService::Stub::UpdateToolOffset, req, &resp);
  }

  grpc::Status AddFrame(const std::string& id, double x, double y, double r,
                        bool replace = false) {
    v1::CreateWorkFrameRequest req;
    req.mutable_frame()->set_frame_id(id);
    req.mutable_frame()->set_x_mm(x);
    req.mutable_frame()->set_y_mm(y);
    req.mutable_frame()->set_rotation_rad(r);
    req.set_replace(replace);
    v1::CreateWorkFrameResponse resp;
    return Call(cell_.get(), &CellService::Stub::CreateWorkFrame, req, &resp);
  }

  core::ToolPoint MeasuredTool() {
    const core::ControllerSnapshot s =
        server_->motion().controller().Snapshot();
    return core::ForwardKinematics(geometry_, s.measured).value().tool;
  }

  Logger log_{LogLevel::kWarning};
  std::string state_dir_;
  std::unique_ptr<Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<CellService::Stub> cell_;
  std::unique_ptr<MotionService::Stub> motion_;
  core::RobotGeometry geometry_ = core::RobotGeometry::Default();
};

// A TCP target in a rotated work frame with a tool offset, worked by hand:
// frame "fixture" at (20, -140) turned a quarter (its x is the robot's +y),
// TCP target (-15, 5) in it -> robot TCP (20 - 5, -140 - 15) = (15, -155);
// tool offset (10, 5) -> point o (5, -160).
TEST_F(CellServiceTest, ALinearTargetInAFrameWithAToolOffsetLandsByHand) {
  const std::string lease = LeaseAndEnable();
  ASSERT_TRUE(AddFrame("fixture", 20, -140, M_PI / 2).ok());
  ASSERT_TRUE(SetTool(10, 5).ok());
  v1::MoveLinearRequest req;
  req.set_lease_id(lease);
  req.mutable_move()->set_frame("fixture");
  req.mutable_move()->mutable_target()->set_x_mm(-15);
  req.mutable_move()->mutable_target()->set_y_mm(5);
  v1::MoveLinearResponse resp;
  const grpc::Status s =
      Call(motion_.get(), &MotionService::Stub::MoveLinear, req, &resp);
  ASSERT_TRUE(s.ok()) << s.error_message();
  ASSERT_EQ(Wait(resp.motion().motion_id()).outcome(),
            v1::MOTION_OUTCOME_SUCCEEDED);
  const core::ToolPoint o = MeasuredTool();
  EXPECT_NEAR(o.x_mm, 5.0, kTrackingToleranceMm);
  EXPECT_NEAR(o.y_mm, -160.0, kTrackingToleranceMm);
  // The state reports the TCP in the frame asked for, and in the robot's.
  const v1::RobotState in_frame = StateIn("fixture");
  EXPECT_EQ(in_frame.tcp_frame(), "fixture");
  EXPECT_NEAR(in_frame.tcp().x_mm(), -15.0, kTrackingToleranceMm);
  EXPECT_NEAR(in_frame.tcp().y_mm(), 5.0, kTrackingToleranceMm);
  const v1::RobotState robot = StateIn("");
  EXPECT_NEAR(robot.tcp().x_mm(), 15.0, kTrackingToleranceMm);
  EXPECT_NEAR(robot.tcp().y_mm(), -155.0, kTrackingToleranceMm);
  EXPECT_NEAR(robot.tool().x_mm(), 5.0, kTrackingToleranceMm);
}

TEST_F(CellServiceTest, TaughtPointsAreMotionTargetsAndSurviveARestart) {
  const std::string lease = LeaseAndEnable();
  // The current pose.
  v1::CreateTaughtPointRequest here;
  here.set_point_id("home");
  v1::CreateTaughtPointResponse home;
  ASSERT_TRUE(
      Call(cell_.get(), &CellService::Stub::CreateTaughtPoint, here, &home)
          .ok());
  const core::JointAngles start =
      core::InverseKinematics(geometry_, {0, -150}).value();
  EXPECT_NEAR(home.point().joints().theta1_rad(), start.theta1_rad, 1e-3);
  EXPECT_NEAR(home.point().tool().y_mm(), -150.0, 0.05);
  // A TCP in a frame: joints by IK of o, exactly.
  ASSERT_TRUE(AddFrame("table", 0, -170, 0).ok());
  ASSERT_TRUE(SetTool(0, 4).ok());
  v1::CreateTaughtPointRequest given;
  given.set_point_id("pick");
  given.set_frame("table");
  given.mutable_tcp()->set_x_mm(25);
  given.mutable_tcp()->set_y_mm(14);  // robot TCP (25, -156), o (25, -160)
  v1::CreateTaughtPointResponse pick;
  ASSERT_TRUE(
      Call(cell_.get(), &CellService::Stub::CreateTaughtPoint, given, &pick)
          .ok());
  const core::JointAngles pick_q =
      core::InverseKinematics(geometry_, {25, -160}).value();
  EXPECT_NEAR(pick.point().joints().theta1_rad(), pick_q.theta1_rad, 1e-12);
  EXPECT_NEAR(pick.point().joints().theta4_rad(), pick_q.theta4_rad, 1e-12);
  // Taken twice without replace: refused.
  EXPECT_EQ(
      Call(cell_.get(), &CellService::Stub::CreateTaughtPoint, given, &pick)
          .error_code(),
      grpc::StatusCode::ALREADY_EXISTS);

  // Move there linearly by name, and back by joints.
  v1::MoveLinearRequest to_pick;
  to_pick.set_lease_id(lease);
  to_pick.mutable_move()->set_taught_point("pick");
  v1::MoveLinearResponse lr;
  ASSERT_TRUE(
      Call(motion_.get(), &MotionService::Stub::MoveLinear, to_pick, &lr).ok());
  ASSERT_EQ(Wait(lr.motion().motion_id()).outcome(),
            v1::MOTION_OUTCOME_SUCCEEDED);
  EXPECT_NEAR(MeasuredTool().x_mm, 25.0, kTrackingToleranceMm);
  EXPECT_NEAR(MeasuredTool().y_mm, -160.0, kTrackingToleranceMm);
  v1::MoveJointsRequest to_home;
  to_home.set_lease_id(lease);
  to_home.mutable_move()->set_taught_point("home");
  v1::MoveJointsResponse jr;
  ASSERT_TRUE(
      Call(motion_.get(), &MotionService::Stub::MoveJoints, to_home, &jr).ok());
  ASSERT_EQ(Wait(jr.motion().motion_id()).outcome(),
            v1::MOTION_OUTCOME_SUCCEEDED);
  EXPECT_NEAR(MeasuredTool().y_mm, -150.0, kTrackingToleranceMm);

  // Rename, then restart the server on the same state directory.
  v1::RenameTaughtPointRequest rename;
  rename.set_point_id("pick");
  rename.set_new_point_id("pick-a");
  v1::RenameTaughtPointResponse renamed;
  ASSERT_TRUE(
      Call(cell_.get(), &CellService::Stub::RenameTaughtPoint, rename, &renamed)
          .ok());
  server_.reset();
  Start();
  v1::ListTaughtPointsResponse list;
  ASSERT_TRUE(Call(cell_.get(), &CellService::Stub::ListTaughtPoints,
                   v1::ListTaughtPointsRequest(), &list)
                  .ok());
  ASSERT_EQ(list.points_size(), 2);
  EXPECT_EQ(list.points(0).point_id(), "home");
  EXPECT_EQ(list.points(1).point_id(), "pick-a");
  EXPECT_EQ(list.points(1).joints().theta1_rad(), pick_q.theta1_rad);
  v1::ListWorkFramesResponse frames;
  ASSERT_TRUE(Call(cell_.get(), &CellService::Stub::ListWorkFrames,
                   v1::ListWorkFramesRequest(), &frames)
                  .ok());
  ASSERT_EQ(frames.frames_size(), 1);
  EXPECT_EQ(frames.frames(0).y_mm(), -170.0);
  v1::GetToolOffsetResponse tool;
  ASSERT_TRUE(Call(cell_.get(), &CellService::Stub::GetToolOffset,
                   v1::GetToolOffsetRequest(), &tool)
                  .ok());
  EXPECT_EQ(tool.tool_offset().y_mm(), 4.0);
}

TEST_F(CellServiceTest, BadReferencesAndChangesUnderMotionAreRefused) {
  const std::string lease = LeaseAndEnable();
  v1::MoveLinearRequest req;
  req.set_lease_id(lease);
  req.mutable_move()->set_frame("nowhere");
  req.mutable_move()->mutable_target()->set_x_mm(0);
  req.mutable_move()->mutable_target()->set_y_mm(-155);
  v1::MoveLinearResponse resp;
  grpc::Status s =
      Call(motion_.get(), &MotionService::Stub::MoveLinear, req, &resp);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(s.error_message(),
              HasSubstr("move.frame: no work frame \"nowhere\""));
  req.mutable_move()->clear_frame();
  req.mutable_move()->set_taught_point("home");
  s = Call(motion_.get(), &MotionService::Stub::MoveLinear, req, &resp);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("not both"));
  // A taught point is a pose: a frame with it is a mistake, not ignored.
  req.mutable_move()->clear_target();
  req.mutable_move()->set_frame("f");
  s = Call(motion_.get(), &MotionService::Stub::MoveLinear, req, &resp);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("move.frame is not used"));
  v1::CreateTaughtPointRequest framed_joints;
  framed_joints.set_point_id("j");
  framed_joints.set_frame("f");
  framed_joints.mutable_joints()->set_theta1_rad(0.1);
  v1::CreateTaughtPointResponse fj;
  EXPECT_EQ(Call(cell_.get(), &CellService::Stub::CreateTaughtPoint,
                 framed_joints, &fj)
                .error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
  // An unreachable taught TCP: OUT_OF_RANGE naming the field; nothing kept.
  v1::CreateTaughtPointRequest far;
  far.set_point_id("far");
  far.mutable_tcp()->set_x_mm(0);
  far.mutable_tcp()->set_y_mm(-1000);
  v1::CreateTaughtPointResponse fr;
  s = Call(cell_.get(), &CellService::Stub::CreateTaughtPoint, far, &fr);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::OUT_OF_RANGE);
  EXPECT_THAT(s.error_message(), HasSubstr("tcp"));
  v1::GetTaughtPointRequest get;
  get.set_point_id("far");
  v1::GetTaughtPointResponse gr;
  EXPECT_EQ(Call(cell_.get(), &CellService::Stub::GetTaughtPoint, get, &gr)
                .error_code(),
            grpc::StatusCode::NOT_FOUND);
  // While a motion runs: no tool offset or frame changes.
  ASSERT_TRUE(AddFrame("f", 0, 0, 0).ok());
  v1::MoveLinearRequest slow;
  slow.set_lease_id(lease);
  slow.mutable_move()->mutable_target()->set_x_mm(30);
  slow.mutable_move()->mutable_target()->set_y_mm(-150);
  slow.mutable_limits()->set_tool_speed_mm_per_s(10);
  ASSERT_TRUE(
      Call(motion_.get(), &MotionService::Stub::MoveLinear, slow, &resp).ok());
  // Running from here to the check before the Stop below: the refusals
  // between came while it ran, whatever this machine's speed (3 s of
  // motion for a few calls). The move returns once the loop has taken it;
  // the snapshot that shows it may come a cycle later (30 s: a hang
  // fails, a slow machine not).
  auto running = [&] {
    const core::ControllerSnapshot snap =
        server_->motion().controller().Snapshot();
    return snap.state == core::ControllerState::kMoving &&
           snap.active_motion_id == resp.motion().motion_id();
  };
  for (int i = 0; i < 30000 && !running(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(running());
  s = SetTool(1, 1);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(s.error_message(), HasSubstr("while a motion runs"));
  EXPECT_EQ(AddFrame("f", 1, 1, 0, true).error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  v1::DeleteWorkFrameRequest del;
  del.set_frame_id("unknown");
  v1::DeleteWorkFrameResponse dr;
  EXPECT_EQ(Call(cell_.get(), &CellService::Stub::DeleteWorkFrame, del, &dr)
                .error_code(),
            grpc::StatusCode::NOT_FOUND);  // not "while moving"
  del.set_frame_id("f");
  EXPECT_EQ(Call(cell_.get(), &CellService::Stub::DeleteWorkFrame, del, &dr)
                .error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  ASSERT_TRUE(running()) << "the motion ended before the refusals";
  v1::StopRequest stop;
  v1::StopResponse sr;
  ASSERT_TRUE(Call(motion_.get(), &MotionService::Stub::Stop, stop, &sr).ok());
  Wait(resp.motion().motion_id());
  EXPECT_TRUE(SetTool(1, 1).ok());
  // A stream keeps the frame it started with, even when it is deleted.
  {
    grpc::ClientContext sctx;
    v1::StreamStateRequest in_f;
    in_f.set_frame("f");
    ASSERT_TRUE(AddFrame("f", 100, 0, 0, true).ok());
    auto stream = motion_->StreamState(&sctx, in_f);
    v1::StreamStateResponse first, later;
    ASSERT_TRUE(stream->Read(&first));
    ASSERT_TRUE(
        Call(cell_.get(), &CellService::Stub::DeleteWorkFrame, del, &dr).ok());
    ASSERT_TRUE(stream->Read(&later));
    EXPECT_EQ(later.state().tcp_frame(), "f");
    EXPECT_NEAR(later.state().tcp().x_mm(), first.state().tcp().x_mm(), 0.5);
    EXPECT_NEAR(later.state().tcp().x_mm(),
                later.state().tool().x_mm() + 1.0 - 100.0, 1e-9);
    sctx.TryCancel();
    stream->Finish();
  }
  // A state stream in an unknown frame is refused at once.
  grpc::ClientContext ctx;
  v1::StreamStateRequest sreq;
  sreq.set_frame("nowhere");
  auto reader = motion_->StreamState(&ctx, sreq);
  v1::StreamStateResponse sresp;
  EXPECT_FALSE(reader->Read(&sresp));
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::NOT_FOUND);
}

}  // namespace
}  // namespace d2delta::server
