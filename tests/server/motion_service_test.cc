// End-to-end tests of the motion service: a real server (real-time loop on
// the simulated robot) reached through a real channel with the generated
// stubs. Truth: the core's FK of what was commanded, the circle's geometry,
// the documented status codes, and the controller's cycle counter.

#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "d2delta/core/kinematics.h"
#include "d2delta/server/server.h"
#include "d2delta/v1/debug_service.grpc.pb.h"
#include "d2delta/v1/kinematics_service.grpc.pb.h"
#include "d2delta/v1/motion_service.grpc.pb.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"
#include "tests/runtime/recording_backend.h"
#include "tests/tracking_tolerance.h"

namespace d2delta::server {
namespace {

using d2delta::testing::kTrackingToleranceMm;

using ::testing::HasSubstr;
using v1::MotionService;

// The ErrorInfo of a failed call (grpc-status-details-bin).
google::rpc::ErrorInfo InfoOf(const grpc::Status& status) {
  google::rpc::Status details;
  google::rpc::ErrorInfo info;
  if (details.ParseFromString(status.error_details())) {
    for (const auto& any : details.details()) {
      if (any.UnpackTo(&info)) return info;
    }
  }
  ADD_FAILURE() << "no ErrorInfo: " << status.error_message();
  return info;
}

class MotionServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerSettings settings;
    settings.listen_address = "127.0.0.1:0";
    settings.state_dir = (std::filesystem::temp_directory_path() /
                          ("d2delta-motion-test-" + std::to_string(::getpid())))
                             .string();
    settings.rest_position =
        core::InverseKinematics(settings.geometry, {0, -150}).value();
    // D2DELTA_TEST_BACKEND=recording (ctest's "recording." copies): the
    // same tests on a backend from the test tree, plugged in by one line.
    ServerHooks hooks;
    const char* backend = std::getenv("D2DELTA_TEST_BACKEND");
    if (backend != nullptr && std::string(backend) == "recording") {
      settings.backend = "recording";
      hooks.more_backends = d2delta::testing::RegisterRecording(&recording_);
    }
    limits_ = settings.geometry.limits();
    max_joint_speed_rad_per_s_ =
        settings.motion.limits.joint_velocity_rad_per_s;
    server_ = Server::Start(settings, &log_, hooks).value();
    ASSERT_EQ(server_->motion().backend_name(), settings.backend);
    channel_ = grpc::CreateChannel(server_->address(),
                                   grpc::InsecureChannelCredentials());
    stub_ = MotionService::NewStub(channel_);
    debug_ = v1::DebugService::NewStub(channel_);
  }
  void TearDown() override {
    server_.reset();
    // On the recording backend: what reached the "drives" was always a
    // finite setpoint inside the joint limits, its feed-forward within the
    // joint speed limit (the geometry's and the configured ceiling, not
    // the code's own plan).
    const std::vector<core::JointSetpoint> sent = recording_.setpoints();
    for (size_t i = 0; i < sent.size(); ++i) {
      const core::JointSetpoint& s = sent[i];
      ASSERT_TRUE(std::isfinite(s.position.theta1_rad) &&
                  std::isfinite(s.position.theta4_rad))
          << "setpoint " << i;
      EXPECT_GE(s.position.theta1_rad, limits_.theta1_min_rad - 1e-6) << i;
      EXPECT_LE(s.position.theta1_rad, limits_.theta1_max_rad + 1e-6) << i;
      EXPECT_GE(s.position.theta4_rad, limits_.theta4_min_rad - 1e-6) << i;
      EXPECT_LE(s.position.theta4_rad, limits_.theta4_max_rad + 1e-6) << i;
      EXPECT_LE(std::abs(s.velocity_feedforward.theta1_rad_per_s),
                max_joint_speed_rad_per_s_ * 1.01)
          << i;
      EXPECT_LE(std::abs(s.velocity_feedforward.theta4_rad_per_s),
                max_joint_speed_rad_per_s_ * 1.01)
          << i;
    }
    // Setpoints are sent only while enabled.
    if (recording_.setpoint_count() > 0) {
      EXPECT_GE(recording_.enables(), 1);
    }
  }

  template <typename Req, typename Resp>
  grpc::Status Call(grpc::Status (MotionService::Stub::*method)(
                        grpc::ClientContext*, const Req&, Resp*),
                    const Req& req, Resp* resp, double timeout_s = 10.0) {
    grpc::ClientContext ctx;
    ctx.set_deadline(
        std::chrono::system_clock::now() +
        std::chrono::microseconds(static_cast<int64_t>(timeout_s * 1e6)));
    return (stub_.get()->*method)(&ctx, req, resp);
  }

