// Integration tests: the real server on an ephemeral port, reached through a
// real channel by the C++ client. Results are compared with the core called
// directly (the core itself is tested against the paper and analytic truth).

#include "d2delta/server/server.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <random>
#include <thread>
#include <vector>

#include "d2delta/client/client.h"
#include "d2delta/core/differential.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/path_check.h"
#include "d2delta/core/workspace.h"
#include "d2delta/core/workspace_boundary.h"
#include "d2delta/util/error_info.h"
#include "google/rpc/error_details.pb.h"
#include "google/rpc/status.pb.h"

namespace d2delta::server {
namespace {

using ::testing::HasSubstr;

class ServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    state_dir_ = new std::string(
        (std::filesystem::temp_directory_path() / "d2delta-server-test")
            .string());
    ServerSettings settings;
    settings.listen_address = "127.0.0.1:0";
    settings.state_dir = *state_dir_;
    settings.max_batch_points = 1000;
    settings.max_grid_cells = 5000;
    log_ = new Logger(LogLevel::kWarning);
    server_ = Server::Start(settings, log_).value().release();
  }
  static void TearDownTestSuite() {
    delete server_;
    delete log_;
    delete state_dir_;
  }

  client::Client Client() {
    client::ClientOptions options;
    options.target = server_->address();
    return client::Client(options);
  }

  static Server* server_;
  static Logger* log_;
  static std::string* state_dir_;
  core::RobotGeometry geometry_ = core::RobotGeometry::Default();
};

Server* ServerTest::server_ = nullptr;
Logger* ServerTest::log_ = nullptr;
std::string* ServerTest::state_dir_ = nullptr;

TEST_F(ServerTest, BindsAnEphemeralPortAndIsHealthy) {
  EXPECT_GT(server_->port(), 0);
  client::Client c = Client();
  EXPECT_EQ(c.Health().value(), "SERVING");
  EXPECT_EQ(c.Health("d2delta.v1.WorkspaceService").value(), "SERVING");
  EXPECT_EQ(c.Health("no.such.Service").status().code(),
            absl::StatusCode::kNotFound);
}

TEST_F(ServerTest, RobotInfoDescribesTheGeometryInUse) {
  const v1::GetRobotInfoResponse info = Client().GetRobotInfo().value();
  EXPECT_EQ(info.geometry().l2_mm(), geometry_.l2_mm());
  EXPECT_EQ(info.geometry().limits().theta1_max_rad(),
            geometry_.limits().theta1_max_rad);
  EXPECT_EQ(info.geometry_source(), "config");
  EXPECT_EQ(info.backend(), "sim");
  EXPECT_EQ(info.max_batch_points(), 1000);
  EXPECT_FALSE(info.build().version().empty());
  EXPECT_GT(info.start_time().seconds(), 0);
}

TEST_F(ServerTest, ForwardKinematicsEqualsTheCore) {
  const v1::ForwardKinematicsResponse r = Client().Fk(0.2, -0.1).value();
  const core::Configuration c =
      core::ForwardKinematics(geometry_, {0.2, -0.1}).value();
  EXPECT_EQ(r.configuration().tool().x_mm(), c.tool.x_mm);
  EXPECT_EQ(r.configuration().tool().y_mm(), c.tool.y_mm);
  EXPECT_EQ(r.configuration().theta2_rad(), c.theta2_rad);
  EXPECT_EQ(r.configuration().assembly_mode(), v1::ASSEMBLY_MODE_DOWN);
  EXPECT_TRUE(r.within_limits());
  // Beyond a limit FK still answers, and says so.
  const v1::ForwardKinematicsResponse beyond = Client().Fk(1.0, 0.0).value();
  EXPECT_FALSE(beyond.within_limits());
  EXPECT_THAT(beyond.limit_violation(), HasSubstr("theta1_rad = 1"));
  // The other assembly mode on request.
  v1::ForwardKinematicsRequest up;
  up.mutable_joints()->set_theta1_rad(0.1);
  up.set_assembly_mode(v1::ASSEMBLY_MODE_UP);
  EXPECT_EQ(Client().ForwardKinematics(up)->configuration().assembly_mode(),
            v1::ASSEMBLY_MODE_UP);
}

