// d2kin: the kinematics core from the command line (no server needed).
//
//   d2kin demo                       paper reference values and workspace
//   d2kin fk 0.2 -0.1                forward kinematics
//   d2kin ik 10 -150 [--all]         inverse kinematics
//   d2kin jacobian 0 0               tool Jacobian and singularity measures
//   d2kin reach 0 -100               reachability with the reason
//   d2kin workspace [--csv FILE]     boundary, extremes, inscribed rectangle
//   d2kin segment X0 Y0 X1 Y1        certified segment check
//   d2kin arc CX CY R START SWEEP    certified arc check
//
// Units: mm and rad. Exit status 0 on success, 1 when the answer is "no"
// (unreachable, outside), 2 for bad input.

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "CLI/CLI.hpp"
#include "d2delta/core/differential.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/path_check.h"
#include "d2delta/core/singularity.h"
#include "d2delta/core/workspace.h"
#include "d2delta/core/workspace_boundary.h"

namespace {

using namespace d2delta::core;  // NOLINT: a small tool.

int Fail(const absl::Status& s) {
  std::fprintf(stderr, "error: %s\n", std::string(s.message()).c_str());
  return s.code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
}

void PrintPose(const Configuration& p) {
  std::printf("tool o      = (%.9f, %.9f) mm\n", p.tool.x_mm, p.tool.y_mm);
  std::printf("elbow F     = (%.6f, %.6f) mm\n", p.elbow_left.x_mm,
              p.elbow_left.y_mm);
  std::printf("elbow C     = (%.6f, %.6f) mm\n", p.elbow_right.x_mm,
              p.elbow_right.y_mm);
  std::printf("theta2/3    = %.9f / %.9f rad\n", p.theta2_rad, p.theta3_rad);
  std::printf("modes       = assembly %s, working %s/%s\n",
              ToString(p.assembly_mode), ToString(p.working_mode.left),
              ToString(p.working_mode.right));
}

int Demo(const RobotGeometry& g) {
  std::printf("d2delta kinematics demo\ngeometry: %s\n\n",
              g.DebugString().c_str());
  std::printf("Reference forward kinematics (paper-notes):\n");
  for (const JointAngles q :
       {JointAngles{0.0, 0.0}, JointAngles{M_PI / 4, M_PI / 4},
        JointAngles{0.2, -0.1}}) {
    absl::StatusOr<Configuration> p = ForwardKinematics(g, q);
    if (!p.ok()) return Fail(p.status());
    std::printf("  theta = (%9.6f, %9.6f) rad -> o = (%14.9f, %14.9f) mm\n",
                q.theta1_rad, q.theta4_rad, p->tool.x_mm, p->tool.y_mm);
  }
  std::printf("Reference inverse kinematics (elbows out):\n");
  for (const ToolPoint o : {ToolPoint{10.0, -150.0}, ToolPoint{0.0, -155.0}}) {
    absl::StatusOr<JointAngles> q = InverseKinematics(g, o);
    if (!q.ok()) return Fail(q.status());
    std::printf("  o = (%6.1f, %7.1f) mm -> theta = (%.12f, %.12f) rad\n",
                o.x_mm, o.y_mm, q->theta1_rad, q->theta4_rad);
  }
  std::printf("\nWorkspace extremes (paper section 5):\n");
  for (const CornerExtreme& c : CornerExtremes(g)) {
    std::printf("  %s: theta = (%7.4f, %7.4f) -> o = (%9.4f, %9.4f) mm  %s\n",
                c.name.c_str(), c.joints.theta1_rad, c.joints.theta4_rad,
                c.tool.x_mm, c.tool.y_mm, c.description.c_str());
  }
  BoundaryOptions options;
  absl::StatusOr<WorkspaceBoundary> b = TraceWorkspaceBoundary(g, options);
  if (!b.ok()) return Fail(b.status());
  std::printf(
      "  boundary: %zu vertices, area %.1f mm^2, x in [%.2f, %.2f], "
      "y in [%.2f, %.2f] mm\n",
      b->outer.vertices.size(), b->area_mm2, b->bounding_box.x_min_mm,
      b->bounding_box.x_max_mm, b->bounding_box.y_min_mm,
      b->bounding_box.y_max_mm);
  absl::StatusOr<RectangleMm> r = LargestInscribedRectangle(g, *b, options);
  if (r.ok()) {
    std::printf(
        "  largest inscribed rectangle: x in [%.2f, %.2f], y in "
        "[%.2f, %.2f] mm (%.1f x %.1f)\n",
        r->x_min_mm, r->x_max_mm, r->y_min_mm, r->y_max_mm, r->width_mm(),
        r->height_mm());
  }
  absl::StatusOr<PathCheckResult> circle =
      CheckArc(g, {{0.0, -155.0}, 20.0, 0.0, 2 * M_PI}, PathCheckOptions{});
  if (!circle.ok()) return Fail(circle.status());
  std::printf(
      "\nThe paper's circle (r = 20 mm about (0, -155)): %s\n  %s "
      "(%d evaluations)\n",
      circle->inside ? "certified inside" : "NOT inside",
      circle->message.c_str(), circle->evaluations);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"d2kin: D2 robot kinematics from the command line (mm, rad)"};
  app.require_subcommand(1);
  GeometrySpec spec;
  std::string assembly = "down", left = "out", right = "out";
  app.add_option("--l1", spec.l1_mm, "left arm L1, mm");
  app.add_option("--l2", spec.l2_mm, "left distal link L2, mm");
  app.add_option("--l3", spec.l3_mm, "right distal link L3, mm");
  app.add_option("--l4", spec.l4_mm, "right arm L4, mm");
  app.add_option("--l5", spec.l5_mm, "base bar L5, mm");
  app.add_option("--l6", spec.l6_mm, "end-effector bar L6, mm");
  app.add_option("--offset1", spec.theta1_offset_rad,
                 "theta1 zero offset, rad");
  app.add_option("--offset4", spec.theta4_offset_rad,
                 "theta4 zero offset, rad");
  app.add_option("--assembly", assembly, "assembly mode")
      ->check(CLI::IsMember({"down", "up"}));
  app.add_option("--left", left, "left elbow mode")
      ->check(CLI::IsMember({"out", "in"}));
  app.add_option("--right", right, "right elbow mode")
      ->check(CLI::IsMember({"out", "in"}));

