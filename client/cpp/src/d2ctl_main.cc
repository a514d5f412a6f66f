// d2ctl: command-line client of d2deltad.
//
//   d2ctl [--target ADDR] [--timeout S] [--json] COMMAND ...
//   (the global options, --target, --timeout, --token, --tls*, --json and
//   --holder, may also come after the command or between nested commands:
//   d2ctl fk 0.2 -0.1 --json, d2ctl point --json list)
//     health [SERVICE]            grpc.health.v1 status
//     info                        geometry, limits, modes, version
//     fk THETA1 THETA4            forward kinematics
//     ik X Y [--left M --right M | --all]
//     jacobian THETA1 THETA4      Jacobians and singularity measures
//     reach X Y                   reachable? if not, why
//     workspace [--svg FILE]      boundary, extremes, inscribed rectangle
//     segment X0 Y0 X1 Y1         certified segment check
//     arc CX CY R START SWEEP     certified arc check
//   motion (docs/api.md, "d2ctl motion commands"):
//     enable | disable | reset-faults   power and faults
//     move joints T1 T4 | line X Y | circle CX CY [--radius R
//          --start-angle A] [--turns N | --sweep RAD] | path X1 Y1 ...
//          [--blend MM]    [--speed MM/S --joint-speed RAD/S --preempt]
//     plan joints|line|circle|path ...  [--csv FILE --from T1 T4]
//     stop [--category 0|1|2]           (default 2; no lease)
//     watch [--interval-ms N] [--count N]
//     record MOTION_ID [--csv FILE]     planned vs measured trace
//     (line, circle and path take --frame F: TCP coordinates in a work
//     frame; joints and line take --point NAME instead of numbers; watch
//     --frame F prints the TCP in F)
//   operating (docs/operating.md):
//     jog [joint|cartesian] [--frame F] [--speed PERCENT]   interactive:
//          arrows move while held, space stops, 1-9/0 speed, q quits
//     jog [joint|cartesian] --axis1 F --axis2 F --for S     for scripts
//     override PERCENT              speed override (lowering: no lease)
//   cell (taught points, work frames, tool offset; docs/api.md):
//     point save NAME [--joints T1 T4 | --tcp X Y [--frame F]] [--replace]
//     point list | show NAME | rename OLD NEW | delete NAME
//     frame set NAME X Y [ROTATION_RAD] [--replace] | list | delete NAME
//     tool show | set X Y               TCP relative to o, robot frame, mm
//   calibration (docs/calibration.md):
//     calibrate capture POSES.csv --out CAPTURE.csv [--settle-ms N ...]
//     calibrate fit SAMPLES.csv [--free A,B --loss L --prior N=S ...]
//               [--out RESULT.json] [--apply]     a job in the server
//     calibrate jobs | job NAME [--out FILE] | cancel NAME
//     calibrate list | apply FILE|--job NAME [--source TEXT] | rollback V
//
// enable, reset-faults and move take the lease as --holder (default
// d2ctl@HOSTNAME) with the server's default time to live, keep it alive
// with a heartbeat and release it at the end. A move always waits for the
// motion's end; Ctrl-C stops it (category 2), a second Ctrl-C exits at once
// (the lease then lapses, which stops the robot too).
//
// --json prints the response message in protobuf's JSON mapping with the
// proto field names (x_mm, ...). Exit status: 0 success; 1 a valid answer
// that is "no" (unreachable, not inside, not serving); 2 usage error or
// INVALID_ARGUMENT; 3 OUT_OF_RANGE / FAILED_PRECONDITION; 4 server
// unavailable or deadline exceeded; 5 any other error, and a move whose
// motion did not succeed (ABORTED: stopped, preempted, aborted, rejected).

#include <google/protobuf/util/json_util.h>
#include <pthread.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/time.h"
#include "d2ctl_calibration.h"
#include "d2ctl_cell.h"
#include "d2ctl_common.h"
#include "d2ctl_jog.h"
#include "d2ctl_motion.h"
#include "d2ctl_token.h"
#include "d2delta/client/client.h"
#include "d2delta/client/record_csv.h"
#include "d2delta/client/workspace_svg.h"