TEST_F(ServerTest, InverseKinematicsInEachForm) {
  client::Client c = Client();
  const v1::InverseKinematicsResponse checked = c.Ik(10, -150).value();
  ASSERT_EQ(checked.solutions_size(), 1);
  EXPECT_NEAR(checked.solutions(0).joints().theta1_rad(), -0.367604772570,
              5e-13);
  v1::InverseKinematicsRequest all;
  all.mutable_tool()->set_x_mm(10);
  all.mutable_tool()->set_y_mm(-150);
  all.set_all_solutions(true);
  EXPECT_EQ(c.InverseKinematics(all)->solutions_size(), 4);
  v1::InverseKinematicsRequest mode = all;
  mode.set_all_solutions(false);
  mode.mutable_working_mode()->set_left(v1::ELBOW_MODE_IN);
  const v1::InverseKinematicsResponse in = c.InverseKinematics(mode).value();
  ASSERT_EQ(in.solutions_size(), 1);
  EXPECT_EQ(in.solutions(0).working_mode().left(), v1::ELBOW_MODE_IN);
  EXPECT_EQ(in.solutions(0).working_mode().right(), v1::ELBOW_MODE_OUT);
  EXPECT_FALSE(in.solutions(0).within_limits());
  // all_solutions with a mode is contradictory.
  mode.set_all_solutions(true);
  const absl::Status s = c.InverseKinematics(mode).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(util::ErrorField(s), "working_mode");
}

TEST_F(ServerTest, InvalidInputCarriesBadRequestDetails) {
  // Raw stub, to see the wire-level details.
  auto stub = v1::KinematicsService::NewStub(Client().channel());
  grpc::ClientContext ctx;
  v1::InverseKinematicsRequest request;
  request.mutable_tool()->set_x_mm(std::nan(""));
  v1::InverseKinematicsResponse response;
  const grpc::Status s = stub->InverseKinematics(&ctx, request, &response);
  ASSERT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(s.error_message(), HasSubstr("tool.x_mm = nan"));
  google::rpc::Status details;
  ASSERT_TRUE(details.ParseFromString(s.error_details()));
  EXPECT_EQ(details.code(),
            static_cast<int>(grpc::StatusCode::INVALID_ARGUMENT));
  bool has_info = false, has_bad_request = false;
  for (const auto& any : details.details()) {
    google::rpc::ErrorInfo info;
    google::rpc::BadRequest bad;
    if (any.UnpackTo(&info)) {
      has_info = true;
      EXPECT_EQ(info.reason(), "NOT_FINITE");
      EXPECT_EQ(info.domain(), "d2delta.v1");
      EXPECT_EQ(info.metadata().at("field"), "tool.x_mm");
    } else if (any.UnpackTo(&bad)) {
      has_bad_request = true;
      ASSERT_EQ(bad.field_violations_size(), 1);
      EXPECT_EQ(bad.field_violations(0).field(), "tool.x_mm");
    }
  }
  EXPECT_TRUE(has_info);
  EXPECT_TRUE(has_bad_request);
}

TEST_F(ServerTest, ErrorsHaveTheDocumentedCodes) {
  client::Client c = Client();
  struct Case {
    absl::Status status;
    absl::StatusCode code;
    const char* field;
  } cases[] = {
      {c.Fk(INFINITY, 0).status(), absl::StatusCode::kInvalidArgument,
       "joints.theta1_rad"},
      {c.Ik(0, -300).status(), absl::StatusCode::kOutOfRange, ""},
      {c.Ik(1e308, 1e308).status(), absl::StatusCode::kOutOfRange, ""},
      {[&] {
         v1::ForwardKinematicsRequest r;
         r.set_assembly_mode(static_cast<v1::AssemblyMode>(9));
         return c.ForwardKinematics(r).status();
       }(),
       absl::StatusCode::kInvalidArgument, "assembly_mode"},
      {[&] {
         v1::ComputeJacobianRequest r;
         r.mutable_margins()->set_type1_rad(-1);
         return c.ComputeJacobian(r).status();
       }(),
       absl::StatusCode::kInvalidArgument, "margins.type1_rad"},
      {c.BatchInverseKinematics({}).status(),
       absl::StatusCode::kInvalidArgument, "x_mm"},
      {[&] {
         v1::BatchInverseKinematicsRequest r;
         for (int i = 0; i < 1001; ++i) {
           r.add_x_mm(0);
           r.add_y_mm(-150);
         }
         return c.BatchInverseKinematics(r).status();
       }(),
       absl::StatusCode::kInvalidArgument, "x_mm"},
      {[&] {
         v1::SampleWorkspaceGridRequest r;
         r.mutable_region()->set_x_max_mm(100);
         r.mutable_region()->set_y_max_mm(100);
         r.set_cell_mm(0.1);  // 1e6 cells > 5000
         return c.SampleWorkspaceGrid(r).status();
       }(),
       absl::StatusCode::kInvalidArgument, ""},
      {[&] {
         v1::CheckArcRequest r;
         r.set_radius_mm(-1);
         return c.CheckArc(r).status();
       }(),
       absl::StatusCode::kInvalidArgument, ""},
      {[&] {
         v1::GetWorkspaceBoundaryRequest r;
         r.set_vertex_spacing_mm(0.001);
         return c.GetWorkspaceBoundary(r).status();
       }(),
       absl::StatusCode::kInvalidArgument, "vertex_spacing_mm"},
  };
  for (const Case& k : cases) {
    EXPECT_EQ(k.status.code(), k.code) << k.status;
    if (*k.field) {
      EXPECT_EQ(util::ErrorField(k.status), k.field) << k.status;
    }
  }
}