  // No test here renews its lease: the default outlives the longest of them
  // (a few seconds, stretched by a loaded machine) many times over, so that
  // only the test of a lapse, with its own short ttl, sees one.
  std::string Lease(const std::string& holder = "test", double ttl_s = 30.0) {
    v1::AcquireLeaseRequest req;
    req.set_holder(holder);
    req.mutable_ttl()->set_nanos(
        static_cast<int32_t>(std::fmod(ttl_s, 1.0) * 1e9));
    req.mutable_ttl()->set_seconds(static_cast<int64_t>(ttl_s));
    v1::AcquireLeaseResponse resp;
    EXPECT_TRUE(Call(&MotionService::Stub::AcquireLease, req, &resp).ok());
    return resp.lease().lease_id();
  }

  void EnableWith(const std::string& lease) {
    v1::EnableRequest req;
    req.set_lease_id(lease);
    v1::EnableResponse resp;
    const grpc::Status s = Call(&MotionService::Stub::Enable, req, &resp);
    ASSERT_TRUE(s.ok()) << s.error_message();
    ASSERT_EQ(resp.state().controller_state(), v1::CONTROLLER_STATE_IDLE);
  }

  grpc::Status Line(const std::string& lease, double x, double y,
                    v1::MoveLinearResponse* resp, bool preempt = false,
                    double speed = 0.0) {
    v1::MoveLinearRequest req;
    req.set_lease_id(lease);
    req.mutable_move()->mutable_target()->set_x_mm(x);
    req.mutable_move()->mutable_target()->set_y_mm(y);
    req.set_preempt(preempt);
    if (speed > 0) req.mutable_limits()->set_tool_speed_mm_per_s(speed);
    return Call(&MotionService::Stub::MoveLinear, req, resp);
  }

  v1::MotionStatus Wait(uint64_t id) {
    v1::WaitMotionRequest req;
    req.set_motion_id(id);
    v1::WaitMotionResponse resp;
    const grpc::Status s =
        Call(&MotionService::Stub::WaitMotion, req, &resp, 30);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return resp.motion();
  }

  core::ControllerSnapshot Snapshot() {
    return server_->motion().controller().Snapshot();
  }