namespace {

using d2delta::client::Client;
using namespace d2delta::client::cli;  // NOLINT: the CLI's own helpers
namespace dc = d2delta::client;
namespace v1 = d2delta::v1;

const char* Mode(v1::ElbowMode m) {
  return m == v1::ELBOW_MODE_OUT ? "out" : m == v1::ELBOW_MODE_IN ? "in" : "?";
}
const char* Mode(v1::AssemblyMode m) {
  return m == v1::ASSEMBLY_MODE_DOWN ? "down"
         : m == v1::ASSEMBLY_MODE_UP ? "up"
                                     : "?";
}

v1::ElbowMode ParseElbow(const std::string& s) {
  if (s == "out") return v1::ELBOW_MODE_OUT;
  if (s == "in") return v1::ELBOW_MODE_IN;
  return v1::ELBOW_MODE_UNSPECIFIED;
}

int Workspace(Client& client, const std::string& svg_path, double theta1,
              double theta4) {
  absl::StatusOr<v1::GetWorkspaceBoundaryResponse> boundary =
      client.GetWorkspaceBoundary({});
  if (!boundary.ok()) return Fail(boundary.status());
  absl::StatusOr<v1::GetWorkspaceExtremesResponse> extremes =
      client.GetWorkspaceExtremes();
  if (!extremes.ok()) return Fail(extremes.status());
  absl::StatusOr<v1::GetInscribedRectangleResponse> rect =
      client.GetInscribedRectangle({});
  if (!rect.ok()) return Fail(rect.status());
  if (!svg_path.empty()) {
    d2delta::client::WorkspacePicture picture;
    absl::StatusOr<v1::GetRobotInfoResponse> info = client.GetRobotInfo();
    if (!info.ok()) return Fail(info.status());
    v1::SampleWorkspaceGridRequest grid_request;
    *grid_request.mutable_region() = boundary->bounding_box();
    grid_request.set_cell_mm(2.0);
    absl::StatusOr<v1::SampleWorkspaceGridResponse> grid =
        client.SampleWorkspaceGrid(grid_request);
    if (!grid.ok()) return Fail(grid.status());
    absl::StatusOr<v1::ForwardKinematicsResponse> pose =
        client.Fk(theta1, theta4);
    if (!pose.ok()) return Fail(pose.status());
    picture.info = *info;
    picture.boundary = *boundary;
    picture.extremes = *extremes;
    picture.grid = *grid;
    picture.pose = pose->configuration();
    std::ofstream out(svg_path);
    out << d2delta::client::RenderWorkspaceSvg(picture);
    if (!out) {
      return Fail(absl::InternalError("cannot write " + svg_path));
    }
  }
  if (g_json) {
    PrintJson(*boundary);
    PrintJson(*extremes);
    PrintJson(*rect);
    return 0;
  }
  const v1::Rectangle& b = boundary->bounding_box();
  std::printf("boundary: %d vertices, area %.1f mm^2\n",
              boundary->outer().vertices_size(), boundary->area_mm2());
  std::printf("bounding box: x in [%.3f, %.3f], y in [%.3f, %.3f] mm\n",
              b.x_min_mm(), b.x_max_mm(), b.y_min_mm(), b.y_max_mm());
  for (const v1::CornerExtreme& c : extremes->corners()) {
    std::printf("%s: (%.4f, %.4f) mm  %s\n", c.name().c_str(), c.tool().x_mm(),
                c.tool().y_mm(), c.description().c_str());
  }
  const v1::Rectangle& r = rect->rectangle();
  std::printf(
      "inscribed rectangle: x in [%.3f, %.3f], y in [%.3f, %.3f] mm "
      "(%.1f mm^2)\n",
      r.x_min_mm(), r.x_max_mm(), r.y_min_mm(), r.y_max_mm(), rect->area_mm2());
  if (!svg_path.empty()) std::printf("picture: %s\n", svg_path.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"d2ctl: command-line client of d2deltad (mm, rad)"};
  app.require_subcommand(1);
  // The global options go anywhere: `d2ctl fk 0.2 -0.1 --json` as well as
  // `d2ctl --json fk ...`. A subcommand passes an option it does not know to
  // its parent, up to this app; every subcommand inherits the setting from
  // its parent when it is added, so it is set before any. (A real unknown
  // option still ends at this app and is an error; -0.1 stays a number.)
  app.fallthrough();
  // Inherited too: each command's --help says where its global options are.
  app.footer(
      "Global options (--target, --timeout, --token, --tls*, --json, "
      "--holder; d2ctl --help) may come before or after any command.");
  // The one version of the project (VERSION; docs/releasing.md).
  app.set_version_flag("--version", D2DELTA_VERSION);
  d2delta::client::ClientOptions options;
  double timeout_s = 10.0;
  app.add_option("--target", options.target, "d2deltad address host:port")
      ->envname("D2DELTA_TARGET");
  app.add_option("--timeout", timeout_s, "per-call deadline in seconds");
  app.add_option("--token", options.token,
                 "bearer token sent with every call (docs/security.md)")
      ->envname("D2DELTA_TOKEN");
  app.add_flag("--tls", options.tls, "TLS with the system's CA roots");
  app.add_option("--tls-ca", options.tls_ca_file,
                 "TLS: CA bundle (PEM) the server's certificate must verify "
                 "against")
      ->envname("D2DELTA_TLS_CA");
  app.add_option("--tls-cert", options.tls_cert_file,
                 "TLS: client certificate (PEM), for mutual TLS")
      ->envname("D2DELTA_TLS_CERT");
  app.add_option("--tls-key", options.tls_key_file,
                 "TLS: the client certificate's key (PEM)")
      ->envname("D2DELTA_TLS_KEY");
  app.add_option("--tls-server-name", options.tls_server_name,
                 "TLS: name to check in the server's certificate")
      ->envname("D2DELTA_TLS_SERVER_NAME");
  app.add_flag("--json", g_json, "print responses as JSON");
  MotionArgs motion_args;
  app.add_option("--holder", motion_args.holder,
                 "lease holder shown to others (default d2ctl@HOSTNAME)");

  double a = 0, b = 0, c = 0, d = 0, e = 0;
  std::string service, left, right, svg;
  bool all = false;
  double pose1 = 0.0, pose4 = 0.0;
  CLI::App* health = app.add_subcommand("health", "health status");
  health->add_option("service", service, "service name (default: server)");
  CLI::App* info = app.add_subcommand("info", "robot information");
  CLI::App* fk = app.add_subcommand("fk", "forward kinematics");
  fk->add_option("theta1", a, "rad")->required();
  fk->add_option("theta4", b, "rad")->required();
  CLI::App* ik = app.add_subcommand("ik", "inverse kinematics");
  ik->add_option("x", a, "mm")->required();
  ik->add_option("y", b, "mm")->required();
  ik->add_option("--left", left, "left elbow out|in")
      ->check(CLI::IsMember({"out", "in"}));
  ik->add_option("--right", right, "right elbow out|in")
      ->check(CLI::IsMember({"out", "in"}));
  ik->add_flag("--all", all, "all four working modes");
  CLI::App* jac = app.add_subcommand("jacobian", "Jacobians, singularities");
  jac->add_option("theta1", a, "rad")->required();
  jac->add_option("theta4", b, "rad")->required();
  CLI::App* reach = app.add_subcommand("reach", "reachability of a point");
  reach->add_option("x", a, "mm")->required();
  reach->add_option("y", b, "mm")->required();
  CLI::App* ws = app.add_subcommand("workspace", "boundary and extremes");
  ws->add_option("--svg", svg, "write a picture to this SVG file");
  ws->add_option("--pose-theta1", pose1, "pose drawn in the picture, rad");
  ws->add_option("--pose-theta4", pose4, "pose drawn in the picture, rad");
  CLI::App* seg = app.add_subcommand("segment", "certified segment check");
  seg->add_option("x0", a)->required();
  seg->add_option("y0", b)->required();
  seg->add_option("x1", c)->required();
  seg->add_option("y1", d)->required();
  CLI::App* arc = app.add_subcommand("arc", "certified arc check");
  arc->add_option("cx", a)->required();
  arc->add_option("cy", b)->required();
  arc->add_option("radius", c)->required();
  arc->add_option("start", d, "start angle, rad")->required();
  arc->add_option("sweep", e, "signed sweep, rad")->required();
  const MotionCommands motion = AddMotionCommands(app, motion_args);
  CalibrationArgs calibration_args;
  const CalibrationCommands calibration =
      AddCalibrationCommands(app, calibration_args);
  CellArgs cell_args;
  const CellCommands cell = AddCellCommands(app, cell_args);
  JogArgs jog_args;
  const JogCommands jog = AddJogCommands(app, jog_args);
  TokenArgs token_args;
  CLI::App* token = AddTokenCommand(app, token_args);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& err) {
    const int code = app.exit(err);
    return code == 0 ? 0 : 2;
  }
  options.timeout = absl::Milliseconds(timeout_s * 1000.0);
  motion_args.timeout = options.timeout;
  if (motion.Interruptible() || jog.Interruptible()) {
    BlockInterrupts();  // before the first thread
  }
  // Offline: needs no server.
  if (token->parsed()) return RunTokenCommand(token_args);
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel =
      d2delta::client::MakeChannel(options);
  if (!channel.ok()) return Fail(channel.status());
  Client client(*channel, options.timeout);
  if (std::optional<int> code = RunMotionCommand(client, motion, motion_args)) {
    return *code;
  }
  if (std::optional<int> code = RunCalibrationCommand(
          client, calibration, calibration_args, motion_args.holder)) {
    return *code;
  }
  if (std::optional<int> code = RunCellCommand(client, cell, cell_args)) {
    return *code;
  }
  if (std::optional<int> code =
          RunJogCommand(client, jog, jog_args, motion_args.holder)) {
    return *code;
  }