TEST_F(ServerTest, JacobianAndMotionMapsEqualTheCore) {
  client::Client c = Client();
  v1::ComputeJacobianRequest jr;
  jr.mutable_joints()->set_theta1_rad(-M_PI / 2);
  jr.mutable_joints()->set_theta4_rad(M_PI / 2);
  const v1::ComputeJacobianResponse j = c.ComputeJacobian(jr).value();
  EXPECT_NEAR(j.singularity().condition_number(), 9.70, 0.005);
  EXPECT_EQ(j.singularity().classification(), v1::SINGULARITY_CLASS_REGULAR);
  const core::Matrix2 expected =
      core::ToolJacobian(geometry_, core::JointAngles{-M_PI / 2, M_PI / 2})
          .value();
  EXPECT_EQ(j.tool_jacobian_mm_per_rad().m01(), expected.m01);

  v1::ForwardMotionRequest fm;
  fm.mutable_joint_motion()->mutable_position()->set_theta1_rad(0.1);
  fm.mutable_joint_motion()->mutable_velocity()->set_theta1_rad_per_s(1.0);
  fm.mutable_joint_motion()->mutable_acceleration()->set_theta4_rad_per_s2(2.0);
  const v1::ToolMotion tm = c.ForwardMotion(fm)->tool_motion();
  v1::InverseMotionRequest im;
  *im.mutable_tool_motion() = tm;
  const v1::JointMotion back = c.InverseMotion(im)->joint_motion();
  EXPECT_NEAR(back.position().theta1_rad(), 0.1, 1e-12);
  EXPECT_NEAR(back.velocity().theta1_rad_per_s(), 1.0, 1e-10);
  EXPECT_NEAR(back.acceleration().theta4_rad_per_s2(), 2.0, 1e-8);
}