  // Polls `done` every millisecond until it holds or `timeout_s` passed.
  // The deadline is generous: it fails a hang, not a slow machine.
  template <typename F>
  static bool PollUntil(F done, double timeout_s = 30.0) {
    const auto give_up =
        std::chrono::steady_clock::now() +
        std::chrono::microseconds(static_cast<int64_t>(timeout_s * 1e6));
    while (std::chrono::steady_clock::now() < give_up) {
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return done();
  }

  // Waits until the running motion commands the tool at `speed_mm_per_s`
  // (its cruise), as the loop last published it.
  bool AtCruise(double speed_mm_per_s) {
    return PollUntil([&] {
      const core::ControllerSnapshot s = Snapshot();
      return s.state == core::ControllerState::kMoving &&
             s.has_commanded_tool &&
             std::hypot(s.commanded_tool_velocity.vx_mm_per_s,
                        s.commanded_tool_velocity.vy_mm_per_s) >=
                 speed_mm_per_s * (1.0 - 1e-3);
    });
  }

  Logger log_{LogLevel::kWarning};
  // Declared before server_: the backend writes to it until the server ends.
  d2delta::testing::Recording recording_;
  core::JointLimits limits_;
  double max_joint_speed_rad_per_s_ = 0.0;
  std::unique_ptr<Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<MotionService::Stub> stub_;
  std::unique_ptr<v1::DebugService::Stub> debug_;
  core::RobotGeometry geometry_ = core::RobotGeometry::Default();
};

TEST_F(MotionServiceTest, MotionChangingCallsNeedTheLeaseAndNameItsHolder) {
  v1::EnableRequest enable;
  v1::EnableResponse er;
  grpc::Status s = Call(&MotionService::Stub::Enable, enable, &er);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(s.error_message(), HasSubstr("no lease is held"));
  EXPECT_EQ(InfoOf(s).reason(), "LEASE_REQUIRED");
  Lease("cell-hmi");
  v1::MoveLinearResponse mr;
  s = Line("forged", 10, -150, &mr);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(s.error_message(), HasSubstr("held by 'cell-hmi'"));
  // The reason and the holder are data, not only words.
  EXPECT_EQ(InfoOf(s).reason(), "LEASE_HELD");
  EXPECT_EQ(InfoOf(s).metadata().at("holder"), "cell-hmi");
  v1::AcquireLeaseRequest again;
  again.set_holder("intruder");
  v1::AcquireLeaseResponse ar;
  s = Call(&MotionService::Stub::AcquireLease, again, &ar);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(s.error_message(), HasSubstr("'cell-hmi'"));
  EXPECT_EQ(InfoOf(s).reason(), "LEASE_HELD");
  EXPECT_EQ(InfoOf(s).metadata().at("holder"), "cell-hmi");
  // Stop needs no lease.
  v1::StopResponse stop;
  EXPECT_TRUE(Call(&MotionService::Stub::Stop, v1::StopRequest(), &stop).ok());
}

// The paper's experiment through the server: FK of every commanded setpoint
// lies on the planned path (1e-6 mm) and on the circle; the measured motion
// tracks it within 0.2 mm on the cycles that ran on time (OnTimeSamples).
TEST_F(MotionServiceTest, PaperCircleThroughTheServerTracksThePlan) {
  const std::string lease = Lease();
  EnableWith(lease);
  v1::MoveLinearResponse lr;
  ASSERT_TRUE(Line(lease, 20, -155, &lr).ok());
  ASSERT_EQ(Wait(lr.motion().motion_id()).outcome(),
            v1::MOTION_OUTCOME_SUCCEEDED);
  v1::MoveArcRequest arc;
  arc.set_lease_id(lease);
  arc.mutable_move()->mutable_center()->set_y_mm(-155);
  arc.mutable_move()->set_radius_mm(20);
  arc.mutable_move()->set_start_angle_rad(0);
  arc.mutable_move()->set_turns(2);
  arc.mutable_limits()->set_tool_speed_mm_per_s(100);
  v1::MoveArcResponse ar;
  grpc::Status s = Call(&MotionService::Stub::MoveArc, arc, &ar);
  ASSERT_TRUE(s.ok()) << s.error_message();
  const v1::MotionStatus done = Wait(ar.motion().motion_id());
  ASSERT_EQ(done.outcome(), v1::MOTION_OUTCOME_SUCCEEDED) << done.end_reason();
  v1::GetExecutionRecordRequest rr;
  rr.set_motion_id(done.motion_id());
  v1::GetExecutionRecordResponse rec;
  ASSERT_TRUE(Call(&MotionService::Stub::GetExecutionRecord, rr, &rec).ok());
  const double duration =
      static_cast<double>(done.planned_duration().seconds()) +
      done.planned_duration().nanos() * 1e-9;
  // Each cycle advances the plan by at most five periods (docs/motion.md),
  // so at least one sample per 5 ms of plan, whatever the machine's load
  // (one per millisecond when it runs on time).
  ASSERT_GE(rec.samples_size(), static_cast<int>(duration * 1000 / 5));
  // Plan time never runs ahead of the loop's clock: the last sample is at
  // least the planned duration in. (Later when the loop stalled: reported.)
  const double last_s = rec.samples(rec.samples_size() - 1).time_s();
  EXPECT_GE(last_s, duration - 0.002);
  RecordProperty("overrun_ms", std::to_string((last_s - duration) * 1e3));
  std::vector<double> times_s;
  for (const v1::RecordSample& r : rec.samples()) times_s.push_back(r.time_s());
  const std::vector<bool> on_time = d2delta::testing::OnTimeSamples(times_s);
  double max_err = 0.0;
  double max_on_time_err = 0.0;
  int on_time_samples = 0;
  for (int i = 0; i < rec.samples_size(); ++i) {
    const v1::RecordSample& r = rec.samples(i);
    const core::ToolPoint commanded =
        core::ForwardKinematics(
            geometry_, {r.commanded().theta1_rad(), r.commanded().theta4_rad()})
            .value()
            .tool;
    const auto& p = r.planned_tool().position();
    ASSERT_NEAR(
        std::hypot(commanded.x_mm - p.x_mm(), commanded.y_mm - p.y_mm()), 0.0,
        1e-6);
    ASSERT_NEAR(std::hypot(p.x_mm(), p.y_mm() + 155.0), 20.0, 1e-9);
    const auto& m = r.measured_tool().position();
    const double err = std::hypot(m.x_mm() - p.x_mm(), m.y_mm() - p.y_mm());
    max_err = std::max(max_err, err);
    if (on_time[static_cast<size_t>(i)]) {
      max_on_time_err = std::max(max_on_time_err, err);
      ++on_time_samples;
    }
  }
  // The motion ended at the circle's end, where it started.
  const auto& end =
      rec.samples(rec.samples_size() - 1).planned_tool().position();
  EXPECT_NEAR(end.x_mm(), 20.0, 1e-6);
  EXPECT_NEAR(end.y_mm(), -155.0, 1e-6);
  EXPECT_LT(max_on_time_err, kTrackingToleranceMm);
  EXPECT_LT(max_err, d2delta::testing::kLateTrackingToleranceMm);
  // Enough of it ran on time for the bound to mean something.
  EXPECT_GT(on_time_samples, rec.samples_size() / 4);
  RecordProperty("max_on_time_tracking_error_mm",
                 std::to_string(max_on_time_err));
  RecordProperty("max_tracking_error_mm", std::to_string(max_err));
}

// Path-synchronised outputs through the API: each fires on the first cycle
// whose planned point is at or past its arc length (the polyline's own arc
// length of the recorded plan: independent of the firing code), the sim's
// outputs show the values, and bad events are refused naming the field.
TEST_F(MotionServiceTest, OutputEventsFireWhereThePathPassesThem) {
  const std::string lease = Lease();
  EnableWith(lease);
  v1::MovePathRequest req;
  req.set_lease_id(lease);
  auto* w0 = req.mutable_move()->add_waypoints();
  w0->set_x_mm(20);
  w0->set_y_mm(-150);
  auto* w1 = req.mutable_move()->add_waypoints();
  w1->set_x_mm(20);
  w1->set_y_mm(-165);
  req.mutable_limits()->set_tool_speed_mm_per_s(50);
  auto add = [&](int output, bool value) {
    v1::OutputEvent* e = req.mutable_move()->add_events();
    e->set_output(output);
    e->set_value(value);
    return e;
  };
  add(1, true)->set_waypoint(0);          // s = 20 (the sharp corner)
  add(2, true)->set_arc_length_mm(10.0);  // s = 10
  add(1, false)->set_waypoint(1);         // s = 35 (the end)
  v1::MovePathResponse resp;
  grpc::Status s = Call(&MotionService::Stub::MovePath, req, &resp);
  ASSERT_TRUE(s.ok()) << s.error_message();
  const v1::MotionStatus done = Wait(resp.motion().motion_id());
  ASSERT_EQ(done.outcome(), v1::MOTION_OUTCOME_SUCCEEDED);
  ASSERT_EQ(done.output_events_size(), 3);
  v1::GetExecutionRecordRequest rr;
  rr.set_motion_id(done.motion_id());
  v1::GetExecutionRecordResponse rec;
  ASSERT_TRUE(Call(&MotionService::Stub::GetExecutionRecord, rr, &rec).ok());
  // Arc length of a point of the polyline (0,-150) -> (20,-150) -> (20,-165).
  auto arc_length = [](const v1::ToolPoint& p) {
    return p.y_mm() > -150.0 + 1e-9 || p.x_mm() < 20.0 - 1e-9
               ? p.x_mm()
               : 20.0 + (-150.0 - p.y_mm());
  };
  const double expected_s[] = {10.0, 20.0, 35.0};
  const int expected_output[] = {2, 1, 1};
  for (int i = 0; i < 3; ++i) {
    const v1::OutputEventStatus& e = done.output_events(i);
    SCOPED_TRACE(i);
    EXPECT_EQ(e.output(), expected_output[i]);
    EXPECT_NEAR(e.arc_length_mm(), expected_s[i], 1e-9);
    ASSERT_TRUE(e.has_fire_offset());
    const double t = static_cast<double>(e.fire_offset().seconds()) +
                     e.fire_offset().nanos() * 1e-9;
    int k = 0;
    while (k < rec.samples_size() && rec.samples(k).time_s() < t - 1e-9) ++k;
    ASSERT_LT(k, rec.samples_size());
    ASSERT_NEAR(rec.samples(k).time_s(), t, 1e-9);  // the firing cycle
    const double s_fire = arc_length(rec.samples(k).planned_tool().position());
    EXPECT_GE(s_fire, expected_s[i] - 1e-6);
    // At 50 mm/s a cycle (or a late one: at most 5 periods) moves <= 0.25 mm.
    EXPECT_LE(s_fire, expected_s[i] + 0.25 + 1e-6);
    // The cycle before had not passed it yet, to the resolution of the
    // record's positions: at the sharp corner (s = 20) the tool creeps to a
    // stop, so that cycle may lie within 1e-12 mm of it (failed once in CI
    // with a strict comparison: 20 vs 20).
    if (k > 0) {
      EXPECT_LT(arc_length(rec.samples(k - 1).planned_tool().position()),
                expected_s[i] + 1e-9);
    }
  }
  // Bad events: named, nothing moves.
  v1::MoveLinearRequest bad;
  bad.set_lease_id(lease);
  bad.mutable_move()->mutable_target()->set_x_mm(0);
  bad.mutable_move()->mutable_target()->set_y_mm(-150);
  v1::OutputEvent* e = bad.mutable_move()->add_events();
  e->set_output(7);
  e->set_arc_length_mm(1);
  v1::MoveLinearResponse lr;
  s = Call(&MotionService::Stub::MoveLinear, bad, &lr);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(),
              HasSubstr("move.events[0].output = 7: the " +
                        server_->motion().backend_name() +
                        " backend has 4 digital outputs (0..3)"));
  e->set_output(0);
  e->set_arc_length_mm(100);
  s = Call(&MotionService::Stub::MoveLinear, bad, &lr);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::OUT_OF_RANGE);
  EXPECT_THAT(s.error_message(), HasSubstr("move.events[0].arc_length_mm"));
  e->set_waypoint(0);
  s = Call(&MotionService::Stub::MoveLinear, bad, &lr);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("only a path move has waypoints"));
}