  double a = 0, b = 0, c = 0, d = 0, e = 0;
  bool all = false;
  std::string csv;
  CLI::App* demo = app.add_subcommand("demo", "reference values and workspace");
  CLI::App* fk = app.add_subcommand("fk", "forward kinematics");
  fk->add_option("theta1", a)->required();
  fk->add_option("theta4", b)->required();
  CLI::App* ik = app.add_subcommand("ik", "inverse kinematics");
  ik->add_option("x", a)->required();
  ik->add_option("y", b)->required();
  ik->add_flag("--all", all, "all four working modes");
  CLI::App* jac = app.add_subcommand("jacobian", "tool Jacobian");
  jac->add_option("theta1", a)->required();
  jac->add_option("theta4", b)->required();
  CLI::App* reach = app.add_subcommand("reach", "reachability of a point");
  reach->add_option("x", a)->required();
  reach->add_option("y", b)->required();
  CLI::App* ws = app.add_subcommand("workspace", "boundary and extremes");
  ws->add_option("--csv", csv, "write the boundary polygon to this CSV");
  CLI::App* seg = app.add_subcommand("segment", "certified segment check");
  seg->add_option("x0", a)->required();
  seg->add_option("y0", b)->required();
  seg->add_option("x1", c)->required();
  seg->add_option("y1", d)->required();
  CLI::App* arc = app.add_subcommand("arc", "certified arc check");
  arc->add_option("cx", a)->required();
  arc->add_option("cy", b)->required();
  arc->add_option("radius", c)->required();
  arc->add_option("start", d)->required();
  arc->add_option("sweep", e)->required();
  CLI11_PARSE(app, argc, argv);

  spec.assembly_mode =
      assembly == "up" ? AssemblyMode::kUp : AssemblyMode::kDown;
  spec.working_mode = {left == "in" ? ElbowMode::kIn : ElbowMode::kOut,
                       right == "in" ? ElbowMode::kIn : ElbowMode::kOut};
  absl::StatusOr<RobotGeometry> g = RobotGeometry::Create(spec);
  if (!g.ok()) return Fail(g.status());