TEST_F(ServerTest, BatchCallsAndStreamEqualTheCore) {
  client::Client c = Client();
  v1::BatchInverseKinematicsRequest ik;
  v1::BatchForwardKinematicsRequest fk;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> ux(-150, 150), uy(-220, -80);
  for (int i = 0; i < 1000; ++i) {
    ik.add_x_mm(ux(rng));
    ik.add_y_mm(uy(rng));
  }
  const v1::BatchInverseKinematicsResponse r =
      c.BatchInverseKinematics(ik).value();
  ASSERT_EQ(r.statuses_size(), 1000);
  int ok = 0;
  for (int i = 0; i < 1000; ++i) {
    absl::StatusOr<core::JointAngles> q =
        core::InverseKinematics(geometry_, {ik.x_mm(i), ik.y_mm(i)});
    ASSERT_EQ(q.ok(), r.statuses(i) == v1::POINT_STATUS_OK) << i;
    if (!q.ok()) continue;
    ++ok;
    EXPECT_NEAR(r.theta1_rad(i), q->theta1_rad, 1e-12);
    fk.add_theta1_rad(r.theta1_rad(i));
    fk.add_theta4_rad(r.theta4_rad(i));
  }
  EXPECT_GT(ok, 200);
  const v1::BatchForwardKinematicsResponse back =
      c.BatchForwardKinematics(fk).value();
  for (int i = 0, k = 0; i < 1000; ++i) {
    if (r.statuses(i) != v1::POINT_STATUS_OK) continue;
    EXPECT_NEAR(back.x_mm(k), ik.x_mm(i), 1e-9);
    EXPECT_NEAR(back.y_mm(k), ik.y_mm(i), 1e-9);
    ++k;
  }

  grpc::ClientContext ctx;
  auto stream = c.kinematics_stub().StreamInverseKinematics(&ctx);
  for (int chunk = 0; chunk < 5; ++chunk) {
    v1::StreamInverseKinematicsRequest req;
    req.add_x_mm(10.0 * chunk);
    req.add_y_mm(-150);
    ASSERT_TRUE(stream->Write(req));
    v1::StreamInverseKinematicsResponse resp;
    ASSERT_TRUE(stream->Read(&resp));
    const core::JointAngles q =
        core::InverseKinematics(geometry_, {10.0 * chunk, -150}).value();
    EXPECT_NEAR(resp.theta1_rad(0), q.theta1_rad, 1e-12);
  }
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
}

TEST_F(ServerTest, WorkspaceCallsEqualTheCore) {
  client::Client c = Client();
  v1::CheckReachabilityRequest rr;
  rr.mutable_tool()->set_x_mm(0);
  rr.mutable_tool()->set_y_mm(-300);
  const v1::CheckReachabilityResponse reach = c.CheckReachability(rr).value();
  EXPECT_FALSE(reach.reachable());
  EXPECT_EQ(reach.failure(), v1::REACH_FAILURE_LEFT_BEYOND_REACH);
  EXPECT_NEAR(reach.excess(), 90.732, 1e-3);

  const v1::GetWorkspaceExtremesResponse ext = c.GetWorkspaceExtremes().value();
  ASSERT_EQ(ext.corners_size(), 4);
  EXPECT_EQ(ext.corners(3).name(), "D");
  EXPECT_NEAR(ext.corners(3).tool().y_mm(), -208.8715, 1e-4);

  const v1::GetWorkspaceBoundaryResponse b = c.GetWorkspaceBoundary({}).value();
  EXPECT_NEAR(b.area_mm2(),
              core::TraceWorkspaceBoundary(geometry_, {})->area_mm2, 1e-9);
  EXPECT_EQ(b.holes_size(), 0);

  const v1::GetInscribedRectangleResponse rect =
      c.GetInscribedRectangle({}).value();
  EXPECT_NEAR(rect.area_mm2(), 10403.4, 1.0);

  v1::SampleWorkspaceGridRequest gr;
  gr.mutable_region()->set_x_min_mm(-140);
  gr.mutable_region()->set_x_max_mm(140);
  gr.mutable_region()->set_y_min_mm(-215);
  gr.mutable_region()->set_y_max_mm(-85);
  gr.set_cell_mm(5);
  const v1::SampleWorkspaceGridResponse grid =
      c.SampleWorkspaceGrid(gr).value();
  EXPECT_EQ(grid.columns() * grid.rows(), grid.cells_size());
  EXPECT_GT(grid.reachable_cells(), 600);

  v1::CheckSegmentRequest seg;
  seg.mutable_start()->set_y_mm(-155);
  seg.mutable_end()->set_y_mm(-250);
  const v1::PathCheckResult s = c.CheckSegment(seg)->result();
  EXPECT_FALSE(s.inside());
  EXPECT_NEAR(s.violation_point().y_mm(), -208.8715, 1e-4);

  v1::CheckArcRequest arc;
  arc.mutable_center()->set_y_mm(-155);
  arc.set_radius_mm(20);
  arc.set_sweep_rad(4 * M_PI);
  EXPECT_TRUE(c.CheckArc(arc)->result().inside());
}