TEST_F(MotionServiceTest, BadMovesAreRejectedAndTheRobotDoesNotMove) {
  const std::string lease = Lease();
  EnableWith(lease);
  const core::JointAngles before = Snapshot().commanded;
  v1::MoveLinearResponse r;
  grpc::Status s = Line(lease, NAN, -150, &r);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("move.target.x_mm"));
  s = Line(lease, 0, -260, &r);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::OUT_OF_RANGE);
  EXPECT_THAT(s.error_message(), HasSubstr("s = "));
  s = Line(lease, 10, -150, &r, false, 1e6);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::OUT_OF_RANGE);
  EXPECT_THAT(s.error_message(), HasSubstr("limits.tool_speed_mm_per_s"));
  v1::MoveJointsRequest j;
  j.set_lease_id(lease);
  j.mutable_move()->mutable_target()->set_theta1_rad(2.0);
  v1::MoveJointsResponse jr;
  s = Call(&MotionService::Stub::MoveJoints, j, &jr);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::OUT_OF_RANGE);
  EXPECT_THAT(s.error_message(), HasSubstr("theta1_rad"));
  const core::JointAngles after = Snapshot().commanded;
  EXPECT_EQ(before.theta1_rad, after.theta1_rad);
  EXPECT_EQ(before.theta4_rad, after.theta4_rad);
  EXPECT_EQ(Snapshot().last_motion_id, 0u);
}