  if (demo->parsed()) return Demo(*g);
  if (fk->parsed()) {
    absl::StatusOr<Configuration> p = ForwardKinematics(*g, {a, b});
    if (!p.ok()) return Fail(p.status());
    PrintPose(*p);
    absl::Status limits = CheckJointLimits(*g, {a, b});
    std::printf("limits      = %s\n",
                limits.ok() ? "inside" : std::string(limits.message()).c_str());
    return 0;
  }
  if (ik->parsed()) {
    if (all) {
      absl::StatusOr<AllIkSolutions> s = InverseKinematicsAll(*g, {a, b});
      if (!s.ok()) return Fail(s.status());
      for (int i = 0; i < s->count; ++i) {
        const IkSolution& sol = s->solutions[i];
        std::printf("%s/%s: theta = (%.12f, %.12f) rad, assembly %s, %s\n",
                    ToString(sol.working_mode.left),
                    ToString(sol.working_mode.right), sol.joints.theta1_rad,
                    sol.joints.theta4_rad, ToString(sol.assembly_mode),
                    sol.within_limits ? "within limits" : "beyond limits");
      }
      return 0;
    }
    absl::StatusOr<JointAngles> q = InverseKinematics(*g, {a, b});
    if (!q.ok()) return Fail(q.status());
    std::printf("theta = (%.12f, %.12f) rad\n", q->theta1_rad, q->theta4_rad);
    return 0;
  }
  if (jac->parsed()) {
    absl::StatusOr<Configuration> p = ForwardKinematics(*g, {a, b});
    if (!p.ok()) return Fail(p.status());
    const SingularityMeasures m = MeasureSingularity(*g, *p, {});
    absl::StatusOr<Matrix2> j = ToolJacobian(*g, *p);
    if (j.ok()) {
      std::printf("J = [%.6f %.6f; %.6f %.6f] mm/rad\n", j->m00, j->m01, j->m10,
                  j->m11);
    }
    std::printf(
        "type1 left/right = %.4f / %.4f deg, type2 = %.4f deg, "
        "condition number = %.4f (%s)\n",
        m.type1_left_rad * 180 / M_PI, m.type1_right_rad * 180 / M_PI,
        m.type2_rad * 180 / M_PI, m.condition_number,
        ToString(m.classification));
    return 0;
  }
  if (reach->parsed()) {
    absl::StatusOr<Reachability> r = CheckReachability(*g, {a, b}, {});
    if (!r.ok()) return Fail(r.status());
    std::printf("%s: %s\n", r->reachable ? "reachable" : "NOT reachable",
                r->message.c_str());
    return r->reachable ? 0 : 1;
  }
  if (ws->parsed()) {
    absl::StatusOr<WorkspaceBoundary> wb = TraceWorkspaceBoundary(*g, {});
    if (!wb.ok()) return Fail(wb.status());
    for (const CornerExtreme& x : CornerExtremes(*g)) {
      std::printf("%s: o = (%.4f, %.4f) mm\n", x.name.c_str(), x.tool.x_mm,
                  x.tool.y_mm);
    }
    std::printf(
        "area %.2f mm^2, %zu vertices, bbox x [%.3f, %.3f] y [%.3f, "
        "%.3f]\n",
        wb->area_mm2, wb->outer.vertices.size(), wb->bounding_box.x_min_mm,
        wb->bounding_box.x_max_mm, wb->bounding_box.y_min_mm,
        wb->bounding_box.y_max_mm);
    absl::StatusOr<RectangleMm> r = LargestInscribedRectangle(*g, *wb, {});
    if (r.ok()) {
      std::printf(
          "inscribed rectangle x [%.3f, %.3f] y [%.3f, %.3f] area "
          "%.1f mm^2\n",
          r->x_min_mm, r->x_max_mm, r->y_min_mm, r->y_max_mm, r->area_mm2());
    }
    if (!csv.empty()) {
      std::ofstream out(csv);
      out << "x_mm,y_mm\n";
      for (const ToolPoint& p : wb->outer.vertices) {
        out << p.x_mm << "," << p.y_mm << "\n";
      }
    }
    return 0;
  }
  absl::StatusOr<PathCheckResult> result;
  if (seg->parsed()) {
    result = CheckSegment(*g, {{a, b}, {c, d}}, PathCheckOptions{});
  } else {
    result = CheckArc(*g, {{a, b}, c, d, e}, PathCheckOptions{});
  }
  if (!result.ok()) return Fail(result.status());
  std::printf("%s: %s (%d evaluations)\n",
              result->inside ? "inside" : "NOT inside", result->message.c_str(),
              result->evaluations);
  return result->inside ? 0 : 1;
}