// 32 client threads x 5000 mixed calls: no error, every answer equal to
// the core's.
TEST_F(ServerTest, ConcurrentClientsGetTheCoresAnswers) {
  constexpr int kThreads = 32;
  constexpr int kCalls = 5000;
  std::atomic<int> errors{0}, mismatches{0}, calls{0};
  std::vector<std::thread> threads;
  const auto channel = Client().channel();
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      client::Client c(channel, absl::Seconds(30));
      std::mt19937_64 rng(100 + t);
      std::uniform_real_distribution<double> u1(-1.5, 0.7), u4(-0.7, 1.5);
      for (int i = 0; i < kCalls; ++i) {
        const core::JointAngles q = {u1(rng), u4(rng)};
        const core::Configuration pose =
            core::ForwardKinematics(geometry_, q).value();
        switch (i % 3) {
          case 0: {
            absl::StatusOr<v1::ForwardKinematicsResponse> r =
                c.Fk(q.theta1_rad, q.theta4_rad);
            if (!r.ok()) {
              ++errors;
            } else if (r->configuration().tool().x_mm() != pose.tool.x_mm) {
              ++mismatches;
            }
            break;
          }
          case 1: {
            absl::StatusOr<v1::InverseKinematicsResponse> r =
                c.Ik(pose.tool.x_mm, pose.tool.y_mm);
            const absl::StatusOr<core::JointAngles> expected =
                core::InverseKinematics(geometry_, pose.tool);
            if (!r.ok()) {
              ++errors;
            } else if (r->solutions(0).joints().theta1_rad() !=
                       expected->theta1_rad) {
              ++mismatches;
            }
            break;
          }
          default: {
            v1::CheckReachabilityRequest req;
            *req.mutable_tool() = [&] {
              v1::ToolPoint p;
              p.set_x_mm(pose.tool.x_mm);
              p.set_y_mm(pose.tool.y_mm);
              return p;
            }();
            absl::StatusOr<v1::CheckReachabilityResponse> r =
                c.CheckReachability(req);
            if (!r.ok()) {
              ++errors;
            } else if (r->reachable() !=
                       core::CheckReachability(geometry_, pose.tool, {})
                           ->reachable) {
              ++mismatches;
            }
          }
        }
        ++calls;
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(calls.load(), kThreads * kCalls);
  EXPECT_EQ(errors.load(), 0);
  EXPECT_EQ(mismatches.load(), 0);
}

TEST(ServerLifecycleTest, ShutdownEndsOpenStreamsWithinTheGrace) {
  ServerSettings settings;
  settings.listen_address = "127.0.0.1:0";
  settings.state_dir =
      (std::filesystem::temp_directory_path() / "d2delta-lifecycle").string();
  Logger log(LogLevel::kError);
  std::unique_ptr<Server> server = Server::Start(settings, &log).value();
  client::ClientOptions options;
  options.target = server->address();
  client::Client c(options);
  grpc::ClientContext ctx;
  auto stream = c.kinematics_stub().StreamInverseKinematics(&ctx);
  v1::StreamInverseKinematicsRequest req;
  req.add_x_mm(0);
  req.add_y_mm(-150);
  ASSERT_TRUE(stream->Write(req));
  v1::StreamInverseKinematicsResponse resp;
  ASSERT_TRUE(stream->Read(&resp));
  const auto start = std::chrono::steady_clock::now();
  server->Shutdown(absl::Milliseconds(500));
  server->Wait();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  // By construction, not by the machine's speed: after the 500 ms grace
  // gRPC cancels the open stream, and what is left (stopping a loop whose
  // robot is disabled, closing the simulated backend, joining threads) has
  // no timed wait: milliseconds, tens under two CPU burners or a VM pause.
  // A stream that held the shutdown would hold it for good; 3 s tells the
  // two apart with seconds to spare.
  EXPECT_LT(seconds, 3.0);
  RecordProperty("shutdown_s", std::to_string(seconds));
  EXPECT_FALSE(stream->Finish().ok());  // cancelled by the shutdown
}

TEST(ServerLifecycleTest, ABusyPortIsUnavailable) {
  ServerSettings settings;
  settings.listen_address = "127.0.0.1:0";
  settings.state_dir =
      (std::filesystem::temp_directory_path() / "d2delta-busy").string();
  Logger log(LogLevel::kError);
  std::unique_ptr<Server> first = Server::Start(settings, &log).value();
  settings.listen_address = first->address();
  absl::StatusOr<std::unique_ptr<Server>> second =
      Server::Start(settings, &log);
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(second.status().message()),
              HasSubstr(first->address()));
}

}  // namespace
}  // namespace d2delta::server