// A command that could start only after its deadline is rejected, never
// queued: here a preempting move whose deadline passes while the running
// motion is still braking. (The loop's own check at hand-over is tested in
// controller_test.)
//
// Why this cannot go either way by timing: the first motion is slow, with
// a gentle brake (10 mm/s, reached and left at 5 mm/s^2: 2 s and 10 mm
// each way, 2 s of cruise between), and the preemption is sent once the
// loop shows it at cruise. The preempting call's deadline, 1 s, is then far
// longer than its way to the server plus the trial plan (milliseconds;
// tens on a loaded machine), which it needs to preempt at all, and far
// shorter than the 2 s brake it has to wait for. The lease (30 s) cannot
// lapse meanwhile.
TEST_F(MotionServiceTest, ACommandThatWouldStartAfterItsDeadlineIsRejected) {
  const std::string lease = Lease("test", 30.0);
  EnableWith(lease);
  v1::MoveLinearRequest slow;
  slow.set_lease_id(lease);
  slow.mutable_move()->mutable_target()->set_x_mm(40);
  slow.mutable_move()->mutable_target()->set_y_mm(-150);
  slow.mutable_limits()->set_tool_speed_mm_per_s(10);
  slow.mutable_limits()->set_tool_acceleration_mm_per_s2(5);
  v1::MoveLinearResponse first;
  ASSERT_TRUE(Call(&MotionService::Stub::MoveLinear, slow, &first).ok());
  ASSERT_TRUE(AtCruise(10.0));
  v1::MoveLinearRequest next;
  next.set_lease_id(lease);
  next.mutable_move()->mutable_target()->set_x_mm(-40);
  next.mutable_move()->mutable_target()->set_y_mm(-150);
  next.set_preempt(true);
  v1::MoveLinearResponse resp;
  const grpc::Status s =
      Call(&MotionService::Stub::MoveLinear, next, &resp, 1.0);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  // It did reach the server: the first motion braked for it.
  EXPECT_EQ(Wait(first.motion().motion_id()).outcome(),
            v1::MOTION_OUTCOME_PREEMPTED);
  // The late command never ran: once at rest, the loop is given cycles to
  // take a motion that was (wrongly) handed over, and the last motion is
  // still the first one. Counted in the loop's cycles, not in time.
  const uint64_t rest_cycle = Snapshot().cycle;
  ASSERT_TRUE(PollUntil([&] { return Snapshot().cycle >= rest_cycle + 50; }));
  EXPECT_EQ(Snapshot().last_motion_id, first.motion().motion_id());
  EXPECT_EQ(Snapshot().state, core::ControllerState::kIdle);
}