  if (health->parsed()) {
    absl::StatusOr<std::string> s = client.Health(service);
    if (!s.ok()) return Fail(s.status());
    std::printf(g_json ? "{\"status\": \"%s\"}\n" : "%s\n", s->c_str());
    return *s == "SERVING" ? 0 : 1;
  }
  if (info->parsed()) {
    return Show(client.GetRobotInfo(), [](const v1::GetRobotInfoResponse& r) {
      const v1::Geometry& g = r.geometry();
      std::printf("d2deltad %s (%s, %s), backend %s\n",
                  r.build().version().c_str(), r.build().git_commit().c_str(),
                  r.build().build_type().c_str(), r.backend().c_str());
      std::printf(
          "geometry (%s): L1=%.4f L2=%.4f L3=%.4f L4=%.4f L5=%.4f "
          "L6=%.4f mm\n",
          r.geometry_source().c_str(), g.l1_mm(), g.l2_mm(), g.l3_mm(),
          g.l4_mm(), g.l5_mm(), g.l6_mm());
      std::printf(
          "limits: theta1 in [%.6f, %.6f], theta4 in [%.6f, %.6f] rad\n",
          g.limits().theta1_min_rad(), g.limits().theta1_max_rad(),
          g.limits().theta4_min_rad(), g.limits().theta4_max_rad());
      std::printf(
          "offsets: (%.6f, %.6f) rad; modes: assembly %s, working "
          "%s/%s\n",
          g.theta1_offset_rad(), g.theta4_offset_rad(), Mode(g.assembly_mode()),
          Mode(g.working_mode().left()), Mode(g.working_mode().right()));
      std::printf("default margins: type1 %.4f rad, type2 %.4f rad\n",
                  r.default_margins().type1_rad(),
                  r.default_margins().type2_rad());
      std::printf("control loop: %s%s\n", r.realtime_scheduler().c_str(),
                  r.realtime() ? "" : " (NOT real-time)");
      return 0;
    });
  }
  if (fk->parsed()) {
    v1::ForwardKinematicsRequest request;
    request.mutable_joints()->set_theta1_rad(a);
    request.mutable_joints()->set_theta4_rad(b);
    return Show(client.ForwardKinematics(request),
                [](const v1::ForwardKinematicsResponse& r) {
                  const v1::Configuration& p = r.configuration();
                  std::printf("o = (%.9f, %.9f) mm\n", p.tool().x_mm(),
                              p.tool().y_mm());
                  std::printf("F = (%.6f, %.6f), C = (%.6f, %.6f) mm\n",
                              p.elbow_left().x_mm(), p.elbow_left().y_mm(),
                              p.elbow_right().x_mm(), p.elbow_right().y_mm());
                  std::printf(
                      "theta2 = %.9f, theta3 = %.9f rad; assembly %s, "
                      "working %s/%s\n",
                      p.theta2_rad(), p.theta3_rad(), Mode(p.assembly_mode()),
                      Mode(p.working_mode().left()),
                      Mode(p.working_mode().right()));
                  std::printf("limits: %s\n",
                              r.within_limits() ? "inside"
                                                : r.limit_violation().c_str());
                  return 0;
                });
  }
  if (ik->parsed()) {
    v1::InverseKinematicsRequest request;
    request.mutable_tool()->set_x_mm(a);
    request.mutable_tool()->set_y_mm(b);
    request.set_all_solutions(all);
    request.mutable_working_mode()->set_left(ParseElbow(left));
    request.mutable_working_mode()->set_right(ParseElbow(right));
    return Show(client.InverseKinematics(request),
                [](const v1::InverseKinematicsResponse& r) {
                  for (const v1::IkSolution& s : r.solutions()) {
                    std::printf(
                        "%s/%s: theta = (%.12f, %.12f) rad, assembly "
                        "%s, %s\n",
                        Mode(s.working_mode().left()),
                        Mode(s.working_mode().right()), s.joints().theta1_rad(),
                        s.joints().theta4_rad(), Mode(s.assembly_mode()),
                        s.within_limits() ? "within limits" : "beyond limits");
                  }
                  return 0;
                });
  }
  if (jac->parsed()) {
    v1::ComputeJacobianRequest request;
    request.mutable_joints()->set_theta1_rad(a);
    request.mutable_joints()->set_theta4_rad(b);
    return Show(
        client.ComputeJacobian(request),
        [](const v1::ComputeJacobianResponse& r) {
          const v1::Matrix2& j = r.tool_jacobian_mm_per_rad();
          const v1::SingularityMeasures& m = r.singularity();
          if (r.has_tool_jacobian_mm_per_rad()) {
            std::printf("J = [%.6f %.6f; %.6f %.6f] mm/rad\n", j.m00(), j.m01(),
                        j.m10(), j.m11());
          } else {
            std::printf("J undefined (Type-2 singularity)\n");
          }
          std::printf(
              "type1 left/right %.4f/%.4f deg, type2 %.4f deg, "
              "condition number %s\n",
              m.type1_left_rad() * 180 / M_PI, m.type1_right_rad() * 180 / M_PI,
              m.type2_rad() * 180 / M_PI,
              m.has_condition_number()
                  ? absl::StrFormat("%.4f", m.condition_number()).c_str()
                  : "infinite");
          return 0;
        });
  }
  if (reach->parsed()) {
    v1::CheckReachabilityRequest request;
    request.mutable_tool()->set_x_mm(a);
    request.mutable_tool()->set_y_mm(b);
    absl::StatusOr<v1::CheckReachabilityResponse> r =
        client.CheckReachability(request);
    const int code = Show(r, [](const v1::CheckReachabilityResponse& s) {
      std::printf("%s: %s\n", s.reachable() ? "reachable" : "NOT reachable",
                  s.message().c_str());
      return 0;
    });
    return code != 0 ? code : (r->reachable() ? 0 : 1);
  }
  if (ws->parsed()) return Workspace(client, svg, pose1, pose4);
  absl::StatusOr<v1::PathCheckResult> result;
  if (seg->parsed()) {
    v1::CheckSegmentRequest request;
    request.mutable_start()->set_x_mm(a);
    request.mutable_start()->set_y_mm(b);
    request.mutable_end()->set_x_mm(c);
    request.mutable_end()->set_y_mm(d);
    absl::StatusOr<v1::CheckSegmentResponse> r = client.CheckSegment(request);
    result = r.ok() ? absl::StatusOr<v1::PathCheckResult>(r->result())
                    : absl::StatusOr<v1::PathCheckResult>(r.status());
  } else {
    v1::CheckArcRequest request;
    request.mutable_center()->set_x_mm(a);
    request.mutable_center()->set_y_mm(b);
    request.set_radius_mm(c);
    request.set_start_angle_rad(d);
    request.set_sweep_rad(e);
    absl::StatusOr<v1::CheckArcResponse> r = client.CheckArc(request);
    result = r.ok() ? absl::StatusOr<v1::PathCheckResult>(r->result())
                    : absl::StatusOr<v1::PathCheckResult>(r.status());
  }
  const int code = Show(result, [](const v1::PathCheckResult& r) {
    std::printf("%s: %s\n", r.inside() ? "inside" : "NOT inside",
                r.message().c_str());
    return 0;
  });
  return code != 0 ? code : (result->inside() ? 0 : 1);
}
