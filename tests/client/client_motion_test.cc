// The C++ client's motion calls against the real server (simulated backend)
// on an ephemeral port: lease with heartbeat, enable, a line and a two-turn
// circle, the execution record and its CSV. Results are checked against
// independent truth: the circle's geometry, forward kinematics of the
// measured joints (the core called directly), and the Python client's CSV
// columns and number format written out literally.

#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/support/client_interceptor.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "d2delta/client/client.h"
#include "d2delta/client/record_csv.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/server/server.h"
#include "d2delta/util/error_info.h"
#include "tests/tracking_tolerance.h"

namespace d2delta::client {
namespace {

using d2delta::testing::kTrackingToleranceMm;

using ::testing::HasSubstr;

constexpr double kCenterX = 0.0, kCenterY = -155.0, kRadius = 20.0;

// Python's RECORD_CSV_COLUMNS (client/python/d2delta/_motion.py).
constexpr char kRecordHeader[] =
    "time_s,braking,planned_x_mm,planned_y_mm,planned_vx_mm_per_s,"
    "planned_vy_mm_per_s,planned_ax_mm_per_s2,planned_ay_mm_per_s2,"
    "measured_x_mm,measured_y_mm,measured_vx_mm_per_s,measured_vy_mm_per_s,"
    "measured_ax_mm_per_s2,measured_ay_mm_per_s2,commanded_theta1_rad,"
    "commanded_theta4_rad,measured_theta1_rad,measured_theta4_rad";

std::vector<std::string> Split(const std::string& text,
                               const std::string& separator) {
  std::vector<std::string> parts;
  size_t begin = 0;
  for (size_t end; (end = text.find(separator, begin)) != std::string::npos;
       begin = end + separator.size()) {
    parts.push_back(text.substr(begin, end - begin));
  }
  parts.push_back(text.substr(begin));
  return parts;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

class ClientMotionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("d2delta-client-motion-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    server::ServerSettings settings;
    settings.listen_address = "127.0.0.1:0";
    settings.state_dir = dir_.string();
    // As d2deltad's configuration does: the simulated robot starts at the
    // joints of (0, -155).
    settings.rest_position =
        core::InverseKinematics(geometry_, {0.0, -155.0}).value();
    server_ = server::Server::Start(settings, &log_).value();
    ClientOptions options;
    options.target = server_->address();
    client_ = std::make_unique<Client>(options);
  }
  void TearDown() override {
    client_.reset();
    server_.reset();
  }

  std::filesystem::path dir_;
  server::Logger log_{server::LogLevel::kWarning};
  std::unique_ptr<server::Server> server_;
  std::unique_ptr<Client> client_;
  core::RobotGeometry geometry_ = core::RobotGeometry::Default();
};

TEST_F(ClientMotionTest, LineThenTwoTurnsOfACircleFollowTheCircle) {
  Client& c = *client_;
  std::unique_ptr<Lease> lease = c.TakeLease("client_motion_test").value();
  EXPECT_EQ(c.lease_id(), lease->lease_id());
  EXPECT_EQ(lease->info().holder(), "client_motion_test");
  const v1::RobotState enabled = c.Enable().value();
  EXPECT_EQ(enabled.controller_state(), v1::CONTROLLER_STATE_IDLE);
  EXPECT_EQ(enabled.lease_holder(), "client_motion_test");

  const v1::MotionStatus line = c.Move(LineTo(20, -155)).value();
  EXPECT_EQ(line.kind(), "linear");
  EXPECT_EQ(line.outcome(), v1::MOTION_OUTCOME_SUCCEEDED);

  MoveOptions options;
  options.limits.set_tool_speed_mm_per_s(100);
  const v1::MotionStatus circle =
      c.Move(Circle(kCenterX, kCenterY, kRadius, 0.0, 2.0), options).value();
  EXPECT_EQ(circle.kind(), "arc");
  EXPECT_EQ(circle.outcome(), v1::MOTION_OUTCOME_SUCCEEDED);
  EXPECT_EQ(circle.end_reason(), "completed");
  // Two turns at <= 100 mm/s take more than 4 pi 20 / 100 = 2.5 s: five
  // times the lease's time to live, so the heartbeat kept it.
  EXPECT_GT(static_cast<double>(circle.planned_duration().seconds()) +
                circle.planned_duration().nanos() * 1e-9,
            4 * M_PI * kRadius / 100.0);
  EXPECT_TRUE(lease->heartbeat_status().ok()) << lease->heartbeat_status();

  const v1::GetExecutionRecordResponse record =
      c.Record(circle.motion_id()).value();
  EXPECT_EQ(record.motion().motion_id(), circle.motion_id());
  EXPECT_FALSE(record.truncated());
  ASSERT_GT(record.samples_size(), 2000);
  double max_off_circle_mm = 0.0;
  for (const v1::RecordSample& s : record.samples()) {
    const v1::ToolPoint& m = s.measured_tool().position();
    max_off_circle_mm = std::max(
        max_off_circle_mm,
        std::fabs(std::hypot(m.x_mm() - kCenterX, m.y_mm() - kCenterY) -
                  kRadius));
    // The measured tool point is FK of the measured joints.
    const core::Configuration fk =
        core::ForwardKinematics(geometry_,
                                {s.measured_joints().position().theta1_rad(),
                                 s.measured_joints().position().theta4_rad()})
            .value();
    EXPECT_NEAR(m.x_mm(), fk.tool.x_mm, 1e-9);
    EXPECT_NEAR(m.y_mm(), fk.tool.y_mm, 1e-9);
  }
  EXPECT_LT(max_off_circle_mm, kTrackingToleranceMm);
  // Lag along the path (which stays on the circle) is the larger part.
  EXPECT_GT(MaxPositionErrorMm(record), 0.0);
  EXPECT_LT(MaxPositionErrorMm(record), 5.0);

  // The CSV: Python's header, one row per sample, numbers that read back.
  const std::string path = (dir_ / "circle.csv").string();
  ASSERT_TRUE(WriteRecordCsv(record, path).ok());
  const std::vector<std::string> lines = Split(ReadFile(path), "\r\n");
  ASSERT_EQ(lines.size(), static_cast<size_t>(record.samples_size()) + 2);
  EXPECT_EQ(lines.front(), kRecordHeader);
  EXPECT_EQ(lines.back(), "");  // the last row ends with "\r\n" too
  for (int i = 0; i < record.samples_size(); ++i) {
    const std::vector<std::string> fields =
        Split(lines[static_cast<size_t>(i) + 1], ",");
    ASSERT_EQ(fields.size(), 18u) << "row " << i;
    const v1::RecordSample& s = record.samples(i);
    EXPECT_EQ(std::strtod(fields[0].c_str(), nullptr), s.time_s());
    EXPECT_EQ(fields[1], s.braking() ? "1" : "0");
    EXPECT_EQ(std::strtod(fields[8].c_str(), nullptr),
              s.measured_tool().position().x_mm());
    EXPECT_EQ(std::strtod(fields[17].c_str(), nullptr),
              s.measured_joints().position().theta4_rad());
  }
  lease->Release();
  EXPECT_EQ(c.lease_id(), "");
}

TEST_F(ClientMotionTest, MovesNeedTheLeaseAndReleasingItStopsTheMotion) {
  Client& c = *client_;
  const absl::Status no_lease = c.Move(LineTo(20, -155)).status();
  EXPECT_EQ(no_lease.code(), absl::StatusCode::kFailedPrecondition);
  // The server's reason, typed.
  EXPECT_EQ(ReasonOf(no_lease), v1::ERROR_REASON_LEASE_REQUIRED);
  EXPECT_EQ(ReasonName(ReasonOf(no_lease)), "LEASE_REQUIRED");
  EXPECT_EQ(ReasonOf(absl::OkStatus()), v1::ERROR_REASON_UNSPECIFIED);
  EXPECT_EQ(c.Stop(3).status().code(), absl::StatusCode::kInvalidArgument);

  std::unique_ptr<Lease> lease = c.TakeLease("first").value();
  // A second holder is refused while the lease is live.
  ClientOptions other_options;
  other_options.target = server_->address();
  Client other(other_options);
  const absl::Status held = other.TakeLease("second").status();
  EXPECT_THAT(std::string(held.message()), HasSubstr("first"));
  EXPECT_EQ(ReasonOf(held), v1::ERROR_REASON_LEASE_HELD);
  EXPECT_EQ(util::ErrorMetadata(held).at("holder"), "first");
  ASSERT_TRUE(c.Enable().ok());
  MoveOptions slow;
  slow.limits.set_tool_speed_mm_per_s(10);
  slow.wait = false;
  const v1::MotionStatus started = c.Move(LineTo(20, -155), slow).value();
  lease->Release();
  const v1::MotionStatus ended =
      c.Wait(started.motion_id(), absl::Seconds(10), /*check=*/false).value();
  EXPECT_EQ(ended.outcome(), v1::MOTION_OUTCOME_STOPPED);
  const absl::Status checked = OutcomeStatus(ended);
  EXPECT_EQ(checked.code(), absl::StatusCode::kAborted);
  EXPECT_THAT(std::string(checked.message()),
              HasSubstr("MOTION_OUTCOME_STOPPED"));
  EXPECT_EQ(c.Wait(started.motion_id()).status().code(),
            absl::StatusCode::kAborted);
}

TEST_F(ClientMotionTest, PlanStateAndStopNeedNoLease) {
  Client& c = *client_;
  PlanOptions options;
  options.limits.set_tool_speed_mm_per_s(50);
  const core::JointAngles home =
      core::InverseKinematics(geometry_, {0.0, -155.0}).value();
  options.start.emplace();
  options.start->set_theta1_rad(home.theta1_rad);
  options.start->set_theta4_rad(home.theta4_rad);
  const v1::PlanMotionResponse plan = c.Plan(LineTo(20, -155), options).value();
  EXPECT_NEAR(plan.length(), 20.0, 1e-9);
  EXPECT_LE(plan.peak_tool_speed_mm_per_s(), 50.0 * (1 + 1e-6));
  ASSERT_GT(plan.samples_size(), 10);
  const std::vector<std::string> lines = Split(PlanCsv(plan), "\r\n");
  EXPECT_EQ(lines.front(),
            "time_s,x_mm,y_mm,vx_mm_per_s,vy_mm_per_s,theta1_rad,theta4_rad");
  EXPECT_EQ(lines.size(), static_cast<size_t>(plan.samples_size()) + 2);
  EXPECT_TRUE(c.Plan(JointsTo(0.1, -0.1)).ok());
  EXPECT_EQ(c.Plan(LineTo(0, -300)).status().code(),
            absl::StatusCode::kOutOfRange);

  const v1::RobotState state = c.State().value();
  EXPECT_EQ(state.controller_state(), v1::CONTROLLER_STATE_DISABLED);
  EXPECT_NEAR(state.tool().y_mm(), -155.0, 0.01);
  EXPECT_TRUE(c.Stop().ok());
  EXPECT_TRUE(c.Disable().ok());

  v1::StreamStateRequest request;
  request.mutable_interval()->set_nanos(2'000'000);
  std::unique_ptr<StateStream> stream = c.StreamState(request);
  v1::RobotState s;
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(stream->Read(&s));
  stream->Cancel();
  while (stream->Read(&s)) {
  }
  EXPECT_TRUE(stream->Finish().ok());
}

// Polls `done` every 2 ms until it holds or 30 s passed (generous: it fails
// a hang, not a slow machine).
template <typename F>
bool PollUntil(F done) {
  const auto give_up =
      std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < give_up) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return done();
}

// The C++ JogStream: a fed jog moves theta1 at the jog speed (10 % of
// 4 rad/s) for as long as the server ran it, and ends OK after the
// half-close; a jog left unfed ends ABORTED by the deadman; the override
// shows in the state.
TEST_F(ClientMotionTest, JogStreamAndSpeedOverride) {
  Client& c = *client_;
  std::unique_ptr<Lease> lease = c.TakeLease("client_jog_test").value();
  ASSERT_TRUE(c.Enable().ok());
  const v1::RobotState before = c.State().value();
  const auto window_start = std::chrono::steady_clock::now();
  const double q0 = before.commanded_joints().theta1_rad();
  // A command every 20 ms against the 200 ms deadman: a stall of this
  // thread would have to last nine feeds to end the jog early.
  constexpr int kFeeds = 50;  // about 1 s
  std::unique_ptr<JogStream> jog = c.Jog(v1::JOG_MODE_JOINT, "", 1.0, 0.0);
  for (int i = 0; i < kFeeds; ++i) {
    ASSERT_TRUE(jog->Send(1.0, 0.0));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const absl::StatusOr<v1::JogResponse> done = jog->Finish();
  const uint64_t cycles_run = c.State().value().cycle() - before.cycle();
  const double window_s = std::chrono::duration<double>(
                              std::chrono::steady_clock::now() - window_start)
                              .count();
  ASSERT_TRUE(done.ok()) << done.status();
  EXPECT_EQ(done->end_reason(), "client ended the jog");
  EXPECT_EQ(done->commands(), kFeeds + 1);
  // Against the server's own account of the jog, not this thread's clock:
  // `duration` runs from the call's start to rest. The jog moves at v while
  // fed; its jerk-limited ramp up falls short of v t by exactly what the
  // brake (the same ramp mirrored) travels, so the travel is v times the
  // time from its start to the half-close, which is the duration less the
  // brake's T and less the latencies at either end (the call's first
  // message reaching the loop, the server noticing the rest).
  const server::MotionSettings settings;  // what the test's server runs
  const double v =
      settings.jog_speed_fraction * settings.limits.joint_velocity_rad_per_s;
  const double a = settings.jog_speed_fraction *
                   settings.limits.joint_acceleration_rad_per_s2;
  const double j =
      settings.jog_speed_fraction * settings.limits.joint_jerk_rad_per_s3;
  ASSERT_GT(v, a * a / j);  // the ramp reaches its acceleration limit
  const double brake_s = v / a + a / j;
  const double duration_s = static_cast<double>(done->duration().seconds()) +
                            done->duration().nanos() * 1e-9;
  const double travel = done->final_joints().theta1_rad() - q0;
  // The loop advances a jog by one period per cycle and never runs faster
  // than its period (late cycles are skipped, not caught up): no more than
  // v (duration - brake), give or take a cycle at each end.
  EXPECT_LE(travel, v * (duration_s - brake_s) + 0.002);
  // Skipped cycles (VM pauses, a loaded machine) lose travel: counted, not
  // guessed. At most window - cycles run x period of the jog's time had no
  // cycle (the window holds the jog). The latencies at either end are
  // milliseconds; 0.1 s of them holds by construction; a jog much slower
  // than v, or cut short, fails. (A fixed 0.1 s for both failed once in CI
  // on a loaded machine: 0.4024 vs 0.4030 rad.)
  const double skipped_s =
      std::max(0.0, window_s - static_cast<double>(cycles_run) /
                                   settings.controller.cycle_hz);
  EXPECT_GE(travel, v * (duration_s - brake_s - skipped_s - 0.1));
  RecordProperty("jog_skipped_s", std::to_string(skipped_s));
  RecordProperty("jog_duration_s", std::to_string(duration_s));
  RecordProperty("jog_travel_rad", std::to_string(travel));
  EXPECT_NEAR(c.State().value().commanded_joints().theta1_rad(),
              done->final_joints().theta1_rad(), 1e-12);

  // Unfed: nothing is sent (which would re-arm the deadman) and the stream
  // is not half-closed (which would end the jog) until the server has run
  // the jog and ended it by itself; no sleep decides that.
  const double q1 = done->final_joints().theta1_rad();
  std::unique_ptr<JogStream> unfed = c.Jog(v1::JOG_MODE_JOINT, "", -1.0, 0.0);
  ASSERT_TRUE(PollUntil([&] {
    const absl::StatusOr<v1::RobotState> s = c.State();
    return s.ok() && s->active_jog_id() == 0 &&
           s->controller_state() == v1::CONTROLLER_STATE_IDLE &&
           s->commanded_joints().theta1_rad() < q1 - 1e-3;  // it did move
  }));
  const absl::StatusOr<v1::JogResponse> lapsed = unfed->Finish();
  EXPECT_EQ(lapsed.status().code(), absl::StatusCode::kAborted);
  EXPECT_THAT(lapsed.status().message(), HasSubstr("deadman"));

  EXPECT_TRUE(c.SetSpeedOverride(40).ok());
  EXPECT_DOUBLE_EQ(c.State().value().speed_override_percent(), 40.0);
  EXPECT_EQ(c.SetSpeedOverride(101).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(c.SetSpeedOverride(100).ok());
  EXPECT_TRUE(lease->heartbeat_status().ok()) << lease->heartbeat_status();
}

// The lease heartbeat against renewals made to fail on the client's side
// (an interceptor on its channel answers them itself, without the server):
// which failures it retries, for how long, and which end it. Deterministic:
// the failures are chosen, not provoked by load.
class RenewalFaults {
 public:
  // The next renewals fail with these codes, in order; then, with
  // `fail_all`, every one fails with UNAVAILABLE.
  void FailNext(std::vector<grpc::StatusCode> codes) {
    std::lock_guard<std::mutex> lock(mu_);
    next_.insert(next_.end(), codes.begin(), codes.end());
  }
  void FailAll() {
    std::lock_guard<std::mutex> lock(mu_);
    fail_all_ = true;
  }
  // The code for the renewal being sent, or OK to let it through.
  grpc::StatusCode Take() {
    std::lock_guard<std::mutex> lock(mu_);
    ++renewals_;
    if (!next_.empty()) {
      const grpc::StatusCode code = next_.front();
      next_.erase(next_.begin());
      return code;
    }
    return fail_all_ ? grpc::StatusCode::UNAVAILABLE : grpc::StatusCode::OK;
  }
  void NoteAnswered(bool ok) {
    std::lock_guard<std::mutex> lock(mu_);
    if (ok) ++renewed_;
  }
  int pending() const {
    std::lock_guard<std::mutex> lock(mu_);
    return static_cast<int>(next_.size());
  }
  int renewed() const {
    std::lock_guard<std::mutex> lock(mu_);
    return renewed_;
  }

 private:
  mutable std::mutex mu_;
  std::vector<grpc::StatusCode> next_;
  bool fail_all_ = false;
  int renewals_ = 0, renewed_ = 0;
};

class FailingRenewal final : public grpc::experimental::Interceptor {
 public:
  explicit FailingRenewal(std::shared_ptr<RenewalFaults> faults)
      : faults_(std::move(faults)) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* m) override {
    using Hook = grpc::experimental::InterceptionHookPoints;
    if (m->QueryInterceptionHookPoint(Hook::PRE_SEND_INITIAL_METADATA)) {
      code_ = faults_->Take();
      if (code_ != grpc::StatusCode::OK) {
        m->Hijack();  // answered here, below; the server never sees it
        return;
      }
    }
    if (code_ != grpc::StatusCode::OK) {
      if (m->QueryInterceptionHookPoint(Hook::PRE_RECV_MESSAGE)) {
        m->FailHijackedRecvMessage();
      }
      if (m->QueryInterceptionHookPoint(Hook::PRE_RECV_STATUS)) {
        *m->GetRecvStatus() = grpc::Status(code_, "injected by the test");
      }
    } else if (m->QueryInterceptionHookPoint(Hook::POST_RECV_STATUS)) {
      faults_->NoteAnswered(m->GetRecvStatus()->ok());
    }
    m->Proceed();
  }

 private:
  std::shared_ptr<RenewalFaults> faults_;
  grpc::StatusCode code_ = grpc::StatusCode::OK;
};

class FailingRenewals final
    : public grpc::experimental::ClientInterceptorFactoryInterface {
 public:
  explicit FailingRenewals(std::shared_ptr<RenewalFaults> faults)
      : faults_(std::move(faults)) {}
  grpc::experimental::Interceptor* CreateClientInterceptor(
      grpc::experimental::ClientRpcInfo* info) override {
    if (std::string(info->method()) != "/d2delta.v1.MotionService/RenewLease")
      return nullptr;
    return new FailingRenewal(faults_);
  }

 private:
  std::shared_ptr<RenewalFaults> faults_;
};

class LeaseHeartbeatTest : public ClientMotionTest {
 protected:
  void SetUp() override {
    ClientMotionTest::SetUp();
    std::vector<
        std::unique_ptr<grpc::experimental::ClientInterceptorFactoryInterface>>
        interceptors;
    interceptors.push_back(std::make_unique<FailingRenewals>(faults_));
    faulty_ = std::make_unique<Client>(
        grpc::experimental::CreateCustomChannelWithInterceptors(
            server_->address(), grpc::InsecureChannelCredentials(),
            grpc::ChannelArguments(), std::move(interceptors)),
        absl::Seconds(10));
  }
  void TearDown() override {
    faulty_.reset();
    ClientMotionTest::TearDown();
  }
  // Who holds the lease, as the server sees it ("" when it lapsed).
  std::string Holder() { return client_->State().value().lease_holder(); }

  std::shared_ptr<RenewalFaults> faults_ = std::make_shared<RenewalFaults>();
  std::unique_ptr<Client> faulty_;
};

// Renewals that do not get through are retried: the lease survives them.
// The old heartbeat gave up after the first.
TEST_F(LeaseHeartbeatTest, RenewalsThatDoNotGetThroughAreRetried) {
  faults_->FailNext({grpc::StatusCode::DEADLINE_EXCEEDED,
                     grpc::StatusCode::UNAVAILABLE,
                     grpc::StatusCode::DEADLINE_EXCEEDED});
  // A 1 s ttl: the first renewal is due at 1/3 s, and the three failures
  // (answered at once, 10 ms apart) leave most of the other 2/3 s.
  std::unique_ptr<Lease> lease =
      faulty_->TakeLease("flaky", absl::Seconds(1)).value();
  // Counted, not timed: the failures were used up, and three renewals got
  // through after them (each one the server's answer to a live lease).
  ASSERT_TRUE(PollUntil([&] {
    return (faults_->pending() == 0 && faults_->renewed() >= 3) ||
           !lease->heartbeat_status().ok();
  }));
  EXPECT_TRUE(lease->heartbeat_status().ok()) << lease->heartbeat_status();
  EXPECT_EQ(lease->renewal_retries(), 3);
  EXPECT_EQ(Holder(), "flaky");
  lease->Release();
  EXPECT_EQ(Holder(), "");
}

// An answer about the lease itself ends the heartbeat at once.
TEST_F(LeaseHeartbeatTest, ADefinitiveAnswerEndsTheHeartbeatAtOnce) {
  faults_->FailNext({grpc::StatusCode::FAILED_PRECONDITION});
  std::unique_ptr<Lease> lease =
      faulty_->TakeLease("refused", absl::Seconds(1)).value();
  ASSERT_TRUE(PollUntil([&] { return !lease->heartbeat_status().ok(); }));
  EXPECT_EQ(lease->heartbeat_status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(lease->renewal_retries(), 0);
  // Not renewed, the lease lapses on the server.
  EXPECT_TRUE(PollUntil([&] { return Holder().empty(); }));
}

// Failing for good: it keeps trying until the lease would have lapsed (by
// its own conservative count, from when the acquire was sent), then gives
// up with the last failure, and the server's lease lapses.
TEST_F(LeaseHeartbeatTest, RetriesGiveUpOnlyWhenTheLeaseWouldHaveLapsed) {
  faults_->FailAll();
  const auto before = std::chrono::steady_clock::now();
  std::unique_ptr<Lease> lease =
      faulty_->TakeLease("cut-off", absl::Seconds(1)).value();
  ASSERT_TRUE(PollUntil([&] { return !lease->heartbeat_status().ok(); }));
  // Seen after it gave up, which it did not do before acquire + ttl.
  EXPECT_GE(std::chrono::steady_clock::now() - before, std::chrono::seconds(1));
  EXPECT_EQ(lease->heartbeat_status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(lease->heartbeat_status().message()),
              HasSubstr("no renewal got through within the lease's ttl"));
  EXPECT_GE(lease->renewal_retries(), 1);
  RecordProperty("renewal_retries", std::to_string(lease->renewal_retries()));
  EXPECT_TRUE(PollUntil([&] { return Holder().empty(); }));
}

TEST(RecordCsvTest, NumbersAreWrittenAsPythonsRepr) {
  // Expected strings from Python 3's repr().
  const struct {
    double value;
    const char* text;
  } cases[] = {
      {0.0, "0.0"},
      {-0.0, "-0.0"},
      {1e-05, "1e-05"},
      {0.0001, "0.0001"},
      {1e16, "1e+16"},
      {1e15, "1000000000000000.0"},
      {123456789012345680.0, "1.2345678901234568e+17"},
      {5e-324, "5e-324"},
      {-155.0, "-155.0"},
      {0.1, "0.1"},
      {1.0 / 3.0, "0.3333333333333333"},
      {2.5e-7, "2.5e-07"},
      {1.7976931348623157e308, "1.7976931348623157e+308"},
      {12345.678, "12345.678"},
      {std::nan(""), "nan"},
      {-INFINITY, "-inf"},
  };
  for (const auto& c : cases) {
    EXPECT_EQ(FormatCsvNumber(c.value), c.text);
  }
}

}  // namespace
}  // namespace d2delta::client