TEST_F(MotionServiceTest,
       PreemptionStopsTheRunningMotionWhichReportsPreempted) {
  const std::string lease = Lease();
  EnableWith(lease);
  v1::MoveLinearResponse first, second;
  ASSERT_TRUE(Line(lease, 40, -150, &first, false, 20).ok());
  // At cruise, about 2 s from the end: the two calls below (milliseconds)
  // find it running.
  ASSERT_TRUE(AtCruise(20.0));
  grpc::Status s = Line(lease, -40, -150, &second);
  EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(s.error_message(), HasSubstr("preempt"));
  s = Line(lease, -40, -150, &second, true);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(Wait(first.motion().motion_id()).outcome(),
            v1::MOTION_OUTCOME_PREEMPTED);
  EXPECT_EQ(Wait(second.motion().motion_id()).outcome(),
            v1::MOTION_OUTCOME_SUCCEEDED);
}

// The ttl (1 s) has to outlast Enable and the move's planning and hand-over
// (milliseconds; tens on a loaded machine), and the lapse then comes at
// most 1 s into a motion of 4 s: mid-motion whatever the machine's speed.
TEST_F(MotionServiceTest, ALapsedLeaseStopsTheMotion) {
  const std::string lease = Lease("forgetful", 1.0);
  EnableWith(lease);
  v1::MoveLinearResponse r;
  ASSERT_TRUE(Line(lease, 40, -150, &r, false, 10).ok());  // 4 s at 10 mm/s
  const v1::MotionStatus m = Wait(r.motion().motion_id());
  EXPECT_EQ(m.outcome(), v1::MOTION_OUTCOME_STOPPED);
  EXPECT_EQ(m.end_reason(), "lease lapsed");
  EXPECT_EQ(Snapshot().state, core::ControllerState::kIdle);
}

// Stop takes its own path: with 32 clients saturating the server with
// kinematics calls, the loop starts braking in the cycle after the Stop
// handler stored the request, at the latest.
TEST_F(MotionServiceTest, StopReachesTheLoopWithinOneCycleUnderSaturation) {
  const std::string lease = Lease();
  EnableWith(lease);
  std::atomic<bool> hammer{true};
  std::atomic<long> calls{0};
  std::vector<std::thread> clients;
  for (int i = 0; i < 32; ++i) {
    clients.emplace_back([&, i] {
      grpc::ChannelArguments args;
      args.SetInt("d2delta.test.channel", i);  // separate connections
      auto ch = grpc::CreateCustomChannel(
          server_->address(), grpc::InsecureChannelCredentials(), args);
      auto kin = v1::KinematicsService::NewStub(ch);
      v1::InverseKinematicsRequest req;
      req.mutable_tool()->set_y_mm(-150);
      while (hammer.load()) {
        grpc::ClientContext ctx;
        v1::InverseKinematicsResponse resp;
        if (kin->InverseKinematics(&ctx, req, &resp).ok()) calls.fetch_add(1);
      }
    });
  }
  v1::MoveLinearResponse r;
  ASSERT_TRUE(Line(lease, 40, -150, &r, false, 20).ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const long before = calls.load();
  v1::StopResponse stop;
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(Call(&MotionService::Stub::Stop, v1::StopRequest(), &stop).ok());
  const double rpc_ms = std::chrono::duration<double, std::milli>(
                            std::chrono::steady_clock::now() - t0)
                            .count();
  const v1::MotionStatus m = Wait(r.motion().motion_id());
  hammer = false;
  for (auto& t : clients) t.join();
  EXPECT_GT(calls.load(), before);  // the server was busy meanwhile
  EXPECT_EQ(m.outcome(), v1::MOTION_OUTCOME_STOPPED);
  ASSERT_GT(m.stop_cycle(), 0u);
  // The request cycle is read after the request is stored, so the cycle
  // that takes it is that one or the next, however long the handler's
  // thread was preempted (Controller::started_cycle): deterministic. The
  // wall-clock time the Stop call took is reported.
  EXPECT_LE(m.stop_cycle() - stop.request_cycle(), 1u)
      << "request at cycle " << stop.request_cycle() << ", braking from "
      << m.stop_cycle();
  RecordProperty("stop_rpc_ms", std::to_string(rpc_ms));
  RecordProperty("kinematics_calls", std::to_string(calls.load()));
}

TEST_F(MotionServiceTest, AnInjectedFaultShowsInTheStateAndAbortsTheMotion) {
  const std::string lease = Lease();
  EnableWith(lease);
  v1::MoveLinearResponse r;
  ASSERT_TRUE(Line(lease, 40, -150, &r, false, 20).ok());
  // At cruise, about 2 s from the end: the fault (one call) lands mid-motion.
  ASSERT_TRUE(AtCruise(20.0));
  v1::InjectFaultRequest f;
  f.set_fault(v1::SIMULATED_FAULT_DRIVE_THETA4);
  v1::InjectFaultResponse fr;
  grpc::ClientContext ctx;
  ASSERT_TRUE(debug_->InjectFault(&ctx, f, &fr).ok());
  const v1::MotionStatus m = Wait(r.motion().motion_id());
  EXPECT_EQ(m.outcome(), v1::MOTION_OUTCOME_ABORTED);
  EXPECT_THAT(m.end_reason(), HasSubstr("drive theta4"));
  // The stream shows FAULT; observers need no lease.
  grpc::ClientContext sctx;
  v1::StreamStateRequest sreq;
  sreq.mutable_interval()->set_nanos(1'000'000);
  auto reader = stub_->StreamState(&sctx, sreq);
  v1::StreamStateResponse msg;
  ASSERT_TRUE(reader->Read(&msg));
  EXPECT_EQ(msg.state().controller_state(), v1::CONTROLLER_STATE_FAULT);
  EXPECT_EQ(msg.state().fault(), "backend fault");
  EXPECT_EQ(msg.state().lease_holder(), "test");
  sctx.TryCancel();
  v1::ResetFaultsRequest reset;
  reset.set_lease_id(lease);
  v1::ResetFaultsResponse rr;
  ASSERT_TRUE(Call(&MotionService::Stub::ResetFaults, reset, &rr).ok());
  EXPECT_EQ(rr.state().controller_state(), v1::CONTROLLER_STATE_DISABLED);
}

int64_t TimestampNs(const google::protobuf::Timestamp& t) {
  return t.seconds() * 1'000'000'000 + t.nanos();
}

// Eight observers at the shortest interval (1 ms), each for 200 messages.
// Gated on what the server controls, not on how fast this machine delivers
// them (the rate seen here is reported):
// - each stream brings its 200 messages before a generous deadline (a hang
//   fails);
// - their cycles never go back, and the loop advanced meanwhile;
// - the server paces them: its next send time advances by the interval with
//   every message, so message k leaves at least k ms after the first, and
//   carries the loop's latest snapshot. So the snapshot times of messages 0
//   and 199 are at least 199 ms apart, less the last snapshot's age and the
//   error of converting it to a Timestamp. The loop publishes every cycle
//   under SCHED_FIFO; only a VM pause (up to ~30 ms) makes it older, and
//   the conversion reads two clocks back to back (a preemption between them
//   is a scheduler slice, a few ms): 100 ms of allowance holds by
//   construction, and a server that sent back to back (200 messages in a
//   few ms) still fails.
TEST_F(MotionServiceTest, ManyObserversStreamAtUpToOneKilohertz) {
  constexpr int kObservers = 8, kMessages = 200;
  constexpr int64_t kIntervalNs = 1'000'000;
  struct Observed {
    int messages = 0;
    bool cycles_in_order = true;
    uint64_t first_cycle = 0, last_cycle = 0;
    int64_t span_ns = 0;  // snapshot time of the last message - the first's
    double wall_s = 0.0;  // reported, not gated
  };
  std::vector<Observed> observed(kObservers);
  std::vector<std::thread> observers;
  for (Observed& o : observed) {
    observers.emplace_back([this, &o] {
      grpc::ClientContext ctx;
      ctx.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(30));
      v1::StreamStateRequest req;
      req.mutable_interval()->set_nanos(static_cast<int32_t>(kIntervalNs));
      auto reader = stub_->StreamState(&ctx, req);
      v1::StreamStateResponse msg;
      int64_t first_ns = 0;
      const auto t0 = std::chrono::steady_clock::now();
      while (o.messages < kMessages && reader->Read(&msg)) {
        const uint64_t cycle = msg.state().cycle();
        const int64_t t_ns = TimestampNs(msg.state().time());
        if (o.messages == 0) {
          o.first_cycle = cycle;
          first_ns = t_ns;
        } else if (cycle < o.last_cycle) {
          o.cycles_in_order = false;
        }
        o.last_cycle = cycle;
        o.span_ns = t_ns - first_ns;
        ++o.messages;
      }
      o.wall_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
              .count();
      ctx.TryCancel();
    });
  }
  for (auto& t : observers) t.join();
  double slowest_rate = 1e9, fastest_rate = 0.0;
  int64_t shortest_span_ns = std::numeric_limits<int64_t>::max();
  for (size_t i = 0; i < observed.size(); ++i) {
    const Observed& o = observed[i];
    SCOPED_TRACE(i);
    ASSERT_EQ(o.messages, kMessages);
    EXPECT_TRUE(o.cycles_in_order);
    EXPECT_GT(o.last_cycle, o.first_cycle);
    EXPECT_GE(o.span_ns, (kMessages - 1) * kIntervalNs - 100'000'000)
        << "the server sent faster than the 1 ms interval";
    shortest_span_ns = std::min(shortest_span_ns, o.span_ns);
    slowest_rate = std::min(slowest_rate, o.messages / o.wall_s);
    fastest_rate = std::max(fastest_rate, o.messages / o.wall_s);
  }
  RecordProperty("slowest_stream_hz", std::to_string(slowest_rate));
  RecordProperty("fastest_stream_hz", std::to_string(fastest_rate));
  RecordProperty("shortest_snapshot_span_ms",
                 std::to_string(static_cast<double>(shortest_span_ns) * 1e-6));
  grpc::ClientContext ctx;
  v1::StreamStateRequest fast;
  fast.mutable_interval()->set_nanos(100'000);
  auto reader = stub_->StreamState(&ctx, fast);
  v1::StreamStateResponse msg;
  EXPECT_FALSE(reader->Read(&msg));
  const grpc::Status s = reader->Finish();
  EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("1 ms"));
}

TEST_F(MotionServiceTest, PlanIsADryRunWithPeaksAndSamples) {
  v1::PlanMotionRequest req;
  req.mutable_arc()->mutable_center()->set_y_mm(-155);
  req.mutable_arc()->set_turns(1);
  req.mutable_start()->CopyFrom(v1::JointAngles());
  const core::JointAngles start =
      core::InverseKinematics(geometry_, {20, -155}).value();
  req.mutable_start()->set_theta1_rad(start.theta1_rad);
  req.mutable_start()->set_theta4_rad(start.theta4_rad);
  req.mutable_limits()->set_tool_speed_mm_per_s(100);
  v1::PlanMotionResponse resp;
  const grpc::Status s = Call(&MotionService::Stub::PlanMotion, req, &resp);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_NEAR(resp.length(), 2 * M_PI * 20, 1e-9);
  EXPECT_NEAR(resp.peak_tool_speed_mm_per_s(), 100.0, 1e-6);
  EXPECT_GT(resp.samples_size(), 100);
  for (const auto& smp : resp.samples()) {
    ASSERT_NEAR(std::hypot(smp.tool().position().x_mm(),
                           smp.tool().position().y_mm() + 155),
                20.0, 1e-9);
  }
  EXPECT_EQ(Snapshot().last_motion_id, 0u);  // nothing moved
}

}  // namespace
}  // namespace d2delta::server
